"""A level's static geometry in pybullet: the solid tiles, for swept discs.
The reference engine's; `beyond_grid.native.geometry` is the same, compiled.

The original sweeps a disc of radius r against a solid tile by testing its
centre against the tile's box *inflated by r on every side* (a square with
square corners: `Collision.SweepCircleAABB` when moving, `Graphics.SweepCircle`
for rays). The union of those inflated boxes is a polygon with axis-aligned
edges, so a swept disc against solid tiles is exactly a thin ray from the
disc's centre against that polygon. A `World` holds, in one pybullet DIRECT
client (shared by every level of the process), one triangle mesh per caster radius: the boundary edges of the union
of the inflated tiles, extruded into vertical walls (a mesh, not a compound:
pybullet keeps only 16 children of a compound shape). Each radius's walls sit
at their own height, and a ray for radius r runs at that height, so it meets
only its own radius's walls. Everything else (the arena bounds, the objects)
is analytic and lives in `beyond_grid.movement`.

Moves (`move_hits`, the original's `Collision.TryVoxels2D`) do not use the
mesh: they test each solid cell the swept box overlaps with
`movement.sweep_circle_aabb`, the original's per-cell formula in float64. A
move is at most 0.04 * speed long, so that is a handful of cells (a ray costs
as much as several cell tests), and only the per-cell hits give the original's
answer where it differs from the union's first entry: a disc starting on or
in a grown tile (t = 0 hits, normals by the slab entered last), convex corners
(both slabs within 1e-5: a diagonal normal) and near-simultaneous hits of
several cells (within 1e-4: normals summed), which decide grazing slides past
wall ends and into corners.

The corners are exact: the original's inflation is square, so no segment
approximation is needed (the polygon's vertices are at k - r and k + r for
integer k, computed in float64). A Minkowski sum with a disc would have
rounded corners; the original does not use one, and neither does this.

Rays follow one exact rule, which the native engine
(`beyond_grid.native.geometry`) computes too, bit for bit: a ray (from, to)
meets the tiles grown by r at the least fraction f over the union's edges it
crosses strictly (Bullet's sign test) at a point within [lo - 1e-9, hi + 1e-9]
along the edge, each edge's f by Bullet's own double-precision plane formula
for that edge's wall (`exact_fractions`; the formula reduces exactly to
A / (A - B), A = d*from - d*c, B = d*to - d*c). Why this rule: pybullet
alone is not consistent at the wall ends. Its triangle test accepts points up
to 1e-4 * the wall's length past a wall's end, and its tree (a quantized BVH)
culls some of those: a ray passing within ~1e-3 of a union vertex may or may
not be stopped there, by no rule a second engine can reproduce. Away from the
ends both agree with the exact rule, bit for bit (the value is Bullet's
formula; a hit inside an edge's extent is never culled). So the reference
still asks pybullet (`rayTestBatch`) and takes its fraction, except in that
band, which it finds with pybullet too: every union vertex has a marker body
at the walls' height, a square of half size 2 * its band (band: 1.01e-4 * the
longest edge ending there, + 1e-7), each side running on past the square's
corners, so a ray that comes within the band of a vertex crosses a marker
side well inside its extent, before it can reach a wall end's band. A ray
whose first hit is a marker (or that starts within reach of a vertex, where
it need not cross a marker side) gets the rule computed here, over every
edge. Outside the band the results are pybullet's, as before; inside it they
are the exact corner (the original's square corners to 1e-9), where pybullet
gave either answer. The 1e-9 closes the seam at concave vertices (a ray
through one meets one of the two edges despite rounding).

The original's ray rule for tiles (`Graphics.VoxelLayerHit2D` over
`SweepCircle`): a cell counts at max(t_enter, 0) unless its exit distance is
<= 0.1, in which case it is ignored (so a disc that starts overlapping a cell,
or that only grazes its corner, is not stopped by it). A ray from the centre
gives the first entry into the union, which is the original's answer whenever
the origin is outside the union and that entry is beyond 0.1 (the usual case:
one ray). Otherwise the first 0.1 of the ray is decided cell by cell,
analytically, over the few cells within reach, and the rest by a second ray
from 0.1 along (outside every cell, since a cell holding that point would have
counted). The result is the original's per-cell rule (tests compare it with a
direct implementation on random levels), with these differences:

* the original treats a direction component below 1e-4 as zero (the ray runs
  exactly along the axis); rays here keep the true direction (a difference of
  at most 1e-4 of the distance);
* a union edge counts 1e-9 past its ends (above), and the entry distance is
  Bullet's formula in float64 (the original's is float32).

There is no difference from the original's DDA walk: it tests the (2p + 1)^2
cells around every cell the centre line visits, p = floor(r) + 1, which holds
every cell a disc of radius r can meet from there, and stops only once the
next cell boundary is past the best hit, so every cell counts, as here.

All the Worlds of a process share one pybullet DIRECT client (`shared_client`),
each (level, radius) mesh at its own height and identical levels sharing
theirs: a client costs about 28 MB and 40 ms to make, a ray costs the same
among one level's meshes or many, and pybullet does not give a removed body's
mesh memory back, so meshes are made once per distinct level and kept.
Connect inside each process: the client is made on first use, and made afresh
in a forked child (a pybullet client made before `fork` can deadlock in the
child); a World pickles without it.
"""
from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
from bisect import bisect_left
from operator import itemgetter
from typing import Any

