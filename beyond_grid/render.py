"""Top-down pictures of a rollout, drawn with Pillow (pybullet's own CPU
renderer is far too slow in DIRECT mode).

Solid tiles are dark, the floor light, changed (`E`) surface tiles tinted;
every live object is drawn in its template's colour and shape, moving ones
with a line for their heading, held objects as a dot on their holder; the
score and the time run along the top. A still picture (`.png`) also traces
the path of the first player object.
"""
from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageColor, ImageDraw, ImageFont

FPS = 60
FLOOR = (238, 236, 228)
WALL = (70, 72, 80)
CHANGED = (196, 214, 170)       # an `E` surface tile: cut, cleaned, visited
TEXT = (20, 20, 24)
BANNER = 22                     # pixels of text band above the arena


class Painter:
    def __init__(self, spec, level, max_side: int = 520):
        self.spec = spec
        self.level = level
        self.W, self.H = float(spec.width), float(spec.height)
        self.scale = max(8.0, min(48.0, max_side / max(self.W, self.H)))
        self.w = int(round(self.W * self.scale))
        self.h = int(round(self.H * self.scale))
        self.font = ImageFont.load_default()
        self.colours = [ImageColor.getrgb("#" + t.color.lstrip("#")) for t in spec.templates]
        self.moving = [t.script is not None or t.name == spec.player for t in spec.templates]
        self._background = self._static()

    def px(self, x: float, y: float) -> tuple[float, float]:
        return (x + self.W / 2) * self.scale, BANNER + (self.H / 2 - y) * self.scale

    def _cell(self, d, i: int, j: int, fill):
        x0, y0 = self.px(j - self.W / 2, i + 1 - self.H / 2)
        x1, y1 = self.px(j + 1 - self.W / 2, i - self.H / 2)
        d.rectangle([x0, y0, x1 - 1, y1 - 1], fill=fill)

    def _static(self) -> Image.Image:
        img = Image.new("RGB", (self.w, self.h + BANNER), FLOOR)
        d = ImageDraw.Draw(img)
        solid = self.level.solid
        for i in range(solid.shape[0]):
            for j in range(solid.shape[1]):
                if solid[i, j]:
                    self._cell(d, i, j, WALL)
        d.rectangle([0, 0, self.w, BANNER - 1], fill=(255, 255, 255))
        return img

    def draw(self, state, trail: list | None = None) -> Image.Image:
        img = self._background.copy()
        d = ImageDraw.Draw(img)
        solid = self.level.solid
        surface = state.surface
        for i, j in zip(*((surface == "E") & ~solid).nonzero()):
            self._cell(d, int(i), int(j), CHANGED)
        if trail and len(trail) > 1:
            d.line([self.px(x, y) for x, y in trail], fill=(90, 120, 220), width=2)
        for o in state.objects():
            if state.holder[o] >= 0:
                continue
            self._object(d, state, o)
        secs = state.frame / FPS
        d.text((6, 5), f"{self.spec.name}  seed {state.seed}   score {format_score(state.score)}   "
                       f"t {secs:5.1f}s", fill=TEXT, font=self.font)
        return img

    def _object(self, d, state, o: int):
        t = int(state.tpl[o])
        tpl = self.spec.templates[t]
        colour = self.colours[t]
        outline = tuple(max(0, c - 80) for c in colour)
        x, y = float(state.x[o]), float(state.y[o])
        s = self.scale
        if tpl.shape.box:
            sx, sy = tpl.shape.extent
            x0, y0 = self.px(x - sx / 2, y + sy / 2)
            x1, y1 = self.px(x + sx / 2, y - sy / 2)
            d.rectangle([x0, y0, x1, y1], fill=colour, outline=outline)
        else:
            cx, cy = self.px(x, y)
            r = tpl.radius * s
            d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=colour, outline=outline)
        cx, cy = self.px(x, y)
        r = tpl.radius * s
        if self.moving[t]:
            fx, fy = float(state.hx[o]), float(state.hy[o])
            d.line([cx, cy, cx + fx * r * 1.4, cy - fy * r * 1.4], fill=TEXT, width=max(2, int(s / 14)))
        held = int(state.equipped[o])
        if held >= 0:
            hr = max(3.0, self.spec.templates[int(state.tpl[held])].radius * s * 0.7)
            d.ellipse([cx - hr, cy - hr, cx + hr, cy + hr], fill=self.colours[int(state.tpl[held])],
                      outline=TEXT)


def format_score(v: float) -> str:
    """A score as a picture or page shows it: whole numbers without a point."""
    return str(int(v)) if float(v).is_integer() else f"{v:.1f}"


def check_output(out: str | Path) -> str:
    """The suffix of a picture file `record` can write (before any rollout);
    ValueError naming what is wrong otherwise."""
    suffix = Path(out).suffix.lower()
    if suffix not in (".gif", ".mp4", ".png"):
        raise ValueError(f"{out}: the output must end in .gif, .mp4 or .png")
    if suffix == ".mp4":
        try:
            import imageio.v2  # noqa: F401
        except ImportError:  # pragma: no cover - depends on the install
            raise ValueError(f"{out}: writing .mp4 needs the 'viz' extra "
                             "(pip install 'beyond-grid[viz]')") from None
    return suffix


def _player_index(game) -> int:
    return [t.name for t in game.spec.templates].index(game.spec.player)


def record(game, policy, seed: int, out: str | Path, every: int = 3, frame: int | None = None,
           progress=None) -> dict:
    """Play `policy` on `seed` and write `out`: an animated .gif or .mp4 (one
    picture every `every` frames, played back in real time) or a still .png
    (the frame `frame`, default the last, with the path so far)."""
    out = Path(out)
    suffix = check_output(out)
    ep = game.episode(seed, policy)
    st = ep.state
    painter = Painter(game.spec, st.level)
    player = _player_index(game)
    mine = [o for o in st.objects() if st.tpl[o] == player]
    me = mine[0] if mine else None
    pictures, trail = [], []
    last = frame if frame is not None else ep.frames_limit
    if suffix != ".png":
        pictures.append(painter.draw(ep.state))
    while not ep.done and ep.frame < last:
        ep.step()
        st = ep.state
        if me is not None and st.alive[me] and st.tpl[me] == player:
            trail.append((float(st.x[me]), float(st.y[me])))
        if suffix != ".png" and (ep.frame % every == 0 or ep.done):
            pictures.append(painter.draw(st))
        if progress is not None:
            progress(ep.frame, ep.frames_limit)
    if suffix == ".png":
        painter.draw(ep.state, trail).save(out)
    elif suffix == ".gif":
        duration = int(round(1000 * every / FPS))
        pictures[0].save(out, save_all=True, append_images=pictures[1:], duration=duration, loop=0,
                         optimize=False)
    else:
        import imageio.v2 as imageio
        import numpy as np
        with imageio.get_writer(out, fps=FPS / every, macro_block_size=1) as w:
            for p in pictures:
                w.append_data(np.asarray(p))
    return {"score": ep.score, "frames": ep.frame, "file": str(out), "seed": seed}
