"""The built book as a reader meets it: every page of ``_toc.yml`` opened in headless Chromium.

The book is served from ``_build/html`` on 127.0.0.1 and each page is opened in Debian's
``chromium`` driven by Playwright (``executable_path``; nothing downloads a browser). A page fails on
any of: it does not load; a console error; a request to another host; a cell output with a
traceback, a warning or a temp path; a missing image; raw LaTeX left unrendered; a 3D view whose
canvas stays blank, or an animated one that does not change; a 2D animation whose controls do not
change the frame; content wider than the text column; figure text smaller than 9 px as rendered.
A screenshot of every page is saved in ``_build/browser/`` (CI keeps it as an artifact).

Run it after ``make book``; ``make test`` does both (and says so when chromium is missing).
"""

from __future__ import annotations

import functools
import http.server
import re
import shutil
import threading
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest
import yaml

from course_pkg.viz.figure_audit import MIN_TEXT_KEY, read_png_text

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "_build" / "html"
SHOTS = ROOT / "_build" / "browser"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# The flags this machine needs (env skill): no sandbox as root, and no background connections.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
VIEWPORT = {"width": 1280, "height": 900}
MIN_TEXT_PX = 9.0
MAX_PAGE_BYTES = 3 * 1024 * 1024  # HTML of one page, frames and 3D scenes included

if CHROMIUM is None:
    pytest.skip("Debian's chromium is not installed: the browser test of the book is NOT run "
                "(apt-get install chromium)", allow_module_level=True)
playwright_sync = pytest.importorskip("playwright.sync_api")