import numpy as np

from beyond_grid.movement import ray_box, sweep_circle_aabb

HZ = 60                   # frames per second (display only; the engine steps once per frame)
MAX_RAYS = 16383          # pybullet returns nothing for 16384 rays in one call
NEAR_EXIT = 0.1           # the original's rule: a cell exited within 0.1 is ignored
AXIS_EPS = 1e-4           # Graphics.SweepCircle: a direction component below this is 0
LEVEL_DZ = 10.0           # height between two meshes (a level's radius each) in the shared client
MAXT = 1e6                # Graphics.MAXT
EDGE_EPS = 1e-9           # the exact ray rule: an edge counts within 1e-9 past its ends (no gap at a concave corner)
BULLET_EDGE_TOL = 1e-4    # Bullet's triangle test accepts points up to 1e-4 * the wall's length past its ends
MARK = 2.0                # a vertex's marker: a square of half size MARK * its band, walls MARK times that long
_FRACTION = itemgetter(2)  # a rayTestBatch hit's fraction
_BODY = itemgetter(0)      # and the body it hit
_INF = math.inf

_LIBC = None
try:
    _LIBC = ctypes.CDLL(None)
except OSError:  # pragma: no cover
    pass


@contextlib.contextmanager
def quiet_stdout():
    """Send what C code prints to stdout or stderr inside the block to /dev/null."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except Exception:  # pragma: no cover
        pass
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        if _LIBC is not None:
            _LIBC.fflush(None)
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


_pb = None
_GENERATION = [0]          # bumped in every forked child: a client from before the fork is stale


def _after_fork() -> None:
    _GENERATION[0] += 1


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork)


def pybullet():
    """The pybullet module, imported without its build-time banner."""
    global _pb
    if _pb is None:
        with quiet_stdout():
            import pybullet as pb
        _pb = pb
    return _pb


def connect_direct() -> int:
    pb = pybullet()
    with quiet_stdout():
        return pb.connect(pb.DIRECT)


_SHARED: dict[str, Any] = {"generation": -1, "client": None, "meshes": {}}


def shared_client() -> tuple[int, int]:
    """This process's pybullet DIRECT client (made on first use, and again in a
    forked child) and its generation. Every World of the process keeps its
    meshes there, each at its own height: a client costs about 28 MB and 40 ms,
    and rays cost the same among one level's meshes or many."""
    if _SHARED["client"] is None or _SHARED["generation"] != _GENERATION[0]:
        _SHARED["client"] = connect_direct()
        _SHARED["generation"] = _GENERATION[0]
        _SHARED["meshes"] = {}
    return _SHARED["client"], _SHARED["generation"]


def _mesh_geo(solid: np.ndarray, r: float) -> _Geo:
    """The walls of `solid`'s tiles grown by r in the shared client (and their
    vertices' markers, at the same height), built on first use. Identical
    grids share their walls (levels are pure functions of the spec and the
    seed, so a search that builds a Game per worker or per batch keeps one
    mesh per distinct level); walls are never removed (pybullet keeps a
    removed body's mesh, about 180 KB)."""
    c, _ = shared_client()
    key = (solid.shape, solid.tobytes(), r)
    meshes = _SHARED["meshes"]
    geo = meshes.get(key)
    if geo is None:
        z = len(meshes) * LEVEL_DZ
        H, W = solid.shape
        ox, oy = W / 2.0, H / 2.0
        _wall_body([(u0 - ox, v0 - oy, u1 - ox, v1 - oy) for (u0, v0, u1, v1) in union_edges(solid, r)], z, c)
        table = edge_table(solid, r)
        vx, vy, band = union_vertices(table)
        marker = _wall_body(_marker_quads(vx, vy, band), z, c)
        geo = meshes[key] = _Geo(z, marker, table, vx, vy, band)
    return geo


