"""Interactive HTML replays: one self-contained page (script, style and data
inline, nothing fetched) showing a rollout top-down, as the PNG renderer
draws it, beside the program pretty-printed with the branch every `if` took
at the current frame highlighted and the sensor values it read on hover;
the score over time and the reward events run along a timeline.

    from beyond_grid_apps.replay import write_replay
    info = write_replay(game, policy, [3, 4], "replay.html")

What the page shows comes from the engine's trace (`Game.episode(...,
trace=...)`: while tracing, a DSL policy runs as a `dsl.branches.Probe`,
which records each `if`'s outcome, named by its offset in the canonical
text, and the sensors read) plus the state after every frame. Positions are
rounded to 0.01 tiles and headings to 1/1000 of a turn; a page that would
pass its size budget keeps positions of every 2nd or 3rd frame only, then
leaves out the sides of the `<` comparisons, then keeps fewer positions
(branches, sensors and rewards stay per frame), and says so.
"""
from __future__ import annotations

import functools
import html
import json
import math
from collections import Counter
from importlib import resources
from pathlib import Path

import numpy as np

from beyond_grid.render import FPS, format_score

QUANT = 100             # positions in 1/100 tile
TURN = 1000             # headings in 1/1000 turn
BUDGET = 700_000        # bytes a page aims to stay under
# what a page keeps, tried in order until it fits its budget: (positions of
# every k-th frame, the sides of each `(< a b)` condition per frame)
LEVELS = ((1, True), (2, True), (3, True), (1, False), (2, False), (3, False), (4, False), (6, False),
          (8, False), (12, False))
WIDTH = 72              # the program's layout width (python -m dsl format's)

# the packed-delta alphabet: printable ASCII without '<' (the page embeds the
# data in a <script>), '\\' and '"' (JSON strings stay unescaped)
ALPHABET = "".join(chr(c) for c in range(35, 127) if c not in (60, 92))
ZERO = 44               # ALPHABET[d + ZERO] is the delta d, -44 <= d <= 45


class ReplayError(ValueError):
    """Bad input for a replay (one line naming what and where)."""


def pack(values) -> str:
    """Integers as a delta string: each delta in [-44, 45] one character,
    others `!a<value>!`, a run of four or more zero deltas `!z<count>!`."""
    out: list[str] = []
    prev = 0
    zeros = 0

    def flush():
        nonlocal zeros
        if zeros >= 4:
            out.append(f"!z{zeros}!")
        else:
            out.append(ALPHABET[ZERO] * zeros)
        zeros = 0

    for v in values:
        v = int(v)
        d = v - prev
        prev = v
        if d == 0:
            zeros += 1
            continue
        flush()
        if -ZERO <= d <= len(ALPHABET) - 1 - ZERO:
            out.append(ALPHABET[d + ZERO])
        else:
            out.append(f"!a{v}!")
    flush()
    return "".join(out)


def unpack(text: str) -> list[int]:
    """pack's inverse (the page's decoder does the same in JavaScript)."""
    out: list[int] = []
    v = 0
    i = 0
    while i < len(text):
        c = text[i]
        if c == "!":
            j = text.index("!", i + 1)
            body = text[i + 1:j]
            if body[0] == "a":
                v = int(body[1:])
                out.append(v)
            else:
                out.extend([v] * int(body[1:]))
            i = j + 1
        else:
            v += ALPHABET.index(c) - ZERO
            out.append(v)
            i += 1
    return out


def runs(values, start: int = 0) -> list[list]:
    """Run-length: [[frame, value], ...] at each change (frames from start)."""
    out: list[list] = []
    last: object = object()
    for k, v in enumerate(values):
        if v != last:
            out.append([start + k, v])
            last = v
    return out


def _short(v):
    """A read value for the page: floats to 4 significant digits."""
    if isinstance(v, float):
        return float(f"{v:.4g}") if math.isfinite(v) else str(v)
    if isinstance(v, list):
        return [_short(x) for x in v]
    return v


# --- one rollout -----------------------------------------------------------------------------------

class _Track:
    __slots__ = ("id", "tpl", "f0", "f1", "x", "y", "a", "hd", "eq")

    def __init__(self, o: int, tpl: int, f: int):
        self.id, self.tpl, self.f0, self.f1 = o, tpl, f, f
        self.x: list[int] = []
        self.y: list[int] = []
        self.a: list[int] = []
        self.hd: list[int] = []
        self.eq: list[int] = []


