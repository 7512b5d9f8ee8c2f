"""Matplotlib animations as a light, self-contained HTML player: the frames are inlined as palette
PNGs and a few lines of JavaScript step through them. They play in Jupyter and in the built book
with no network, no server and no icon font (matplotlib's own ``to_jshtml`` links a CDN stylesheet
and stores full-colour frames, 2–3 MB for a one-minute run).
"""

from __future__ import annotations

import base64
import io
import json
import uuid

from course_pkg.validation import positive, positive_int

#: A page embeds every frame: keep animations short (the book's pages stay under 3 MB).
MAX_FRAMES = 200


def _frame_png(fig, dpi: float) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    # Line plots use few colours: a 96-colour palette is visually the same and ~4x smaller.
    img = Image.open(io.BytesIO(buf.getvalue())).convert("RGB").quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    out = io.BytesIO()
    img.save(out, format="png", optimize=True)
    return out.getvalue()


def animation_html(fig, frame, frames: int, fps: float = 8.0, dpi: float | None = None) -> str:
    """HTML of ``frame(i)`` drawn on ``fig`` for i in range(``frames``) at ``fps``; closes ``fig``.

    The player has first / previous / play / next / last buttons and a slider; it shows the
    figure at the page's width (never wider). ``dpi`` defaults to 100, at which a figure 7 in wide
    fills the book's text column and 9 pt text stays readable.
    """
    import matplotlib.pyplot as plt

    from course_pkg.viz.figure_audit import min_text_px

    frames = positive_int("frames", frames)
    if frames > MAX_FRAMES:
        raise ValueError(f"frames must be at most {MAX_FRAMES} (every frame is inlined), got {frames}")
    fps = positive("fps", fps)
    dpi = 100.0 if dpi is None else positive("dpi", dpi)
    data = []
    for i in range(frames):
        frame(i)
        data.append(base64.b64encode(_frame_png(fig, dpi)).decode("ascii"))
    smallest = min_text_px(fig, dpi)
    width_px = int(round(fig.get_figwidth() * dpi))
    plt.close(fig)
    uid = "course-anim-" + uuid.uuid4().hex[:10]
    buttons = "".join(
        f'<button type="button" data-course-action="{a}" title="{t}" '
        f'style="min-width:2.4em;margin-right:4px">{s}</button>'
        for a, s, t in (("first", "&#x23EE;", "first frame"), ("prev", "&#x25C0;", "previous frame"),
                        ("play", "&#x25B6;", "play / pause"), ("next", "&#x25B6;&#x7C;", "next frame"),
                        ("last", "&#x23ED;", "last frame")))
    return f"""<div class="course-animation" id="{uid}" style="max-width:{width_px}px">
<img class="course-animation-frame" alt="animation frame" data-course-min-text-px="{smallest:.2f}"
 data-course-natural-width="{width_px}" style="width:100%;height:auto;display:block"
 src="data:image/png;base64,{data[0]}">
<div style="display:flex;align-items:center;flex-wrap:wrap;gap:4px;margin-top:4px">{buttons}
<input type="range" min="0" max="{frames - 1}" value="0" aria-label="frame" style="flex:1;min-width:8em">
<span class="course-animation-label" style="font-family:monospace;font-size:0.85em">1 / {frames}</span></div>
<script>(function () {{
  var root = document.getElementById("{uid}"), frames = {json.dumps(data)};
  var img = root.querySelector("img"), slider = root.querySelector("input"), label = root.querySelector("span");
  var play = root.querySelector('[data-course-action="play"]'), i = 0, timer = null;
  function show(k) {{
    i = Math.max(0, Math.min(frames.length - 1, k));
    img.src = "data:image/png;base64," + frames[i]; slider.value = i; label.textContent = (i + 1) + " / " + frames.length;
  }}
  function stop() {{ if (timer) {{ clearInterval(timer); timer = null; }} play.innerHTML = "&#x25B6;"; }}
  play.onclick = function () {{
    if (timer) {{ stop(); return; }}
    if (i >= frames.length - 1) show(0);
    play.innerHTML = "&#x23F8;";
    timer = setInterval(function () {{ if (i >= frames.length - 1) stop(); else show(i + 1); }}, {1000.0 / fps:.1f});
  }};
  root.querySelector('[data-course-action="first"]').onclick = function () {{ stop(); show(0); }};
  root.querySelector('[data-course-action="prev"]').onclick = function () {{ stop(); show(i - 1); }};
  root.querySelector('[data-course-action="next"]').onclick = function () {{ stop(); show(i + 1); }};
  root.querySelector('[data-course-action="last"]').onclick = function () {{ stop(); show(frames.length - 1); }};
  slider.oninput = function () {{ stop(); show(parseInt(slider.value, 10)); }};
}})();</script></div>"""