# --- the union of inflated tiles ----------------------------------------------------

def union_edges(solid: np.ndarray, r: float) -> list[tuple[float, float, float, float]]:
    """Boundary segments (u0, v0, u1, v1) in grid coordinates (column j spans
    u in [j, j+1], row i spans v in [i, i+1]) of the union of the solid cells'
    boxes, each grown by r on every side. Collinear pieces are merged."""
    solid = np.asarray(solid, dtype=bool)
    H, W = solid.shape
    if not solid.any():
        return []
    us = np.unique(np.concatenate([np.arange(W + 1) - r, np.arange(W + 1) + r]))
    vs = np.unique(np.concatenate([np.arange(H + 1) - r, np.arange(H + 1) + r]))
    cu = 0.5 * (us[:-1] + us[1:])
    cv = 0.5 * (vs[:-1] + vs[1:])
    j = np.arange(W)
    i = np.arange(H)
    mu = ((j[None, :] - r < cu[:, None]) & (cu[:, None] < j[None, :] + 1 + r)).astype(np.int64)
    mv = ((i[None, :] - r < cv[:, None]) & (cv[:, None] < i[None, :] + 1 + r)).astype(np.int64)
    occ = (mv @ solid.astype(np.int64) @ mu.T) > 0          # (len(cv), len(cu))
    pad = np.zeros((occ.shape[0] + 2, occ.shape[1] + 2), dtype=bool)
    pad[1:-1, 1:-1] = occ
    edges: list[tuple[float, float, float, float]] = []
    # vertical edges: between fine columns a-1 and a (padded indices a, a+1) at u = us[a]
    diff_u = pad[1:-1, :-1] != pad[1:-1, 1:]                 # (len(cv), len(us))
    for a in range(diff_u.shape[1]):
        col = diff_u[:, a]
        b = 0
        while b < len(col):
            if col[b]:
                start = b
                while b < len(col) and col[b]:
                    b += 1
                edges.append((float(us[a]), float(vs[start]), float(us[a]), float(vs[b])))
            else:
                b += 1
    diff_v = pad[:-1, 1:-1] != pad[1:, 1:-1]                 # (len(vs), len(cu))
    for b in range(diff_v.shape[0]):
        row = diff_v[b, :]
        a = 0
        while a < len(row):
            if row[a]:
                start = a
                while a < len(row) and row[a]:
                    a += 1
                edges.append((float(us[start]), float(vs[b]), float(us[a]), float(vs[b])))
            else:
                a += 1
    return edges


# --- the exact ray rule (shared with beyond_grid.native) ------------------------------

EDGE_KIND, EDGE_C, EDGE_LO, EDGE_HI, EDGE_D, EDGE_LO_E, EDGE_HI_E = range(7)


def edge_table(solid: np.ndarray, r: float) -> np.ndarray:
    """The union's edges as rows (kind, c, lo, hi, d, lo - EDGE_EPS, hi + EDGE_EPS)
    in world coordinates: kind 0 a vertical edge x = c, y in [lo, hi]; kind 1 a
    horizontal one y = c, x in [lo, hi]; d = hi - lo, as Bullet forms it from
    the mesh's vertices (the walls' vertices are exactly these floats)."""
    H, W = np.asarray(solid).shape
    ox, oy = W / 2.0, H / 2.0
    rows = []
    for (u0, v0, u1, v1) in union_edges(solid, r):
        x0, y0, x1, y1 = u0 - ox, v0 - oy, u1 - ox, v1 - oy
        if x0 == x1:
            rows.append((0.0, x0, y0, y1, y1 - y0, y0 - EDGE_EPS, y1 + EDGE_EPS))
        else:
            rows.append((1.0, y0, x0, x1, x1 - x0, x0 - EDGE_EPS, x1 + EDGE_EPS))
    return np.array(rows, dtype=float).reshape(-1, 7)


