"""The search-progress picture: best score over time, a step line.

Drawn with matplotlib when it is installed (the `viz` extra), otherwise with
Pillow (a core dependency), so every search leaves a picture.
"""
from __future__ import annotations

from pathlib import Path


def progress_png(points: list[tuple[float, float]], end: float, path: str | Path, title: str) -> str:
    """`points`: (elapsed seconds, new best score) in time order; `end`: when
    the search stopped. Returns which library drew it."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        _pillow(points, end, Path(path), title)
        return "pillow"
    xs, ys = _steps(points, end)
    fig, ax = plt.subplots(figsize=(6, 3.2), dpi=100)
    ax.plot(xs, ys, drawstyle="steps-post", color="#3b6fd4")
    ax.set_xlabel("elapsed (s)")
    ax.set_ylabel("best score (min over seeds)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return "matplotlib"


def _steps(points, end):
    xs = [p[0] for p in points] + [max(end, points[-1][0] if points else 0.0)]
    ys = [p[1] for p in points] + [points[-1][1] if points else 0.0]
    return xs, ys


def _pillow(points, end, path: Path, title: str):
    from PIL import Image, ImageDraw, ImageFont
    w, h, left, right, top, bottom = 600, 320, 60, 20, 30, 40
    img = Image.new("RGB", (w, h), (255, 255, 255))
    d = ImageDraw.Draw(img)
    font = ImageFont.load_default()
    d.text((left, 8), title, fill=(20, 20, 24), font=font)
    x1 = max(end, points[-1][0] if points else 0.0, 1e-9)
    ys = [p[1] for p in points] or [0.0]
    y0, y1 = min(0.0, min(ys)), max(ys)
    if y1 <= y0:
        y1 = y0 + 1.0

    def px(x, y):
        return (left + (w - left - right) * x / x1,
                h - bottom - (h - top - bottom) * (y - y0) / (y1 - y0))

    d.rectangle([left, top, w - right, h - bottom], outline=(120, 120, 120))
    for k in range(5):
        yv = y0 + (y1 - y0) * k / 4
        _, yp = px(0, yv)
        d.line([left - 4, yp, left, yp], fill=(120, 120, 120))
        d.text((4, yp - 6), f"{yv:g}", fill=(20, 20, 24), font=font)
        xv = x1 * k / 4
        xp, _ = px(xv, y0)
        d.line([xp, h - bottom, xp, h - bottom + 4], fill=(120, 120, 120))
        d.text((xp - 10, h - bottom + 6), f"{xv:.0f}s", fill=(20, 20, 24), font=font)
    d.text((w // 2 - 60, h - 16), "elapsed; best score (min over seeds)", fill=(20, 20, 24), font=font)
    if points:
        xs, yv = _steps(points, end)
        line = []
        for i, (x, y) in enumerate(zip(xs, yv)):
            if i:
                line.append(px(x, yv[i - 1]))
            line.append(px(x, y))
        d.line(line, fill=(59, 111, 212), width=2)
    img.save(path)


__all__ = ["progress_png"]
