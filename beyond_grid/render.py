"""Top-down pictures of a rollout, drawn with Pillow (pybullet's own CPU
renderer is far too slow in DIRECT mode).

Solid tiles are dark, the floor light, changed (`E`) surface tiles tinted;
every live object is drawn in its template's colour and shape, moving ones
with a line for their heading, held objects as a dot on their holder; the
score and the time run along the top. A still picture (`.png`) shows the
whole episode at once (`Painter.story`): the policy's object's path coloured
by time (blue at the start, through magenta, to orange at the end), a ring
where it started, a mark where its score changed (green up, red down; at
most MAX_MARKS of them, so a coverage game's thousands are left to its tinted
tiles), a cross where it died, and every other moving object's path faint in
its own colour.
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from PIL import Image, ImageColor, ImageDraw, ImageFont

FPS = 60
FLOOR = (238, 236, 228)
WALL = (70, 72, 80)
CHANGED = (196, 214, 170)       # an `E` surface tile: cut, cleaned, visited
TEXT = (20, 20, 24)
BANNER = 22                     # pixels of text band above the arena
START, MIDDLE, END = (40, 90, 220), (200, 50, 170), (250, 150, 20)   # a path's colour over time
GAIN, LOSS, DEATH = (20, 150, 60), (210, 30, 30), (200, 0, 0)
MAX_MARKS = 60                  # score changes marked on a still picture, at most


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

    def draw(self, state) -> Image.Image:
        img, d = self._scene(state)
        self._banner(d, state, f"t {state.frame / FPS:5.1f}s")
        return img

    def _scene(self, state, paths: Sequence = ()) -> tuple[Image.Image, ImageDraw.ImageDraw]:
        """The level, its changed tiles, `paths` ((template, points): drawn
        faint, under the objects) and the objects not held."""
        img = self._background.copy()
        d = ImageDraw.Draw(img)
        for i, j in zip(*((state.surface == "E") & ~self.level.solid).nonzero()):
            self._cell(d, int(i), int(j), CHANGED)
        for t, pts in paths:
            if len(pts) > 1:
                faint = tuple(int(c + (255 - c) * 0.55) for c in self.colours[t])
                d.line([self.px(x, y) for x, y in pts], fill=faint, width=1)
        for o in state.objects():
            if state.holder[o] < 0:
                self._object(d, state, o)
        return img, d

    def _banner(self, d, state, end: str) -> None:
        d.text((6, 5), f"{self.spec.name}  seed {state.seed}   score {format_score(state.score)}   {end}",
               fill=TEXT, font=self.font)

    def story(self, state, path: list, others: list, marks: list, death) -> Image.Image:
        """The still picture of an episode (or of its first `state.frame`
        frames): `path` the policy's object's positions, frame by frame;
        `others` the other moving objects' paths, as (template, points);
        `marks` (x, y, change) where the score changed; `death` (x, y,
        frame) where the policy's object died, or None."""
        img, d = self._scene(state, others)
        xy = [self.px(x, y) for x, y in path]
        for k in range(len(xy) - 1):
            d.line([xy[k], xy[k + 1]], fill=_time_colour(k / max(1, len(xy) - 2)), width=3)
        if xy:
            r = max(4.0, self.scale * 0.3)
            (sx, sy) = xy[0]
            d.ellipse([sx - r, sy - r, sx + r, sy + r], outline=START, width=2)
        if len(marks) <= MAX_MARKS:
            for x, y, change in marks:
                cx, cy = self.px(x, y)
                r = max(3.0, self.scale * 0.15)
                d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=GAIN if change > 0 else LOSS, outline=TEXT)
        if death is not None:
            cx, cy = self.px(death[0], death[1])
            r = max(5.0, self.scale * 0.35)
            d.line([cx - r, cy - r, cx + r, cy + r], fill=DEATH, width=3)
            d.line([cx - r, cy + r, cx + r, cy - r], fill=DEATH, width=3)
        self._banner(d, state, f"died at {death[2] / FPS:.1f}s" if death is not None
                     else f"t {state.frame / FPS:.1f}s")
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


def _time_colour(u: float) -> tuple[int, int, int]:
    """A path's colour at fraction u of its time: START, MIDDLE, END."""
    a, b, v = (START, MIDDLE, 2 * u) if u < 0.5 else (MIDDLE, END, 2 * u - 1)
    return tuple(int(round(p + (q - p) * v)) for p, q in zip(a, b))      # type: ignore[return-value]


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
    (the whole episode up to `frame`, default its end: `Painter.story`)."""
    out = Path(out)
    suffix = check_output(out)
    ep = game.episode(seed, policy)
    st = ep.state
    painter = Painter(game.spec, st.level)
    player = _player_index(game)
    mine = [o for o in st.objects() if st.tpl[o] == player]
    me = mine[0] if mine else None
    still = suffix == ".png"
    paths = _Paths(painter, st, me) if still else None
    pictures = []
    last = frame if frame is not None else ep.frames_limit
    if not still:
        pictures.append(painter.draw(ep.state))
    while not ep.done and ep.frame < last:
        score = ep.score
        ep.step()
        st = ep.state
        if paths is not None:
            paths.add(st, ep.score - score)
        elif ep.frame % every == 0 or ep.done:
            pictures.append(painter.draw(st))
        if progress is not None:
            progress(ep.frame, ep.frames_limit)
    info = {"score": ep.score, "frames": ep.frame, "file": str(out), "seed": seed}
    if paths is not None:
        painter.story(st, paths.path, paths.others(), paths.marks, paths.death).save(out)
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
    return info


class _Paths:
    """Where everything went, frame by frame, for a still picture: the
    policy's object's path, score changes and death; the other moving
    objects' paths (a slot's path ends when its object dies, and a new one
    begins when the slot is reused)."""

    def __init__(self, painter: Painter, st, me: int | None):
        self.moving = painter.moving
        self.me, self.tpl = me, (None if me is None else int(st.tpl[me]))
        self.path: list[tuple[float, float]] = []
        self.marks: list[tuple[float, float, float]] = []
        self.death: tuple[float, float, int] | None = None
        self.done: list[tuple[int, list]] = []
        self.open: dict[int, tuple[int, list]] = {}
        self._others(st)
        if me is not None:
            self.path.append((float(st.x[me]), float(st.y[me])))

    def _others(self, st):
        live = set()
        for o in st.objects():
            t = int(st.tpl[o])
            if o == self.me or not self.moving[t] or st.holder[o] >= 0:
                continue
            live.add(o)
            cur = self.open.get(o)
            if cur is None or cur[0] != t:
                if cur is not None:
                    self.done.append(cur)
                cur = self.open[o] = (t, [])
            cur[1].append((float(st.x[o]), float(st.y[o])))
        for o in [o for o in self.open if o not in live]:
            self.done.append(self.open.pop(o))

    def add(self, st, change: float):
        self._others(st)
        me = self.me
        if me is None or self.death is not None:
            return
        if st.alive[me] and st.tpl[me] == self.tpl:
            self.path.append((float(st.x[me]), float(st.y[me])))
        else:
            x, y = self.path[-1]
            self.death = (x, y, st.frame)
        if change:
            x, y = self.path[-1]
            self.marks.append((x, y, change))

    def others(self) -> list[tuple[int, list]]:
        return self.done + list(self.open.values())