def exact_fractions(table: np.ndarray, fx, fy, tx, ty) -> np.ndarray:
    """The exact ray rule, for rays (fx, fy) -> (tx, ty) (arrays): the least
    fraction over the edges the segment crosses strictly (Bullet's sign test)
    at a point within [lo - 1e-9, hi + 1e-9] along the edge, each edge's
    fraction by Bullet's own double-precision plane formula (so the value is
    pybullet's bit for bit); 1.0 where none is crossed. The same operations,
    one edge at a time, are `beyond_grid.native.geometry.edge_fraction`."""
    fx = np.asarray(fx, dtype=float)[:, None]
    fy = np.asarray(fy, dtype=float)[:, None]
    tx = np.asarray(tx, dtype=float)[:, None]
    ty = np.asarray(ty, dtype=float)[:, None]
    if len(table) == 0 or len(fx) == 0:
        return np.ones(len(fx))
    vert = table[:, EDGE_KIND] == 0.0
    c = table[:, EDGE_C]
    d = table[:, EDGE_D]
    pf = np.where(vert, fx, fy)             # across the edge
    pt = np.where(vert, tx, ty)
    af = np.where(vert, fy, fx)             # along it
    at = np.where(vert, ty, tx)
    dc = d * c
    A = d * pf - dc                         # Bullet: n.from - n.v0, n = 2 d (+-1, 0, 0): the 2s cancel exactly
    B = d * pt - dc
    with np.errstate(all="ignore"):
        f = A / (A - B)
        p = (1.0 - f) * af + f * at         # btVector3::setInterpolate3
        ok = ((A + A) * (B + B) < 0.0) & (f < 1.0) & (p >= table[:, EDGE_LO_E]) & (p <= table[:, EDGE_HI_E])
    return np.where(ok, f, 1.0).min(axis=1)


def union_vertices(table: np.ndarray):
    """The union's vertices (x, y) and each one's band: the farthest past it
    that Bullet's tolerance can accept a point of an edge ending there
    (1e-4 of the edge's length), with margin."""
    band: dict[tuple[float, float], float] = {}
    for kind, c, lo, hi, d, _, _ in table.tolist():
        b = BULLET_EDGE_TOL * d * 1.01 + 1e-7
        for end in (lo, hi):
            key = (c, end) if kind == 0.0 else (end, c)
            band[key] = max(band.get(key, 0.0), b)
    vx = np.array([k[0] for k in band], dtype=float)
    vy = np.array([k[1] for k in band], dtype=float)
    return vx, vy, np.array(list(band.values()), dtype=float)


def _marker_quads(vx, vy, band):
    """Around each vertex a square of half size m = MARK * band, its four
    walls running m past the square's corners (a '#'): a ray that comes
    within band of the vertex crosses one of them at least m from its ends,
    far outside any tolerance or culling of Bullet's."""
    out = []
    for x, y, b in zip(vx.tolist(), vy.tolist(), band.tolist()):
        m = MARK * b
        e = 2.0 * m
        out += [(x - m, y - e, x - m, y + e), (x + m, y - e, x + m, y + e),
                (x - e, y - m, x + e, y - m), (x - e, y + m, x + e, y + m)]
    return out


def _wall_body(segments, z: float, c: int) -> int:
    """A static body of vertical walls (x0, y0) -> (x1, y1), z - 1 to z + 1; -1 if none."""
    verts: list[list[float]] = []
    idx: list[int] = []
    for (x0, y0, x1, y1) in segments:
        b = len(verts)
        verts.extend([[x0, y0, z - 1.0], [x1, y1, z - 1.0], [x1, y1, z + 1.0], [x0, y0, z + 1.0]])
        idx.extend([b, b + 1, b + 2, b, b + 2, b + 3])
    if not verts:
        return -1
    pb = pybullet()
    shape = pb.createCollisionShape(pb.GEOM_MESH, vertices=verts, indices=idx,
                                    flags=pb.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=c)
    return pb.createMultiBody(0, shape, physicsClientId=c)


