"""The pieces the built book relies on: the figure text audit, the animation player, the status
table's order and the staged stylesheet."""

from __future__ import annotations

import io
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from course_pkg.sphinxext import exec_status_rows  # noqa: E402
from course_pkg.viz import animation  # noqa: E402
from course_pkg.viz.figure_audit import MIN_TEXT_KEY, install, min_text_px, read_png_text  # noqa: E402


def test_min_text_px_is_the_smallest_visible_text():
    fig, ax = plt.subplots(figsize=(4, 3), dpi=100)
    ax.set_title("title", fontsize=14)
    ax.text(0.5, 0.5, "small", fontsize=6)
    ax.text(0.5, 0.2, "hidden", fontsize=2).set_visible(False)
    ax.text(0.5, 0.1, "   ", fontsize=1)  # blank text is not text
    assert min_text_px(fig, 100) == pytest.approx(6 * 100 / 72)
    assert min_text_px(fig, 200) == pytest.approx(6 * 200 / 72)
    plt.close(fig)


def test_png_records_min_text_size():
    install()
    fig, ax = plt.subplots(figsize=(4, 3), dpi=80)
    ax.plot([0, 1])
    ax.legend(["a"], fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    assert float(read_png_text(buf.getvalue())[MIN_TEXT_KEY]) == pytest.approx(7 * 120 / 72, abs=0.01)
    plt.close(fig)
    assert read_png_text(b"not a png") == {}


def test_animation_player_has_frames_controls_and_no_network():
    fig, ax = plt.subplots(figsize=(3, 2), dpi=50)
    (line,) = ax.plot([0, 1], [0, 0])
    html = animation.animation_html(fig, lambda i: line.set_ydata([0, i]), frames=4, fps=5)
    assert html.count('<button type="button" data-course-action=') == 5 and 'type="range"' in html
    assert len(re.findall(r'"iVBOR', html)) == 4  # four PNG frames
    assert "http" not in html and "font-awesome" not in html
    assert 'data-course-min-text-px="' in html


def test_animation_rejects_bad_arguments():
    fig, _ = plt.subplots()
    with pytest.raises(ValueError, match="frames"):
        animation.animation_html(fig, lambda i: None, frames=animation.MAX_FRAMES + 1)
    with pytest.raises(ValueError, match="fps"):
        animation.animation_html(fig, lambda i: None, frames=2, fps=0)
    plt.close(fig)


def test_status_rows_are_slowest_first():
    meta = {"a": {"exec_data": {"runtime": 2.0, "method": "cache", "succeeded": True}},
            "b": {"exec_data": {"runtime": 9.5, "method": "cache", "succeeded": False, "error": "boom"}},
            "c": {},  # a page without code is not listed
            "d": {"exec_data": {"runtime": None, "method": "cache", "succeeded": True}}}
    rows = exec_status_rows(meta)
    assert [r[0] for r in rows] == ["b", "a", "d"]
    assert rows[0][3] is False and rows[0][4] == "boom"
