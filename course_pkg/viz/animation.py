"""Matplotlib animations as self-contained HTML (a JavaScript player with the frames inlined): they
play in Jupyter and in the built book with no network and no server."""

from __future__ import annotations

from course_pkg.validation import positive, positive_int


def animation_html(fig, frame, frames: int, fps: float = 8.0) -> str:
    """HTML of ``frame(i)`` drawn on ``fig`` for i in range(``frames``) at ``fps``; closes ``fig``."""
    import matplotlib.pyplot as plt
    from matplotlib import animation

    frames = positive_int("frames", frames)
    fps = positive("fps", fps)
    anim = animation.FuncAnimation(fig, frame, frames=frames, interval=1000 / fps, blit=False)
    html = anim.to_jshtml(fps=fps, default_mode="once")
    plt.close(fig)
    return html