class _Geo:
    """One (level, radius)'s walls in the shared client, and its exact-rule data."""
    __slots__ = ("z", "marker", "table", "vx", "vy", "vr", "reach", "xs", "ys")

    def __init__(self, z, marker, table, vx, vy, band):
        self.z = z
        self.marker = marker                 # the markers' body id
        self.table = table
        self.vx, self.vy = vx, vy
        self.vr = 2.5 * MARK * band          # an origin this near (Chebyshev) a vertex: the exact rule
        self.reach = float(self.vr.max()) if len(band) else 0.0
        self.xs = sorted(set(vx.tolist()))   # the vertices' coordinates, for a quick first test
        self.ys = sorted(set(vy.tolist()))

    def near_vertex(self, x: float, y: float) -> bool:
        """Whether (x, y) lies within a marker's reach of a vertex (inside or on
        its marker, where the marker's walls need not be crossed)."""
        reach = self.reach
        if not reach:
            return False
        xs = self.xs
        k = bisect_left(xs, x - reach)
        if k == len(xs) or xs[k] > x + reach:
            return False
        ys = self.ys
        k = bisect_left(ys, y - reach)
        if k == len(ys) or ys[k] > y + reach:
            return False
        q = np.maximum(np.abs(self.vx - x), np.abs(self.vy - y)) <= self.vr
        return bool(q.any())


def _ring_distance(solid: np.ndarray) -> np.ndarray:
    """For every tile, the Chebyshev distance in tiles to the nearest solid tile,
    minus 1 (0 for a tile touching a solid one, -1 for a solid tile; a large
    number when there is none)."""
    H, W = solid.shape
    out = np.full((H, W), 10 ** 6, dtype=np.int64)
    si, sj = np.nonzero(solid)
    if len(si) == 0:
        return out
    ii, jj = np.mgrid[0:H, 0:W]
    best = out
    for k in range(0, len(si), 256):
        a, b = si[k:k + 256], sj[k:k + 256]
        d = np.maximum(np.abs(ii[..., None] - a), np.abs(jj[..., None] - b)).min(axis=-1) - 1
        best = np.minimum(best, d)
    return best