def capture(game, policy, seed: int, progress=None) -> dict:
    """Play the policy on the seed, tracing; everything a page needs, raw
    (per frame, unrounded records): tracks, tiles, rewards, the policy's
    decisions per object and frame."""
    from beyond_grid.engine import Policy
    decisions: dict[int, dict[int, dict]] = {}      # object -> frame -> {branches, sensors, move, use}

    def hook(rec):
        f = rec["frame"]
        for ob in rec["objects"]:
            a = ob.get("action")
            if a is not None and "branches" in a:
                decisions.setdefault(ob["id"], {})[f] = a

    ep = game.episode(seed, policy, trace=hook)
    st = ep.state
    solid = np.asarray(st.level.solid, dtype=bool) if st.level is not None else None
    tracks: list[_Track] = []
    open_: dict[int, _Track] = {}
    rewards: list[float] = []
    scores: list[float] = []
    tiles0: list[int] = []
    tile_changes: list[list[int]] = []
    prev_mask = None

    def observe(f: int):
        nonlocal prev_mask, tiles0
        n = st.n
        alive = st.alive[:n].tolist()
        tpl = st.tpl[:n].tolist()
        xs = np.rint(st.x[:n] * QUANT).astype(np.int64).tolist()
        ys = np.rint(st.y[:n] * QUANT).astype(np.int64).tolist()
        ang = (np.rint(np.arctan2(st.hy[:n], st.hx[:n]) / (2 * math.pi) * TURN).astype(np.int64) % TURN).tolist()
        hold = st.holder[:n].tolist()
        eq = st.equipped[:n].tolist()
        for o in range(n):
            t = open_.get(o)
            if alive[o]:
                if t is None or t.tpl != tpl[o] or t.f1 != f - 1:
                    t = open_[o] = _Track(o, int(tpl[o]), f)
                    tracks.append(t)
                t.f1 = f
                t.x.append(xs[o])
                t.y.append(ys[o])
                t.a.append(ang[o])
                t.hd.append(int(hold[o]))
                t.eq.append(int(eq[o]))
            elif t is not None:
                del open_[o]
        for o in [o for o in open_ if o >= n]:
            del open_[o]
        mask = (st.surface == "E")
        if solid is not None and solid.shape == mask.shape:
            mask = mask & ~solid
        flat = mask.ravel()
        if prev_mask is None:
            tiles0 = np.flatnonzero(flat).tolist()
        else:
            for k in np.flatnonzero(flat != prev_mask).tolist():
                tile_changes.append([f, k, int(flat[k])])
        prev_mask = flat.copy()

    observe(0)
    while not ep.done:
        r = ep.step()
        st = ep.state
        rewards.append(float(r))
        scores.append(float(ep.score))
        observe(ep.frame)
        if progress is not None:
            progress(ep.frame, ep.frames_limit)
    text = policy.text if isinstance(policy, Policy) else str(policy)
    return {"seed": int(seed), "score": float(ep.score), "frames": int(ep.frame), "tracks": tracks,
            "tiles0": tiles0, "tiles": tile_changes, "rewards": rewards, "scores": scores,
            "decisions": decisions, "program": text}


# --- the page's data -------------------------------------------------------------------------------

def _encode_episode(game, raw: dict, every: int, offsets: list[int], combos: dict,
                    compared: bool = True) -> dict:
    frames = raw["frames"]
    tracks = []
    for t in raw["tracks"]:
        keep = slice(0, None, every)
        d = {"id": t.id, "t": t.tpl, "f0": t.f0, "f1": t.f1,
             "x": pack(t.x[keep]), "y": pack(t.y[keep]), "a": pack(_unwrap(t.a[keep]))}
        if any(h >= 0 for h in t.hd):
            d["hd"] = runs(t.hd, t.f0)
        if any(e >= 0 for e in t.eq):
            d["eq"] = runs(t.eq, t.f0)
        tracks.append(d)
    where = {off: k for k, off in enumerate(offsets)}
    agents = []
    for o, per in sorted(raw["decisions"].items()):
        path: list[int] = []
        move: list[str | None] = []
        names = sorted({name for a in per.values() for name in a.get("sensors", {})})
        reads: dict[str, list] = {name: [] for name in names}
        sides: dict[int, list] = {k: [] for k in range(len(offsets))} if compared else {}
        for f in range(1, frames + 1):
            a = per.get(f)
            got = {where.get(c[0], -1): [_short(c[1]), _short(c[2])] for c in a.get("compared", [])} if a else {}
            for k, v in sides.items():
                v.append(got.get(k))
            if a is None:
                path.append(-1)
                move.append(None)
                for name in names:
                    reads[name].append(None)
                continue
            key = tuple((where.get(off, -1), bool(took)) for off, took in a["branches"])
            path.append(combos.setdefault(key, len(combos)))
            move.append(a["move"] + (" +use" if a.get("use") else ""))
            sens = a.get("sensors", {})
            for name in names:
                reads[name].append(_short(sens[name]) if name in sens else None)
        tpl = next((t.tpl for t in raw["tracks"] if t.id == o), -1)
        agents.append({"id": o, "t": tpl, "path": runs(path, 1), "move": runs(move, 1),
                       "reads": {name: runs(v, 1) for name, v in reads.items()},
                       "cmp": {str(k): runs(v, 1) for k, v in sides.items() if any(x is not None for x in v)}})
    rewards = raw["rewards"]
    base = Counter(rewards).most_common(1)[0][0] if rewards else 0.0
    return {"seed": raw["seed"], "score": raw["score"], "frames": frames, "tracks": tracks,
            "tiles0": raw["tiles0"], "tiles": raw["tiles"], "rewards": runs(rewards, 1), "base": base,
            "agents": agents}


