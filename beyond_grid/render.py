"""Top-down pictures of a rollout, drawn with Pillow (pybullet's own CPU
renderer is far too slow in DIRECT mode).

Walls and obstacles are dark, the floor light, set tiles tinted; every live
object is drawn in its spec colour with its outline, characters with a line
for their facing, held objects as a dot on their holder; the score and the
time run along the top. A still picture (`.png`) also traces the path of the
character under test.
"""
from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageColor, ImageDraw, ImageFont

from beyond_grid.world import HZ

FLOOR = (238, 236, 228)
WALL = (70, 72, 80)
TILE_SET = (150, 196, 120)
TILE_CLEAR = (226, 232, 214)
TEXT = (20, 20, 24)
BANNER = 22  # pixels of text band above the arena


class Painter:
    def __init__(self, level, scale: float | None = None, max_side: int = 520):
        self.level = level
        hw, hh = level.half
        self.margin = m = level.spec.arena.wall_thickness   # the outer walls stand outside the arena
        side = max(2 * (hw + m), 2 * (hh + m))
        self.scale = scale or max(4.0, min(40.0, max_side / side))
        self.w = int(round(2 * (hw + m) * self.scale))
        self.h = int(round(2 * (hh + m) * self.scale))
        self.font = ImageFont.load_default()
        self._background = self._static()

    def px(self, x: float, y: float) -> tuple[float, float]:
        hw, hh = self.level.half
        m = self.margin
        return (x + hw + m) * self.scale, BANNER + (hh + m - y) * self.scale

    def _static(self) -> Image.Image:
        img = Image.new("RGB", (self.w, self.h + BANNER), FLOOR)
        d = ImageDraw.Draw(img)
        self._walls(d)
        d.rectangle([0, 0, self.w, BANNER - 1], fill=(255, 255, 255))
        return img

    def draw(self, ep, trail: list | None = None) -> Image.Image:
        img = self._background.copy()
        d = ImageDraw.Draw(img)
        lv = self.level
        if ep.tiles is not None:
            t = ep.spec.tiles
            ox, oy = lv.tile_origin
            for i in range(lv.tile_shape[0]):
                for j in range(lv.tile_shape[1]):
                    if not lv.tile_set[i, j]:
                        continue
                    x0, y0 = self.px(ox + i * t.cell, oy + (j + 1) * t.cell)
                    x1, y1 = self.px(ox + (i + 1) * t.cell, oy + j * t.cell)
                    d.rectangle([x0 + 1, y0 + 1, x1 - 1, y1 - 1],
                                fill=TILE_SET if ep.tiles[i, j] else TILE_CLEAR)
            self._walls(d)  # again, over the tiles
        if trail and len(trail) > 1:
            d.line([self.px(x, y) for x, y in trail], fill=(90, 120, 220), width=2)
        # ghosts (goal regions, markers, cheese) under the solid things
        for th in sorted(ep.things, key=lambda t: t.obj.body != "ghost"):
            if not th.alive or th.held_by is not None:
                continue
            self._thing(d, ep, th)
        secs = ep.frame / HZ
        extra = "".join(f"   {k} {format_score(v)}" for k, v in ep.vars.items())
        d.text((6, 5), f"{ep.spec.name}  seed {ep.seed}   score {format_score(ep.score)}   "
                       f"t {secs:5.1f}s{extra}", fill=TEXT, font=self.font)
        return img

    def _walls(self, d):
        """Walls and pillars."""
        for cx, cy, hx, hy, _h in self.level.boxes:
            x0, y0 = self.px(cx - hx, cy + hy)
            x1, y1 = self.px(cx + hx, cy - hy)
            d.rectangle([x0, y0, x1, y1], fill=WALL)
        for cx, cy, r, _h in self.level.cylinders:
            x0, y0 = self.px(cx - r, cy + r)
            x1, y1 = self.px(cx + r, cy - r)
            d.ellipse([x0, y0, x1, y1], fill=WALL)

    def _thing(self, d, ep, th):
        obj = th.obj
        colour = ImageColor.getrgb(obj.colour)
        outline = tuple(max(0, c - 80) for c in colour)
        x, y = th.pos
        s = self.scale
        if obj.shape == "cuboid":
            hx, hy = obj.half_extents[0], obj.half_extents[1]
            x0, y0 = self.px(x - hx, y + hy)
            x1, y1 = self.px(x + hx, y - hy)
            d.rectangle([x0, y0, x1, y1], fill=colour, outline=outline)
        else:
            cx, cy = self.px(x, y)
            r = obj.radius * s
            if obj.body == "ghost" and not obj.rays:
                d.ellipse([cx - r, cy - r, cx + r, cy + r], outline=colour, width=max(2, int(s / 8)))
                d.line([cx - r, cy, cx + r, cy], fill=colour)
                d.line([cx, cy - r, cx, cy + r], fill=colour)
            else:
                d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=colour, outline=outline)
        if th.char is not None:
            cx, cy = self.px(x, y)
            r = obj.radius * s
            d.line([cx, cy, cx + th.fx * r * 1.4, cy - th.fy * r * 1.4], fill=TEXT, width=max(2, int(s / 10)))
        if th.holding is not None:
            held = ep.things[th.holding]
            cx, cy = self.px(x, y)
            r = max(3.0, held.obj.radius * s * 0.7)
            hc = ImageColor.getrgb(held.obj.colour)
            d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=hc, outline=TEXT)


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


def record(game, policy, seed: int, out: str | Path, every: int = 3, frame: int | None = None,
           progress=None) -> dict:
    """Play `policy` on `seed` and write `out`: an animated .gif or .mp4 (one
    picture every `every` frames, played back in real time) or a still .png
    (the frame `frame`, default the last, with the path so far)."""
    out = Path(out)
    suffix = check_output(out)
    ep = game.episode(seed, policy)
    painter = Painter(ep.level)
    pictures = []
    trail = []
    me = [th for th in ep.things if th.char is not None and th.char.is_policy]
    last = frame if frame is not None else ep.frames_limit
    if suffix != ".png":
        pictures.append(painter.draw(ep))
    while not ep.done and ep.frame < last:
        ep.step()
        if me and me[0].alive:
            trail.append(me[0].pos)
        if suffix != ".png" and (ep.frame % every == 0 or ep.done):
            pictures.append(painter.draw(ep))
        if progress is not None:
            progress(ep.frame, ep.frames_limit)
    if suffix == ".png":
        painter.draw(ep, trail).save(out)
    elif suffix == ".gif":
        duration = int(round(1000 * every / HZ))
        pictures[0].save(out, save_all=True, append_images=pictures[1:], duration=duration, loop=0,
                         optimize=False)
    else:
        import imageio.v2 as imageio
        import numpy as np
        with imageio.get_writer(out, fps=HZ / every, macro_block_size=1) as w:
            for p in pictures:
                w.append_data(np.asarray(p))
    return {"score": ep.score, "frames": ep.frame, "file": str(out)}
