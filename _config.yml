# Jupyter Book 1.x configuration (Sphinx-based; builds fully offline). See COURSE.md.
title: "Robotics papers, reproduced"
author: "The course authors"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [".venv", "_build", "solutions", "exercises", "tests", "models", "course_pkg", "README.md", "**.ipynb_checkpoints", ".ci"]

execute:
  # Each page runs once and is cached (in _build/.jupyter_cache); unchanged pages are not re-run.
  execute_notebooks: cache
  timeout: 180            # per cell (s)
  allow_errors: false     # a cell that raises fails the build: no silently broken page
  run_in_temp: false
  exclude_patterns: []

parse:
  myst_enable_extensions: [dollarmath, amsmath, colon_fence, deflist, linkify, substitution]

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  thebe: false

latex:
  latex_documents:
    targetname: book.tex

sphinx:
  extra_extensions:
    - course_pkg.sphinxext
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    html_show_copyright: true
    html_last_updated_fmt: ""
    suppress_warnings: ["mystnb.unknown_mime_type"]
