# Jupyter Book 1.x configuration (Sphinx-based; builds fully offline). See COURSE.md.
title: "Robotics papers, reproduced"
author: "The course authors"
copyright: "2026"
logo: ""
# Launch buttons and the repository button point here: set it to your fork or your course's copy.
repository:
  url: https://github.com/robotics-papers-course/robotics-papers-course
  branch: main
  path_to_book: ""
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
  favicon: book/favicon.png
  use_repository_button: true
  use_issues_button: false
  use_edit_page_button: false
  use_download_button: true     # each page's notebook source (.ipynb / .md) and print-to-PDF
  use_multitoc_numbering: true
  home_page_in_navbar: true

# Launch buttons open a page's notebook on a Binder or JupyterHub built from binder/ (README,
# "Running the course on a JupyterHub"). Leave a URL empty to hide its button.
launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: "https://mybinder.org"
  jupyterhub_url: ""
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
    html_context:
      default_mode: light       # the theme logs a console error when no mode is set
