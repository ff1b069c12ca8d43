"""Levels: the original's voxel grid, built by rewrite rules (MarkovJunior style).

The grid is W x H tiles of 1 x 1 (the arena, centred on the origin) in three
layers, as the original's: 0 buried earth (all `E`), 1 the surface (all `G`
grass at first) and 2 the solid layer (all `A` air at first; any nonzero code
there is a wall). A game's `level` rules rewrite the grid in order
(docs/games.md, "Levels"):

* `apply (pattern, replacement)`: every match of the pattern, under each of
  its distinct square symmetries (the 4 rotations and their mirror images),
  in the surface layer and the solid layer; one match drawn at random is
  rewritten. Nothing happens when nothing matches.
* `markov [rules]`: rewrite one random match of the first rule that matches,
  then start again from the first rule; stop when none matches.
* `for n [rules]`: run the nested rules n times.
* `par (a, b)`: every cell `a` in the surface and solid layers becomes `b`.

Patterns are rows of codes separated by `/` ("AAAA/WWWW": row y+0 then row
y+1), layers separated by a space; the codes are `A` air, `E` earth, `G`
grass, `W` wall, `S` stone. A pattern sits entirely in one layer (or in
consecutive ones, for a multi-layer pattern), which is how "scanning z from
the surface layer up" decides where it applies: grass patterns can only match
the surface and air/wall patterns only the solid layer.

Randomness is the episode's generator (`rng.PCG32(seed)`, the original's
`State.lcg`): one `Next(matches)` per `apply` that matches, the matches listed
as the original's MJ.Matches lists them (symmetry by symmetry, then layer,
row, column). The level rules come first in every game file, so the level is
a pure function of the rules and the seed, and the generator's state after
them (`Level.rng_after`) is where the setup lines go on drawing.
`random_tile` / `random_position` are the original's placement rule for
`create` (State.RandomPosition: a random free tile, 20 tries, then
reservoir sampling, or a uniform pick when over 3/4 is taken; a jitter
inside the tile), with its draws and its float32 arithmetic.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from beyond_grid import rng

CODES = "AEGWS"                       # code -> byte: A 0, E 1, G 2, W 3, S 4
BYTE = {c: i for i, c in enumerate(CODES)}
BURIED, SURFACE, SOLID = 0, 1, 2
LAYERS = 3


class LevelRuleError(ValueError):
    """A rewrite rule that cannot be read (the spec loader turns it into a SpecError)."""


# --- rules -----------------------------------------------------------------------

def pattern_array(text: str) -> np.ndarray:
    """A pattern as a (layers, rows, columns) uint8 array; LevelRuleError if malformed."""
    if not isinstance(text, str) or not text:
        raise LevelRuleError("a pattern is a non-empty string of rows such as 'AAAA/WWWW'")
    layers = text.split(" ")
    grid = [layer.split("/") for layer in layers]
    width = len(grid[0][0])
    for layer in grid:
        if len(layer) != len(grid[0]):
            raise LevelRuleError(f"pattern '{text}': every layer needs the same number of rows")
        for row in layer:
            if len(row) != width or not row:
                raise LevelRuleError(f"pattern '{text}': every row needs the same length")
            bad = [c for c in row if c not in BYTE]
            if bad:
                raise LevelRuleError(f"pattern '{text}': unknown tile code '{bad[0]}' (codes: A air, "
                                     "E earth, G grass, W wall, S stone)")
    return np.array([[[BYTE[c] for c in row] for row in layer] for layer in grid], dtype=np.uint8)


def check_rule(pattern: str, replacement: str) -> None:
    a, b = pattern_array(pattern), pattern_array(replacement)
    if a.shape != b.shape:
        raise LevelRuleError(f"'{pattern}' and '{replacement}' differ in shape "
                             f"({_shape_text(a)} against {_shape_text(b)})")
    if a.shape[0] > LAYERS - SURFACE:
        raise LevelRuleError(f"'{pattern}' has {a.shape[0]} layers; at most {LAYERS - SURFACE} fit")


def _shape_text(a: np.ndarray) -> str:
    """Columns x rows (x layers, when more than one)."""
    z, y, x = a.shape
    return f"{x}x{y}" + (f"x{z}" if z > 1 else "")


def _rotated(a: np.ndarray) -> np.ndarray:
    # new[y, x] = old[x, MX - 1 - y] in each layer (the original's ZRotated)
    return np.ascontiguousarray(a.transpose(0, 2, 1)[:, ::-1, :])


def _reflected(a: np.ndarray) -> np.ndarray:
    # new[y, x] = old[y, MX - 1 - x]
    return np.ascontiguousarray(a[:, :, ::-1])


@cache
def symmetries(pattern: str, replacement: str) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """The rule's distinct square symmetries, in the original's order:
    e, b, a, ba, a2, ba2, a3, ba3 (a = quarter turn, b = mirror), duplicates dropped."""
    check_rule(pattern, replacement)
    e = (pattern_array(pattern), pattern_array(replacement))
    rot = lambda r: (_rotated(r[0]), _rotated(r[1]))     # noqa: E731
    ref = lambda r: (_reflected(r[0]), _reflected(r[1]))  # noqa: E731
    a = rot(e)
    a2 = rot(a)
    a3 = rot(a2)
    things = [e, ref(e), a, ref(a), a2, ref(a2), a3, ref(a3)]
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for t in things:
        if not any(t[0].shape == u[0].shape and np.array_equal(t[0], u[0]) and np.array_equal(t[1], u[1])
                   for u in out):
            out.append(t)
    for i, o in out:
        i.setflags(write=False)
        o.setflags(write=False)
    return tuple(out)


def _match_mask(grid: np.ndarray, pat: np.ndarray) -> np.ndarray:
    """Where `pat` matches: a bool array over the window origins (z from the
    surface layer up, y, x)."""
    mz, my, mx = pat.shape
    Z, Y, X = grid.shape
    nz, ny, nx = Z - SURFACE - mz + 1, Y - my + 1, X - mx + 1
    if nz <= 0 or ny <= 0 or nx <= 0:
        return np.zeros((max(nz, 0), max(ny, 0), max(nx, 0)), dtype=bool)
    mask = np.ones((nz, ny, nx), dtype=bool)
    for dz in range(mz):
        for dy in range(my):
            for dx in range(mx):
                z0 = SURFACE + dz
                mask &= grid[z0:z0 + nz, dy:dy + ny, dx:dx + nx] == pat[dz, dy, dx]
    return mask


def apply_rule(grid: np.ndarray, pattern: str, replacement: str, gen: rng.PCG32) -> bool:
    """Rewrite one random match of the rule (any symmetry); False if none matches."""
    found = []
    total = 0
    for pat, rep in symmetries(pattern, replacement):
        idx = np.flatnonzero(_match_mask(grid, pat))
        if len(idx):
            found.append((pat, rep, idx))
            total += len(idx)
    if total == 0:
        return False
    k = gen.next_int(total)
    for pat, rep, idx in found:
        if k < len(idx):
            mz, my, mx = pat.shape
            Z, Y, X = grid.shape
            nz, ny, nx = Z - SURFACE - mz + 1, Y - my + 1, X - mx + 1
            z, y, x = np.unravel_index(int(idx[k]), (nz, ny, nx))
            z += SURFACE
            grid[z:z + mz, y:y + my, x:x + mx] = rep
            return True
        k -= len(idx)
    raise AssertionError("unreachable")


def par_rule(grid: np.ndarray, a: str, b: str) -> None:
    """Every `a` in the surface and solid layers becomes `b`."""
    layer = grid[SURFACE:]
    layer[layer == BYTE[a]] = BYTE[b]


def run_rules(grid: np.ndarray, rules: Sequence, gen: rng.PCG32) -> None:
    """Run LevelRule steps (beyond_grid.spec.LevelRule) on the grid, in order."""
    for step in rules:
        op = step.op
        if op == "apply":
            (p, r), = step.rules
            apply_rule(grid, p, r, gen)
        elif op == "markov":
            while any(apply_rule(grid, p, r, gen) for p, r in step.rules):
                pass      # any() stops at the first rule that matched: start again from the top
        elif op == "for":
            for _ in range(step.count):
                run_rules(grid, step.body, gen)
        elif op == "par":
            (a, b), = step.rules
            par_rule(grid, a, b)
        else:
            raise LevelRuleError(f"unknown level rule '{op}'")


def empty_grid(width: int, height: int) -> np.ndarray:
    grid = np.zeros((LAYERS, height, width), dtype=np.uint8)
    grid[BURIED] = BYTE["E"]
    grid[SURFACE] = BYTE["G"]
    return grid


# --- the level ---------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Level:
    """One seed's grid. Row i covers y in [i - H/2, i + 1 - H/2], column j
    covers x in [j - W/2, j + 1 - W/2]; flat tile index f = j + i * W (the
    original's x + y * VMX). `voxels` is read-only and shared by every
    episode on this seed: a state copies the surface layer it changes."""
    width: int
    height: int
    seed: int
    voxels: np.ndarray           # (3, H, W) uint8 codes (index into CODES)
    rng_after: tuple[int, int] | None = None   # the generator (state, inc) after the level rules

    def generator(self) -> rng.PCG32:
        """The seed's generator where the level rules left it (a fresh one for
        a level built without them)."""
        if self.rng_after is None:
            return rng.PCG32(self.seed)
        return rng.PCG32.from_state(*self.rng_after)

    @property
    def solid(self) -> np.ndarray:
        """(H, W) bool: the solid layer is nonzero (a wall)."""
        return self.voxels[SOLID] != 0

    @property
    def surface(self) -> np.ndarray:
        """(H, W) one-character tile codes of the surface layer ('G' grass, 'E' earth)."""
        return np.array(list(CODES), dtype="<U1")[self.voxels[SURFACE]]

    @property
    def free(self) -> np.ndarray:
        """(H, W) bool: not solid."""
        return ~self.solid

    @property
    def free_tiles(self) -> list[tuple[int, int]]:
        """(i, j) of every non-solid tile, in flat-index order."""
        return [(int(i), int(j)) for i, j in zip(*np.nonzero(self.free))]

    @property
    def half(self) -> tuple[float, float]:
        return self.width / 2.0, self.height / 2.0

    def tile_of(self, x: float, y: float) -> tuple[int, int]:
        """(i, j) of the tile under (x, y) (floor; may lie outside the grid)."""
        return math.floor(y + self.height / 2.0), math.floor(x + self.width / 2.0)

    def center(self, i: int, j: int) -> tuple[float, float]:
        """The (x, y) centre of tile (i, j)."""
        return j + 0.5 - self.width / 2.0, i + 0.5 - self.height / 2.0

    def text(self) -> str:
        """The grid as text, top row first: '#' solid, else the surface code."""
        solid, surf = self.solid, self.surface
        rows = ["".join("#" if solid[i, j] else surf[i, j] for j in range(self.width))
                for i in range(self.height)]
        return "\n".join(reversed(rows))


def build_grid(width: int, height: int, rules: Sequence, seed: int | rng.PCG32) -> np.ndarray:
    """The grid the rules build, drawing from `seed`'s generator (or from the
    generator given, which goes on from where the rules leave it)."""
    gen = seed if isinstance(seed, rng.PCG32) else rng.PCG32(seed)
    grid = empty_grid(width, height)
    run_rules(grid, rules, gen)
    return grid


def build_level(spec, seed: int) -> Level:
    """The level of `spec` (a GameSpec) for `seed`."""
    w, h = int(spec.width), int(spec.height)
    gen = rng.PCG32(seed)
    grid = build_grid(w, h, spec.level, gen)
    grid.setflags(write=False)
    return Level(width=w, height=h, seed=seed, voxels=grid, rng_after=gen.get_state())


# --- placement (the original's State.RandomPosition) ---------------------------------

def tile_index(x: float, y: float, width: int, height: int) -> int:
    """The flat tile (j + i * W) under (x, y), as the original's TileFromPoint
    finds it for RandomPosition: in float32, clamped to the grid."""
    f32 = rng.f32
    j = math.floor(f32(f32(x) + f32(0.5 * width)))
    i = math.floor(f32(f32(y) + f32(0.5 * height)))
    j = min(max(j, 0), width - 1)
    i = min(max(i, 0), height - 1)
    return j + i * width


def random_tile(solid: np.ndarray, occupied: Iterable[int], gen: rng.PCG32) -> int | None:
    """A random free tile (flat index j + i * W) that holds no object centre:
    `occupied` are the flat tiles under the objects' centres. As the original:
    none if every tile is counted taken (a solid tile under a centre counts
    twice); a `pick` from the free list when more than 3/4 are; otherwise 20
    tries of Next(W * H), then reservoir sampling with Next(count)."""
    n = solid.size
    taken = solid.reshape(-1).copy()
    seen = set()
    for f in occupied:
        if 0 <= f < n:
            seen.add(int(f))
    n_taken = len(seen) + int(taken.sum())
    taken[list(seen)] = True
    if n_taken >= n:
        return None
    if n_taken > 0.75 * n:
        cand = np.flatnonzero(~taken)
        if len(cand) == 0:
            return None                 # the original would index an empty list
        return int(cand[gen.pick(len(cand))])
    for _ in range(20):
        r = gen.next_int(n)
        if not taken[r]:
            return int(r)
    result, count = None, 0
    for i in np.flatnonzero(~taken):
        count += 1               # noqa: SIM113 (reservoir sampling: the count drawn against)
        if gen.next_int(count) == 0:
            result = int(i)
    return result


def point_in_tile(f: int, width: int, height: int, size: tuple[float, float], gen: rng.PCG32):
    """RandomPosition's point inside tile f for a footprint `size` (sx, sy):
    uniform keeping the footprint inside the tile, x drawn before y; the
    tile's centre along an axis where the object is over 1 wide. float32, as
    the original."""
    f32 = rng.f32
    i, j = divmod(f, width)
    cx = f32(f32(j + 0.5) - f32(0.5 * width))
    cy = f32(f32(i + 0.5) - f32(0.5 * height))
    sx, sy = f32(size[0]), f32(size[1])
    x = cx if sx > 1 else gen.uniform(f32(f32(cx - 0.5) + f32(0.5 * sx)), f32(f32(cx + 0.5) - f32(0.5 * sx)))
    y = cy if sy > 1 else gen.uniform(f32(f32(cy - 0.5) + f32(0.5 * sy)), f32(f32(cy + 0.5) - f32(0.5 * sy)))
    return x, y


def random_position(level: Level, occupied: Iterable[int], size: tuple[float, float], gen: rng.PCG32):
    """A point for a new object of footprint `size` (sx, sy): `random_tile`,
    then `point_in_tile`. None when no tile is free."""
    f = random_tile(level.voxels[SOLID] != 0, occupied, gen)
    if f is None:
        return None
    return point_in_tile(f, level.width, level.height, size, gen)