class World:
    """One level's solid tiles as pybullet meshes, one per caster radius.

    `solid` is (H, W) bool, row i covering y in [i - H/2, i + 1 - H/2] and
    column j covering x in [j - W/2, j + 1 - W/2]; `width`, `height` are the
    arena's size (the grid's, one tile per unit)."""

    def __init__(self, solid: np.ndarray, width: float, height: float, radii=()):
        self.solid = np.array(solid, dtype=bool)
        self.solid.setflags(write=False)
        self.H, self.W = self.solid.shape
        self.width = float(width)
        self.height = float(height)
        self.ox = self.W / 2.0          # grid u = x + ox
        self.oy = self.H / 2.0
        self.any_solid = bool(self.solid.any())
        self._rows = [list(map(bool, row)) for row in self.solid]
        self._ring = [list(map(int, row)) for row in _ring_distance(self.solid)]
        self._client: int | None = None
        self._gen: int | None = None
        self._geo: dict[float, _Geo] = {}
        self._from1 = np.zeros((1, 3))
        self._to1 = np.zeros((1, 3))
        self._bufs: dict = {}
        self.radii = tuple(float(r) for r in radii)   # the casters' radii (walls built on first use)
        self.rays = 0                   # rays cast so far (statistics)

    # --- pybullet ---------------------------------------------------------------
    def _ensure_body(self, r: float) -> _Geo:
        """Radius r's walls (in the shared client), built on first use."""
        gen = self._gen
        if gen is not None and gen == _GENERATION[0] and gen == _SHARED["generation"]:
            geo = self._geo.get(r)
            if geo is not None:
                return geo
        c, gen = shared_client()
        if self._gen != gen:
            self._client = c
            self._gen = gen
            self._geo = {}
        geo = self._geo.get(r)
        if geo is None:
            geo = self._geo[r] = _mesh_geo(self.solid, r)
        return geo

    def close(self) -> None:
        """Forget the client (the walls stay in it, shared with identical levels)."""
        self._client = None
        self._gen = None
        self._geo = {}

    def __getstate__(self):
        d = dict(self.__dict__)
        d["_client"] = None
        d["_gen"] = None
        d["_geo"] = {}
        return d

    # --- cheap analytic tests --------------------------------------------------------
    def clearance(self, x: float, y: float) -> float:
        """A lower bound of the Chebyshev distance from (x, y) to every solid
        tile (0 outside the grid or on a solid tile)."""
        u = x + self.ox
        v = y + self.oy
        j = math.floor(u)
        i = math.floor(v)
        if i < 0 or j < 0 or i >= self.H or j >= self.W:
            return 0.0
        k = self._ring[i][j]
        if k < 0:
            return 0.0
        fu = u - j
        fv = v - i
        return k + min(fu, 1.0 - fu, fv, 1.0 - fv)

    def inside(self, x: float, y: float, r: float, tol: float = 1e-9) -> bool:
        """Whether (x, y) lies inside some solid tile grown by r (or within
        `tol` of one: a ray that starts on a wall would not see it)."""
        r = r + tol
        if self.clearance(x, y) > r + 1e-6:     # a lower bound: no solid tile within reach
            return False
        u = x + self.ox
        v = y + self.oy
        j0 = max(math.floor(u - r), 0)
        j1 = min(math.ceil(u + r) - 1, self.W - 1)
        i0 = max(math.floor(v - r), 0)
        i1 = min(math.ceil(v + r) - 1, self.H - 1)
        rows = self._rows
        for i in range(i0, i1 + 1):
            row = rows[i]
            for j in range(j0, j1 + 1):
                if row[j]:
                    return True
        return False

    def _cells_near(self, x: float, y: float, reach: float):
        """Solid cells (centre x, centre y) within Chebyshev `reach` of (x, y)."""
        u = x + self.ox
        v = y + self.oy
        j0 = max(math.floor(u - reach), 0)
        j1 = min(math.ceil(u + reach) - 1, self.W - 1)
        i0 = max(math.floor(v - reach), 0)
        i1 = min(math.ceil(v + reach) - 1, self.H - 1)
        out = []
        rows = self._rows
        for i in range(i0, i1 + 1):
            row = rows[i]
            for j in range(j0, j1 + 1):
                if row[j]:
                    out.append((j + 0.5 - self.ox, i + 0.5 - self.oy))
        return out

    # --- rays ------------------------------------------------------------------------
    def _buffers(self, n: int, z: float):
        """Reused (n, 3) from/to arrays (C-contiguous float64, pybullet's fast
        path), their third column already at height z."""
        key = (n, z)
        buf = self._bufs.get(key)
        if buf is None:
            if len(self._bufs) > 64:
                self._bufs.clear()
            a = np.empty((n, 3))
            b = np.empty((n, 3))
            a[:, 2] = z
            b[:, 2] = z
            buf = self._bufs[key] = (a, b, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
        return buf

    def _fractions(self, geo: _Geo, a, b, n):
        """The exact rule's fractions (1.0 where nothing is hit) of the n rays
        a -> b, none starting near a vertex: pybullet's, except where its first
        hit is a vertex's marker (the ray passes near a wall's end before any
        wall: there pybullet's tolerance and its tree disagree, so the rule is
        computed here)."""
        self.rays += n
        res = pybullet().rayTestBatch(a, b, physicsClientId=self._client)
        frac = np.fromiter(map(_FRACTION, res), float, n)
        if geo.marker >= 0:
            band = np.fromiter(map(_BODY, res), np.int64, n) == geo.marker
            if band.any():
                frac[band] = exact_fractions(geo.table, a[band, 0], a[band, 1], b[band, 0], b[band, 1])
        return frac

    def _cast(self, geo, x, y, fx, fy, tx, ty):
        """Fractions (1.0 where nothing is hit) of rays from (fx, fy) to
        (tx, ty) at radius geo's height; fx None: every ray starts at (x, y),
        which is not near a vertex (the caller checks)."""
        n = len(tx)
        if fx is not None:
            fx = np.asarray(fx, dtype=float)
            fy = np.asarray(fy, dtype=float)
            near = [k for k in range(n) if geo.near_vertex(float(fx[k]), float(fy[k]))]
            if near:
                out = np.empty(n)
                out[near] = exact_fractions(geo.table, fx[near], fy[near], tx[near], ty[near])
                rest = np.setdiff1d(np.arange(n), near)
                if len(rest):
                    out[rest] = self._cast(geo, x, y, fx[rest], fy[rest], tx[rest], ty[rest])
                return out
        if n <= MAX_RAYS:
            a, b, ax, ay, bx, by = self._buffers(n, geo.z)
            if fx is None:
                ax.fill(x)
                ay.fill(y)
            else:
                ax[:] = fx
                ay[:] = fy
            bx[:] = tx
            by[:] = ty
            return self._fractions(geo, a, b, n)
        out = []
        for s in range(0, n, MAX_RAYS):
            e = min(n, s + MAX_RAYS)
            out.append(self._cast(geo, x, y, None if fx is None else fx[s:e], None if fy is None else fy[s:e],
                                  tx[s:e], ty[s:e]))
        return np.concatenate(out)

    def _cast1(self, geo, fx, fy, tx, ty):
        """One ray: the exact rule's fraction, None when nothing is hit."""
        self.rays += 1
        if geo.near_vertex(fx, fy):
            f = float(exact_fractions(geo.table, [fx], [fy], [tx], [ty])[0])
            return None if f >= 1.0 else f
        a = self._from1
        b = self._to1
        a[0, 0] = fx
        a[0, 1] = fy
        a[0, 2] = geo.z
        b[0, 0] = tx
        b[0, 1] = ty
        b[0, 2] = geo.z
        h = _pb.rayTestBatch(a, b, physicsClientId=self._client)[0]
        if h[0] < 0:
            return None
        if h[0] == geo.marker:
            f = float(exact_fractions(geo.table, [fx], [fy], [tx], [ty])[0])
            return None if f >= 1.0 else f
        return h[2]

    def _near_pass(self, px, py, ux, uy, r, cells):
        """The original's per-cell answer over `cells` (scalar), or None."""
        best = None
        for (cx, cy) in cells:
            t = ray_box(px, py, ux, uy, r, cx, cy, 0.5, 0.5)   # a cell: half size 0.5
            if t >= 0.0 and (best is None or t < best):
                best = t
        return best

    @staticmethod
    def _near_pass_many(px, py, ux, uy, r, cells):
        """`_near_pass` for arrays of directions (k,): the best entry per ray,
        inf where no cell counts."""
        k = len(ux)
        cx = np.array([c[0] for c in cells])[None, :]
        cy = np.array([c[1] for c in cells])[None, :]
        h = 0.5 + r
        U = ux[:, None]
        V = uy[:, None]
        zx = np.abs(U) < AXIS_EPS
        zy = np.abs(V) < AXIS_EPS
        safe_u = np.where(zx, 1.0, U)
        safe_v = np.where(zy, 1.0, V)
        a1 = (cx - h - px) / safe_u
        a2 = (cx + h - px) / safe_u
        b1 = (cy - h - py) / safe_v
        b2 = (cy + h - py) / safe_v
        tx1 = np.where(zx, -np.inf, np.minimum(a1, a2))
        tx2 = np.where(zx, np.inf, np.maximum(a1, a2))
        ty1 = np.where(zy, -np.inf, np.minimum(b1, b2))
        ty2 = np.where(zy, np.inf, np.maximum(b1, b2))
        out_x = zx & ((px < cx - h) | (px > cx + h))
        out_y = zy & ((py < cy - h) | (py > cy + h))
        enter = np.maximum(tx1, ty1)
        leave = np.minimum(tx2, ty2)
        ok = ~out_x & ~out_y & (enter <= leave) & (leave > NEAR_EXIT)
        t = np.where(ok, np.maximum(enter, 0.0), np.inf)
        return t.min(axis=1) if k else np.zeros(0)

    def sweep(self, x: float, y: float, ux: float, uy: float, r: float, limit: float) -> float:
        """How far a disc of radius r at (x, y) sweeps along the unit (ux, uy)
        before a solid tile stops it (the original's ray rule, see the module
        notes); MAXT if no tile does within `limit`."""
        if not self.any_solid or not (limit > 0.0):
            return MAXT
        geo = self._ensure_body(r)
        inside = self.inside(x, y, r)
        if not inside:
            f = self._cast1(geo, x, y, x + ux * limit, y + uy * limit)
            if f is None:
                return MAXT
            d = f * limit
            if d > NEAR_EXIT:
                return d
        cells = self._cells_near(x, y, r + NEAR_EXIT + 1e-9)
        best = self._near_pass(x, y, ux, uy, r, cells)
        if best is not None and best <= NEAR_EXIT:
            return best
        if limit <= NEAR_EXIT:
            return MAXT if best is None else best
        sx = x + ux * NEAR_EXIT
        sy = y + uy * NEAR_EXIT
        rest = limit - NEAR_EXIT
        f = self._cast1(geo, sx, sy, x + ux * limit, y + uy * limit)
        if f is None:
            return MAXT if best is None else best
        d = NEAR_EXIT + f * rest
        return d if best is None or d < best else best

    def sweep_many(self, x: float, y: float, ux: np.ndarray, uy: np.ndarray, r: float,
                   limit) -> np.ndarray:
        """`sweep` for many unit directions from one origin (one batched ray call,
        plus one more for the rare rays that need the 0.1 rule)."""
        n = len(ux)
        if not self.any_solid or n == 0:
            return np.full(n, MAXT)
        limit = np.asarray(limit, dtype=float)
        if limit.shape != (n,):
            limit = np.full(n, float(limit))
        geo = self._ensure_body(r)
        if self.inside(x, y, r):
            out = np.full(n, MAXT)
            todo = np.flatnonzero(limit > 0.0)
        else:
            if geo.near_vertex(x, y):
                self.rays += n
                frac = exact_fractions(geo.table, np.full(n, x), np.full(n, y), x + ux * limit, y + uy * limit)
            elif n <= MAX_RAYS:
                a, b, ax, ay, bx, by = self._buffers(n, geo.z)
                ax.fill(x)
                ay.fill(y)
                np.multiply(ux, limit, out=bx)
                bx += x
                np.multiply(uy, limit, out=by)
                by += y
                frac = self._fractions(geo, a, b, n)
            else:
                frac = self._cast(geo, x, y, None, None, x + ux * limit, y + uy * limit)
            d = frac * limit
            hit = frac < 1.0
            if d.min() > NEAR_EXIT:             # no ray needs the 0.1 rule
                return np.where(hit, d, MAXT)
            out = np.where(hit, d, MAXT)
            need = hit & (d <= NEAR_EXIT) & (limit > 0.0)
            if not need.any():
                return out
            todo = np.flatnonzero(need)
        if len(todo) == 0:
            return out
        cells = self._cells_near(x, y, r + NEAR_EXIT + 1e-9)
        if not cells:
            best = np.full(len(todo), np.inf)
        elif len(todo) <= 4:            # a few rays: the scalar rule, cell by cell
            near_pass = self._near_pass
            best = np.array([_INF if b is None else b for b in
                             (near_pass(x, y, u, v, r, cells)
                              for u, v in zip(ux[todo].tolist(), uy[todo].tolist()))], dtype=float)
        else:
            best = self._near_pass_many(x, y, ux[todo], uy[todo], r, cells)
        near = best <= NEAR_EXIT
        out[todo] = np.where(np.isinf(best), MAXT, best)
        far = todo[~near & (limit[todo] > NEAR_EXIT)].tolist()
        if far:
            far = np.array(far)
            lim = limit[far]
            fu, fv = ux[far], uy[far]
            f = self._cast(geo, 0.0, 0.0, x + fu * NEAR_EXIT, y + fv * NEAR_EXIT, x + fu * lim, y + fv * lim)
            d = np.where(f < 1.0, NEAR_EXIT + f * (lim - NEAR_EXIT), MAXT)
            out[far] = np.minimum(out[far], d)
        return out

    # --- movement ----------------------------------------------------------------------
    def move_hits(self, x: float, y: float, dx: float, dy: float, r: float):
        """The original's `Collision.TryVoxels2D` for a disc of radius r at
        (x, y) moving by (dx, dy): a list of (t, nx, ny) hits, t in [0, 1] the
        fraction of the move, n the surface normal, one per solid cell its
        sweep meets (`movement.sweep_circle_aabb`, t = 0 for a cell it starts
        in; no 0.1 rule here), in the original's order (rows up, then columns
        right), so `movement.move` merges near-simultaneous hits as it does.
        The cells are those the swept box, grown by r + 0.5, overlaps (the
        original's range; no cell outside it can be met)."""
        if not self.any_solid:
            return ()
        L = math.sqrt(dx * dx + dy * dy)
        if self.clearance(x, y) - r > L + 1e-9:     # no solid cell within reach
            return ()
        e = r + 0.5
        ox, oy = self.ox, self.oy
        x1, y1 = x + dx, y + dy
        j0 = max(math.floor((x if x < x1 else x1) - e + ox), 0)
        j1 = min(math.floor((x if x > x1 else x1) + e + ox), self.W - 1)
        i0 = max(math.floor((y if y < y1 else y1) - e + oy), 0)
        i1 = min(math.floor((y if y > y1 else y1) + e + oy), self.H - 1)
        hits = []
        rows = self._rows
        sweep = sweep_circle_aabb
        for i in range(i0, i1 + 1):
            row = rows[i]
            cy = i + 0.5 - oy
            for j in range(j0, j1 + 1):
                if row[j]:
                    h = sweep(x, y, dx, dy, r, j + 0.5 - ox, cy, 0.5, 0.5)
                    if h is not None:
                        hits.append(h)
        return hits
