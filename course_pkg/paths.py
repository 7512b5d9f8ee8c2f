"""Where the course's models and data are, independent of the current directory.

A notebook copied into any folder (a student's submission, a grader's scratch copy) must find the
same URDFs and maps, so nothing in the package opens a path relative to the notebook.
"""

from __future__ import annotations

import os
from pathlib import Path

_REPO_ROOT = Path(__file__).resolve().parent.parent


def models_dir() -> Path:
    """The folder holding the URDFs, maps and scene data (``models/`` of the repository).

    ``COURSE_MODELS`` overrides it (e.g. for an installed, non-editable copy of the package).
    """
    override = os.environ.get("COURSE_MODELS")
    folder = Path(override) if override else _REPO_ROOT / "models"
    if not folder.is_dir():
        raise FileNotFoundError(
            f"the course models folder {folder} does not exist; install the package in editable mode "
            "from the repository (pip install -e .) or set COURSE_MODELS to the models/ folder"
        )
    return folder


def model_path(name: str) -> Path:
    """Absolute path of the model file ``name`` (e.g. ``"two_link_arm.urdf"``) inside :func:`models_dir`."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty file name, got {name!r}")
    path = (models_dir() / name).resolve()
    if models_dir().resolve() not in path.parents:
        raise ValueError(f"name must stay inside the models folder, got {name!r}")
    if not path.is_file():
        available = ", ".join(sorted(p.name for p in models_dir().iterdir()))
        raise ValueError(f"name {name!r} is not a model file; available: {available}")
    return path


def repo_root() -> Path:
    """The repository root (where ``_config.yml``, ``solutions/`` and ``exercises/`` are)."""
    return _REPO_ROOT