def _unwrap(angles: list[int]) -> list[int]:
    """Headings with each step taken the short way round (so deltas stay small;
    the page reads them modulo TURN)."""
    out = []
    prev = None
    for a in angles:
        if prev is not None:
            d = (a - prev + TURN // 2) % TURN - TURN // 2
            a = prev + d
        out.append(a)
        prev = a
    return out


def program_markup(node, env, width: int = WIDTH) -> tuple[str, int]:
    """The program pretty-printed as HTML: each `if` (numbered in reading
    order, as the page's data), its keyword, condition and branches, and
    every sensor or `let` name wrapped in spans; and the number of ifs."""
    from dsl.branches import fresh, if_paths, layout
    node = fresh(node)
    text, spans = layout(node, width)
    marks: list[tuple[int, int, str]] = []
    for k, p in enumerate(if_paths(node)):
        s, e = spans[p]
        marks.append((s, e, f'<span class="if" data-if="{k}">'))
        marks.append((s, s + 3, f'<span class="kw" data-if="{k}">'))
        marks.append((*spans[p + (0,)], f'<span class="cond" data-if="{k}">'))
        marks.append((*spans[p + (1,)], f'<span class="br" data-if="{k}" data-b="1">'))
        if p + (2,) in spans:
            marks.append((*spans[p + (2,)], f'<span class="br" data-if="{k}" data-b="0">'))
    names = env.names
    for p, (s, e) in spans.items():
        n = node
        for k in p:
            n = n.args[k]
        if not n.args and n.op in names:
            marks.append((s, e, f'<span class="sensor" data-name="{html.escape(n.op)}">'))
    marks.sort(key=lambda m: (m[0], -m[1]))
    out: list[str] = []
    stack: list[int] = []
    at = 0
    for s, e, tag in marks:
        while stack and stack[-1] <= s:
            end = stack.pop()
            out.append(html.escape(text[at:end]) + "</span>")
            at = end
        out.append(html.escape(text[at:s]) + tag)
        at = s
        stack.append(e)
    while stack:
        end = stack.pop()
        out.append(html.escape(text[at:end]) + "</span>")
        at = end
    out.append(html.escape(text[at:]))
    return "".join(out), len(if_paths(node))


def page_data(game, policy, raws: list[dict], every: int = 1, note: str = "", compared: bool = True) -> dict:
    """The JSON a page embeds for these captured rollouts of one policy."""
    from dsl.branches import Probe
    spec = game.spec
    env = spec.player_template.env(effects=False)
    markup, n_ifs = program_markup(policy.node, env)
    offsets = Probe(policy.node, env).offsets
    combos: dict = {}
    episodes = [_encode_episode(game, r, every, offsets, combos, compared) for r in raws]
    solids = []
    for r in raws:
        lv = game.level(r["seed"])
        solids.append(["".join("1" if c else "0" for c in row) for row in np.asarray(lv.solid, dtype=bool)])
    for ep, rows in zip(episodes, solids):
        ep["solid"] = rows
    templates = []
    for t in spec.templates:
        sx, sy = t.shape.extent
        templates.append({"name": t.name, "color": "#" + t.color.lstrip("#"), "box": bool(t.shape.box),
                          "r": t.shape.radius, "sx": sx, "sy": sy,
                          "moving": t.script is not None or t.name == spec.player})
    return {"version": 1, "game": spec.name, "W": float(spec.width), "H": float(spec.height),
            "fps": FPS, "quant": QUANT, "turn": TURN, "every": every, "zero": ZERO, "alphabet": ALPHABET,
            "templates": templates, "player": spec.player, "program": policy.text,
            "markup": markup, "ifs": n_ifs,
            "sensors": {name: t.value for name, (_slot, t) in env.names.items()},
            "combos": [[[k, int(took)] for k, took in key] for key in
                       sorted(combos, key=lambda c: combos[c])],
            "episodes": episodes, "note": note}


@functools.lru_cache(maxsize=1)
def _page_parts() -> tuple[str, str, str]:
    """The page's HTML, style and script (package data beside this module).
    The script draws the arena as `beyond_grid.render.Painter` does and
    reads the data `page_data` writes."""
    here = resources.files(__package__)
    return tuple(here.joinpath(f"page.{ext}").read_text(encoding="utf-8")   # type: ignore[return-value]
                 for ext in ("html", "css", "js"))


def render_page(data: dict) -> str:
    """The self-contained HTML for page data."""
    HTML, CSS, JS = _page_parts()
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
    title = f"{data['game']} replay"
    return (HTML.replace("%TITLE%", html.escape(title)).replace("%CSS%", CSS)
            .replace("%PROGRAM%", data["markup"]).replace("%JS%", JS).replace("%DATA%", blob))


def write_replay(game, policy, seeds, out, note: str = "", budget: int = BUDGET, progress=None) -> dict:
    """Play the policy (a Policy from game.compile, with its program) on each
    seed and write the page to `out`; returns {file, bytes, every, seeds,
    scores, frames}."""
    from beyond_grid.engine import Policy
    if not isinstance(policy, Policy) or policy.node is None:
        raise ReplayError("a replay needs a DSL program (game.compile(text))")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ReplayError("a replay needs at least one seed")
    raws = [capture(game, policy, s, progress) for s in seeds]
    page = ""
    every = 1
    for every, compared in LEVELS:
        cut = []
        if every > 1:
            cut.append(f"keeps the positions of every {every}th frame only")
        if not compared:
            cut.append("leaves out the values each comparison saw")
        extra = ("" if not cut else f" To stay under {budget // 1000} KB this page " + " and ".join(cut) +
                 "; branches, sensor values and rewards are those of every frame.")
        data = page_data(game, policy, raws, every, (note + extra).strip(), compared)
        page = render_page(data)
        if len(page.encode("utf-8")) <= budget:
            break
    out = Path(out)
    out.write_text(page, encoding="utf-8")
    return {"file": str(out), "bytes": len(page.encode("utf-8")), "every": every, "seeds": seeds,
            "scores": [r["score"] for r in raws], "frames": [r["frames"] for r in raws]}


# --- a search's output folder ----------------------------------------------------------------------

def search_result(folder) -> dict:
    """What `beyond-grid search` left in `folder`: {game, program, seed (the
    best's worst seed, ties to the first), scores} from best.dsl and
    summary.json. ReplayError naming the file on anything missing."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ReplayError(f"--from {folder}: no such directory")
    best = folder / "best.dsl"
    summary = folder / "summary.json"
    for f in (best, summary):
        if not f.is_file():
            raise ReplayError(f"--from {folder}: no {f.name} (is it a search's output folder?)")
    try:
        info = json.loads(summary.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise ReplayError(f"{summary}: not JSON ({exc})") from None
    if not isinstance(info, dict):
        raise ReplayError(f"{summary}: expected a JSON object")
    program = best.read_text(encoding="utf-8").strip()
    if not program:
        raise ReplayError(f"{best}: empty")
    scores: dict[int, float] = {}
    got = info.get("best") or {}
    raw = got.get("scores") if isinstance(got, dict) else None
    ev = info.get("eval")
    try:
        if isinstance(raw, dict) and raw:
            scores = {int(k): (-math.inf if v is None else float(v)) for k, v in raw.items()}
        elif isinstance(ev, dict) and ev.get("seeds"):
            scores = {int(s): (-math.inf if v is None else float(v)) for s, v in zip(ev["seeds"], ev["scores"])}
    except (TypeError, ValueError):
        raise ReplayError(f"{summary}: best.scores must map seeds to scores") from None
    if not scores:
        raise ReplayError(f"{summary}: no per-seed scores of the best program")
    seed = min(scores, key=lambda s: (scores[s], list(scores).index(s)))
    game = info.get("game")
    return {"game": game if isinstance(game, str) else None, "program": program, "seed": seed,
            "scores": scores, "score": scores[seed]}


def describe(info: dict) -> str:
    """A one-line summary of what write_replay wrote."""
    scores = ", ".join(f"seed {s}: {format_score(v)}" for s, v in zip(info["seeds"], info["scores"]))
    sub = "" if info["every"] == 1 else f", positions every {info['every']} frames"
    return f"wrote {info['file']}  ({info['bytes'] // 1024} KB{sub}; {scores})"


__all__ = ["ReplayError", "capture", "describe", "pack", "page_data", "program_markup", "render_page",
           "runs", "search_result", "unpack", "write_replay"]
