"""Book sources that would make a page request the network or print a live widget as text."""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted(p for p in (ROOT / "book").rglob("*") if p.suffix in (".md", ".ipynb")
               and ".ipynb_checkpoints" not in p.parts)


def test_no_saved_widget_state():
    """Saved ipywidgets state makes the page load require.js and the widget manager from a CDN."""
    bad = []
    for p in PAGES:
        if p.suffix != ".ipynb":
            continue
        nb = json.loads(p.read_text(encoding="utf-8"))
        outputs = [o for c in nb["cells"] for o in c.get("outputs", [])]
        if "widgets" in nb.get("metadata", {}) or any(
                "application/vnd.jupyter.widget-view+json" in o.get("data", {}) for o in outputs):
            bad.append(str(p.relative_to(ROOT)))
    assert not bad, f"pages with saved widget state: {bad}"


def test_progress_bars_come_from_course_pkg():
    """``course_pkg.progress`` prints one final line in the book; tqdm itself prints every state."""
    pattern = re.compile(r"^\s*(from tqdm(\.auto|\.notebook)? import|import tqdm)", re.M)
    bad = []
    for p in PAGES:
        text = p.read_text(encoding="utf-8")
        if p.suffix == ".ipynb":
            text = "\n".join("".join(c["source"]) for c in json.loads(text)["cells"] if c["cell_type"] == "code")
        if pattern.search(text):
            bad.append(str(p.relative_to(ROOT)))
    assert not bad, f"pages that use tqdm directly: {bad}"