def toc_pages() -> list[str]:
    """Every file of ``_toc.yml``, in reading order (``book/intro``, ``book/tools/index``, ...)."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text(encoding="utf-8"))
    out = [toc["root"]]

    def walk(entries):
        for e in entries or []:
            if "file" in e:
                out.append(e["file"])
            walk(e.get("sections"))
            walk(e.get("chapters"))

    for part in toc.get("parts", []):
        walk(part.get("chapters"))
    walk(toc.get("chapters"))
    return out


PAGES = toc_pages()

# --- the checks that run inside the page --------------------------------------------------------

# Text of every cell output, for tracebacks, warnings and temp paths.
_OUTPUTS_JS = """() => [...document.querySelectorAll('.cell_output')].map(e => e.innerText)"""

_IMAGES_JS = """() => [...document.images].filter(i => i.offsetParent !== null || i.closest('.cell_output'))
  .map(i => ({src: (i.currentSrc || i.src).slice(0, 300), ok: i.complete && i.naturalWidth > 0,
              natural: i.naturalWidth, shown: i.getBoundingClientRect().width,
              minText: i.dataset.courseMinTextPx || null}))"""

# Prose text (not code, not outputs, not MathJax's own output) that still looks like LaTeX.
_PROSE_JS = """() => {
  const root = document.querySelector('article') || document.body;
  const skip = n => n.closest('pre, code, script, style, mjx-container, .cell_output, .MathJax, .math');
  const walker = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
  const out = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    if (n.parentElement && !skip(n.parentElement) && n.textContent.trim()) out.push(n.textContent);
  }
  return out;
}"""

# Elements that stick out of the text column, or scroll sideways where scrolling was not chosen.
# Code (input cells and code blocks in the prose) keeps the theme's horizontal scroll, a design
# choice: code must not be re-wrapped. Outputs, tables, figures and prose must fit.
_WIDTH_JS = r"""() => {
  const article = document.querySelector('article.bd-article') || document.querySelector('article');
  if (!article) return ['no article element'];
  const right = article.getBoundingClientRect().right + 1;
  const out = [];
  const label = e => (e.className && typeof e.className === 'string' ? e.tagName.toLowerCase() + '.' +
      e.className.split(' ')[0] : e.tagName.toLowerCase()) + ': ' + (e.innerText || e.src || '').slice(0, 60);
  for (const e of article.querySelectorAll('*')) {
    if (e.closest('.cell_input, .MathJax, mjx-container, .headerlink, .course-meshcat')) continue;
    if (e.closest('div.highlight') && !e.closest('.cell_output')) continue;
    const r = e.getBoundingClientRect();
    if (r.width === 0) continue;
    if (r.right > right && !e.closest('.bd-toc, .sidebar, .margin')) { out.push('beyond the column: ' + label(e)); continue; }
    const style = getComputedStyle(e);
    if ((style.overflowX === 'auto' || style.overflowX === 'scroll') && e.scrollWidth > e.clientWidth + 1)
      out.push('scrolls sideways (' + e.scrollWidth + ' > ' + e.clientWidth + ' px): ' + label(e));
  }
  // Output wraps at the column by design; a table (a line of dashes) must fit without wrapping.
  const ctx = document.createElement('canvas').getContext('2d');
  for (const pre of article.querySelectorAll('.cell_output pre')) {
    const all = pre.innerText.split('\n');
    const rule = all.findIndex(l => /^\s*-{10,}\s*$/.test(l));
    if (rule < 0) continue;
    // The table: its header (the line above the rule) down to the first blank line.
    let end = all.findIndex((l, i) => i > rule && !l.trim());
    const lines = all.slice(Math.max(0, rule - 1), end < 0 ? all.length : end);
    const st = getComputedStyle(pre);
    ctx.font = st.fontSize + ' ' + st.fontFamily;
    const widest = Math.max(...lines.map(l => ctx.measureText(l).width));
    const room = pre.clientWidth - parseFloat(st.paddingLeft) - parseFloat(st.paddingRight);
    if (widest > room + 1) out.push('table wider than the column (' + Math.round(widest) + ' > ' +
                                    Math.round(room) + ' px): ' + lines[0].slice(0, 60));
  }
  return [...new Set(out)].slice(0, 20);
}"""

_MESHCAT_JS = """() => [...document.querySelectorAll('.course-meshcat iframe')].map((f, i) => {
  f.setAttribute('data-course-index', String(i));
  let animated = false;
  try {
    const cmds = f.contentWindow.COURSE_COMMANDS || [];
    animated = cmds.some(b => atob(b).includes('set_animation'));
  } catch (e) {}
  return {index: i, animated: animated};
})"""

_ANIMATION_JS = """() => [...document.querySelectorAll('.course-animation')].map((a, i) => {
  a.setAttribute('data-course-index', String(i));
  return i;
})"""

# --- the fixtures -------------------------------------------------------------------------------


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # keep pytest's output readable
        pass


@pytest.fixture(scope="session")
def book_url():
    if not (BUILD / "index.html").is_file():
        pytest.fail(f"{BUILD.relative_to(ROOT)} has no index.html: build the book first (make book)")
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                             functools.partial(_QuietHandler, directory=str(BUILD)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


@pytest.fixture(scope="session")
def browser():
    pw = playwright_sync.sync_playwright().start()
    b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
    yield b
    b.close()
    pw.stop()


def _pixels(png: bytes) -> np.ndarray:
    from io import BytesIO

    from PIL import Image

    return np.asarray(Image.open(BytesIO(png)).convert("RGB"), dtype=np.int16)


def _not_blank(img: np.ndarray) -> bool:
    """True when the image holds structure: pixels far from their row's typical colour (a
    background gradient alone has none)."""
    med = np.median(img, axis=1, keepdims=True)
    far = np.abs(img - med).max(axis=2) > 40
    return far.mean() > 0.002


def _changed(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and (np.abs(a - b).max(axis=2) > 30).mean() > 0.0005


# --- pure checks (tested on their own below) ------------------------------------------------------

_BAD_OUTPUT = [
    (re.compile(r"Traceback \(most recent call last\)|^\w+Error: ", re.M), "a traceback"),
    (re.compile(r"\b[A-Z]\w*Warning\b"), "a warning"),
    (re.compile(r"(/tmp/|/var/folders/|\\AppData\\Local\\Temp|site-packages/)"), "a temp or install path"),
]
_RAW_MATH = re.compile(r"\$\$|\\(begin|end)\{|\\(frac|dot|ddot|hat|theta|sum|left|right|mathbf|tau|omega|alpha)\b"
                       r"|\\[()\[\]]|(?<![\\$\w])\$[^$\s][^$\n]{0,80}\$(?!\w)")


def output_problems(texts: list[str]) -> list[str]:
    """What is wrong with these cell outputs (tracebacks, warnings, temp paths)."""
    out = []
    for t in texts:
        for pattern, what in _BAD_OUTPUT:
            m = pattern.search(t)
            if m:
                line = next(l for l in t.splitlines() if m.group(0) in l) if m.group(0).strip() else m.group(0)
                out.append(f"output with {what}: {line.strip()[:100]!r}")
    return out


def raw_math_problems(texts: list[str]) -> list[str]:
    """Prose fragments that still look like LaTeX source."""
    return [f"raw math: {t.strip()[:80]!r}" for t in texts if _RAW_MATH.search(t)]


def figure_text_problems(images: list[dict], build: Path) -> list[str]:
    """Output figures whose smallest text renders below ``MIN_TEXT_PX`` (or that carry no record)."""
    out = []
    for im in images:
        if not im["ok"]:
            out.append(f"missing image: {im['src']}")
            continue
        src = urlparse(im["src"])
        if im.get("minText") is not None:  # a frame of a 2D animation records it on the element
            px, name = float(im["minText"]), "animation frame"
        else:
            if src.scheme == "data" or not src.path.endswith(".png") or "/_images/" not in src.path:
                continue
            path = build / src.path.lstrip("/")
            meta = read_png_text(path.read_bytes()) if path.is_file() else {}
            if MIN_TEXT_KEY not in meta:
                continue  # not a matplotlib figure (a photograph, a logo)
            px, name = float(meta[MIN_TEXT_KEY]), Path(src.path).name
        scale = im["shown"] / im["natural"] if im["natural"] else 1.0
        if np.isfinite(px) and px * scale < MIN_TEXT_PX:
            out.append(f"figure text {px * scale:.1f} px < {MIN_TEXT_PX:g} px as shown "
                       f"({name}, {im['shown']:.0f} of {im['natural']} px wide)")
    return out


# --- the test -------------------------------------------------------------------------------------


@pytest.mark.parametrize("page_file", PAGES)
def test_page(page_file, book_url, browser):
    problems: list[str] = []
    context = browser.new_context(viewport=VIEWPORT)
    page = context.new_page()
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text[:160]}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {str(e)[:160]}"))

    def route(r):
        u = urlparse(r.request.url)
        if u.scheme in ("http", "https", "ws", "wss") and u.hostname not in ("127.0.0.1", "localhost"):
            problems.append(f"request off localhost: {r.request.url[:120]}")
            return r.abort()
        return r.continue_()

    page.route("**/*", route)
    html_file = BUILD / f"{page_file}.html"
    if html_file.is_file() and html_file.stat().st_size > MAX_PAGE_BYTES:
        problems.append(f"page weighs {html_file.stat().st_size / 2**20:.2f} MB of HTML "
                        f"(at most {MAX_PAGE_BYTES / 2**20:g} MB)")
    url = f"{book_url}/{page_file}.html"
    try:
        response = page.goto(url, wait_until="load", timeout=60_000)
        if response is None or response.status != 200:
            pytest.fail(f"{page_file}: did not load ({response.status if response else 'no response'})")
        page.wait_for_function("() => !window.MathJax || (window.MathJax.startup && window.MathJax.startup.promise)",
                               timeout=30_000)
        page.evaluate("() => window.MathJax ? window.MathJax.startup.promise : null")

        problems += output_problems(page.evaluate(_OUTPUTS_JS))
        problems += raw_math_problems(page.evaluate(_PROSE_JS))
        problems += figure_text_problems(page.evaluate(_IMAGES_JS), BUILD)
        problems += page.evaluate(_WIDTH_JS)

        for view in page.evaluate(_MESHCAT_JS):
            frame = page.locator(f'.course-meshcat iframe[data-course-index="{view["index"]}"]')
            frame.scroll_into_view_if_needed()
            inner = frame.content_frame
            try:
                inner.locator('body[data-course-ready="1"]').wait_for(timeout=30_000)
            except Exception:
                problems.append(f"3D view {view['index']}: the viewer never started")
                continue
            page.wait_for_timeout(800)
            first = _pixels(frame.screenshot())
            if not _not_blank(first):
                problems.append(f"3D view {view['index']}: the canvas is blank")
            if view["animated"]:
                page.wait_for_timeout(2000)
                if not _changed(first, _pixels(frame.screenshot())):
                    problems.append(f"3D view {view['index']}: the animation does not change when played")

        for i in page.evaluate(_ANIMATION_JS):
            player = page.locator(f'.course-animation[data-course-index="{i}"]')
            player.scroll_into_view_if_needed()
            img = player.locator("img.course-animation-frame")
            before = img.get_attribute("src")
            player.locator("button[data-course-action='next']").click()
            player.locator("button[data-course-action='next']").click()
            if img.get_attribute("src") == before:
                problems.append(f"2D animation {i}: 'next' does not change the frame")
            player.locator("input[type='range']").evaluate(
                "s => { s.value = '0'; s.dispatchEvent(new Event('input')); }")
            if img.get_attribute("src") != before:
                problems.append(f"2D animation {i}: the slider does not go back to the first frame")

        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / (page_file.replace("/", "__") + ".png")), full_page=True)
    finally:
        context.close()
    SHOTS.mkdir(parents=True, exist_ok=True)
    (SHOTS / (page_file.replace("/", "__") + ".problems.txt")).write_text("\n".join(problems) + "\n")
    assert not problems, f"{page_file}:\n  " + "\n  ".join(problems)


# --- the checks can fail ---------------------------------------------------------------------------


def test_output_check_catches_tracebacks_warnings_and_temp_paths():
    assert output_problems(["Traceback (most recent call last):\n  ...\nValueError: x"])
    assert output_problems(["/tmp/ipykernel_1/123.py:4: RuntimeWarning: divide by zero"])
    assert output_problems(["saved to /tmp/tmpab12/x.json"])
    assert not output_problems(["[PASSED] tools.forward_kinematics (12 cases)", "0.31 cm vs 1.27 cm"])


def test_raw_math_check():
    assert raw_math_problems(["+ G(\\theta) = \\tau"])
    assert raw_math_problems(["where $x_1$ is"])
    assert raw_math_problems(["$$", "\\begin{aligned}"])
    assert not raw_math_problems(["costs 5 $ per unit and 3 $ more", "plain prose"])


def test_blank_and_change_detection():
    grad = np.repeat(np.linspace(200, 240, 100)[:, None, None], 120, axis=1).repeat(3, axis=2).astype(np.int16)
    assert not _not_blank(grad)
    drawn = grad.copy()
    drawn[40:60, 50:70] = [200, 30, 30]
    assert _not_blank(drawn)
    assert _changed(grad, drawn) and not _changed(drawn, drawn.copy())


def test_figure_text_check():
    small = {"src": "data:image/png;base64,xx", "ok": True, "natural": 800, "shown": 400, "minText": "12"}
    assert figure_text_problems([small], BUILD)          # 12 px drawn, shown at half size: 6 px
    assert not figure_text_problems([dict(small, shown=800)], BUILD)
    assert figure_text_problems([dict(small, ok=False)], BUILD)  # a missing image


def test_toc_lists_every_page():
    on_disk = {str(p.relative_to(ROOT).with_suffix("")) for p in (ROOT / "book").rglob("*")
               if p.suffix in (".md", ".ipynb") and ".ipynb_checkpoints" not in p.parts}
    assert on_disk == set(PAGES), f"pages not in _toc.yml: {sorted(on_disk - set(PAGES))}; " \
                                  f"missing files: {sorted(set(PAGES) - on_disk)}"


def test_width_check_catches_a_wide_table_and_spares_prose(browser):
    page = browser.new_page(viewport=VIEWPORT)
    table = "row  kind  paper  ours\n" + "-" * 30 + "\n" + "x" * 200 + "\n\n" + "a long prose line " * 20
    prose = "no table here, just " * 30
    page.set_content(f"""<article class="bd-article" style="width:500px">
      <div class="cell_output"><pre style="white-space:pre-wrap">{table}</pre></div>
      <div class="cell_output"><pre style="white-space:pre-wrap">{prose}</pre></div>
      <div style="width:900px">too wide</div></article>""")
    problems = page.evaluate(_WIDTH_JS)
    page.close()
    assert any(p.startswith("table wider than the column") for p in problems)
    assert any(p.startswith("beyond the column") for p in problems)
    assert sum(p.startswith("table wider") for p in problems) == 1  # the prose output is not a table
