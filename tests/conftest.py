import os

# Notebooks under tests/ are grading fixtures (submissions), not pages to run under nbval.
collect_ignore_glob = ["**/*.ipynb"]

os.environ.setdefault("MPLBACKEND", "Agg")
