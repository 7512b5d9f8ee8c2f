"""A chapter never imports another chapter (COURSE.md "Package"): an AST scan of every chapter
subpackage's modules, absolute and relative imports alike."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import course_pkg
from course_pkg import CHAPTERS, EXTRA_EXERCISE_CHAPTERS

PACKAGE_DIR = Path(course_pkg.__file__).parent
ALL_CHAPTERS = tuple(CHAPTERS) + tuple(EXTRA_EXERCISE_CHAPTERS)


def imported_modules(path: Path, module: str) -> list[tuple[int, str]]:
    """(line, dotted name) of everything ``path`` (the module ``module``) imports, relative imports
    resolved; ``from a import b`` gives both ``a`` and ``a.b`` (b may be a subpackage)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = module.split(".")
                parent = parts if is_package else parts[:-1]
                parent = parent[: len(parent) - (node.level - 1)]
                base = ".".join(parent + ([base] if base else []))
            out.append((node.lineno, base))
            out += [(node.lineno, f"{base}.{a.name}") for a in node.names]
    return out


def cross_chapter_imports(chapter: str, root: Path = PACKAGE_DIR) -> list[str]:
    """Every import in ``course_pkg/<chapter>/`` of another chapter's subpackage, as text."""
    problems = []
    for path in sorted((root / chapter).rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        module = ".".join(("course_pkg",) + rel.parts[:-1] + (() if rel.name == "__init__" else (rel.name,)))
        for line, name in imported_modules(path, module):
            parts = name.split(".")
            if len(parts) >= 2 and parts[0] == "course_pkg" and parts[1] in ALL_CHAPTERS and parts[1] != chapter:
                problems.append(f"{path.relative_to(root.parent)}:{line} imports {name}")
    return problems


@pytest.mark.parametrize("chapter", [c for c in ALL_CHAPTERS if (PACKAGE_DIR / c).is_dir()])
def test_chapter_imports_no_other_chapter(chapter):
    assert cross_chapter_imports(chapter) == []


def test_the_scan_catches_every_form(tmp_path):
    pkg = tmp_path / "course_pkg"
    (pkg / "shaping" / "sub").mkdir(parents=True)
    (pkg / "fuzzy").mkdir()
    for f in (pkg / "__init__.py", pkg / "fuzzy" / "__init__.py", pkg / "shaping" / "sub" / "__init__.py"):
        f.write_text("")
    (pkg / "shaping" / "__init__.py").write_text("from course_pkg.report import make_row\n")
    (pkg / "shaping" / "a.py").write_text("import course_pkg.fuzzy.sugeno\n")
    (pkg / "shaping" / "b.py").write_text("from course_pkg import fuzzy\n")
    (pkg / "shaping" / "c.py").write_text("from ..fuzzy import pid\nfrom . import model\n")
    (pkg / "shaping" / "sub" / "d.py").write_text("from ...localization.pf import ParticleFilter\n")
    found = cross_chapter_imports("shaping", root=pkg)
    assert [f.rsplit(" imports ", 1)[1] for f in found] == [
        "course_pkg.fuzzy.sugeno", "course_pkg.fuzzy", "course_pkg.fuzzy", "course_pkg.fuzzy.pid",
        "course_pkg.localization.pf", "course_pkg.localization.pf.ParticleFilter"]
