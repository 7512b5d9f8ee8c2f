# The two commands a newcomer needs: `make book` and `make test`.
# Both create .venv with the pinned versions first (nothing but Python 3.11 and PyPI needed).

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
# Building or testing the book: 3D views load one shared copy of the meshcat viewer, progress bars
# print their final line only (course_pkg.viz, course_pkg.progress).
export COURSE_BOOK := 1
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: help venv book pdf test test-unit test-notebooks exercises lab constraints clean

help:
	@echo "make book   build the executed HTML book into _build/html"
	@echo "make test   run the whole suite (unit tests, exercise checks, every notebook under nbval, the built book in chromium)"
	@echo "make lab    open the exercise notebooks in JupyterLab"

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is needed, found " + sys.version' 
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade "pip<27"
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[dev]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (course)" >/dev/null
	@# While the book is built or tested, figures record their smallest text (course_pkg.viz.figure_audit).
	mkdir -p $(VENV)/etc/ipython
	echo 'c.InteractiveShellApp.extensions = ["course_pkg.viz.figure_audit"]' > $(VENV)/etc/ipython/ipython_kernel_config.py
	touch $(STAMP)

book: $(STAMP)
	$(BIN)/jupyter-book build . --warningiserror --keep-going
	@echo "Open _build/html/index.html"

# The browser test (tests/browser) opens the built book, so `test` builds it first (cached pages
# are not run again). Without Debian's chromium that test is skipped, and this says so.
# A printable PDF of the whole book, offline, with Debian's TeX Live (README, "The book").
pdf: $(STAMP)
	$(BIN)/jupyter-book build . --builder pdflatex
	@echo "Open _build/latex/book.pdf"

test: $(STAMP)
	$(BIN)/python -m course_pkg exercises check
	$(BIN)/jupyter-book build . --warningiserror --keep-going
	@command -v chromium >/dev/null 2>&1 || echo "NOTE: chromium is not installed, so the browser test of the book is SKIPPED (Debian: apt-get install chromium)"
	$(BIN)/python -m pytest tests book solutions exercises --nbval-lax --nbval-current-env

test-unit: $(STAMP)
	$(BIN)/python -m pytest tests

# Jupyter refuses to start as root unless told (containers, CI machines).
lab: $(STAMP)
	$(BIN)/jupyter lab exercises/ $$( [ "$$(id -u)" = 0 ] && echo --allow-root )

exercises: $(STAMP)
	$(BIN)/python -m course_pkg exercises build

constraints:
	rm -rf /tmp/course-constraints && $(PYTHON) -m venv /tmp/course-constraints
	/tmp/course-constraints/bin/pip install --quiet -e ".[dev]"
	( echo "# Pinned versions for a fresh machine (Python 3.11). Regenerate: make constraints"; \
	  /tmp/course-constraints/bin/pip freeze --exclude-editable ) > constraints.txt

clean:
	rm -rf _build .jupyter_cache
