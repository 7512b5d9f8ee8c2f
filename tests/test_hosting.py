"""What a Binder or JupyterHub needs to build the course's image, and the commands the README and
the book tell a newcomer to type: each names something that exists."""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _requirement_files(path: Path, seen=None) -> list[Path]:
    """``path`` and every file it pulls in with -r / -c, resolved as pip does (relative to the file)."""
    seen = [] if seen is None else seen
    seen.append(path)
    for line in path.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\s*-(r|c)\s+(\S+)", line)
        if m:
            _requirement_files((path.parent / m.group(2)).resolve(), seen)
    return seen


def test_binder_installs_the_pinned_environment():
    files = _requirement_files(ROOT / "binder" / "requirements.txt")
    assert (ROOT / "constraints.txt").resolve() in files
    assert all(f.is_file() for f in files), f"missing: {[str(f) for f in files if not f.is_file()]}"
    runtime = (ROOT / "binder" / "runtime.txt").read_text().strip()
    assert runtime == "python-3.11" and "3.11" in (ROOT / "pyproject.toml").read_text()


def test_binder_post_build_installs_the_package_and_kernel():
    post = ROOT / "binder" / "postBuild"
    assert os.access(post, os.X_OK), "postBuild must be executable"
    text = post.read_text()
    assert "pip install --no-deps -e ." in text and "ipykernel install" in text


def test_launch_buttons_point_at_the_repository():
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert cfg["repository"]["url"].startswith("https://")
    assert cfg["launch_buttons"]["binderhub_url"].startswith("https://")
    assert cfg["html"]["use_download_button"] is True


def test_every_venv_command_in_the_readme_and_the_book_exists():
    texts = [ROOT / "README.md", *(ROOT / "book").rglob("*.md")]
    commands = set()
    for path in texts:
        commands |= set(re.findall(r"\.venv/bin/([\w.-]+)", path.read_text(encoding="utf-8")))
    assert {"jupyter", "python"} <= commands
    missing = sorted(c for c in commands if not (BIN / c).exists())
    assert not missing, f"the README or the book tells readers to run {missing}, which the venv lacks"
    for sub in ("lab", "notebook"):  # `jupyter lab` needs the jupyter-lab entry point
        assert (BIN / f"jupyter-{sub}").exists()
