"""One pybullet world holding one level.

A World is one pybullet client in DIRECT mode. The level's static geometry
(ground, walls, obstacles) is ONE compound body, so a ray costs about the same
however many walls there are. Every object kind gets a pool of bodies made
once; bodies not in play are *parked*: moved away with collisions and rays
off. Nothing is created or destroyed during a rollout, and a new rollout of
the same level restores the saved initial state instead of rebuilding.

Collision groups (pybullet's filter in AND mode): static geometry, solid
bodies (characters, balls, buttons) and ghosts that rays see but nothing
bumps into (cheese). A ghost that rays do not see either (a goal marker) has
no body at all.
"""
from __future__ import annotations

import math

import numpy as np
from beyond_grid._pybullet import connect_direct, pb

from beyond_grid.level import Level
from beyond_grid.spec import GameSpec, ObjectSpec

HZ = 60
DT = 1.0 / HZ
MAX_RAYS = 16383          # pybullet returns nothing for 16384 rays in one call

G_STATIC, G_SOLID, G_GHOST = 1, 2, 4
MASKS = {G_STATIC: G_STATIC | G_SOLID, G_SOLID: G_STATIC | G_SOLID, G_GHOST: G_STATIC, 0: 0}
PARK_Z = -50.0
SIDES_PER_CYLINDER = 16


def body_group(obj: ObjectSpec) -> int | None:
    """The collision group of an object kind's bodies, None for no body."""
    if obj.body == "ghost":
        return G_GHOST if obj.rays else None
    return G_SOLID


class World:
    def __init__(self, spec: GameSpec, level: Level):
        self.spec = spec
        self.level = level
        self._kind_index = {o.name: i for i, o in enumerate(spec.objects)}
        self.cid = connect_direct()
        c = self.cid
        pb.setGravity(0, 0, 0, physicsClientId=c)     # planar: nothing falls, nothing needs a floor
        pb.setTimeStep(DT, physicsClientId=c)
        # 10 solver iterations (pybullet's default is 50): crowds of players
        # around a ball cost a third less per step, with no visible difference
        pb.setPhysicsEngineParameter(numSubSteps=1, deterministicOverlappingPairs=1, numSolverIterations=10,
                                     collisionFilterMode=0, physicsClientId=c)
        self.static = self._static_body()
        # bodies[kind] = list of body ids (the kind's pool); -1 where a kind has no bodies
        self.bodies: dict[str, list[int]] = {}
        self.groups: dict[str, int | None] = {}
        max_id = self.static
        for obj in spec.objects:
            g = body_group(obj)
            self.groups[obj.name] = g
            ids = [self._make_body(obj, k) for k in range(obj.pool)] if g is not None else [-1] * obj.pool
            self.bodies[obj.name] = ids
            max_id = max([max_id] + ids)
        self.body_kind = np.full(max_id + 2, -1, dtype=np.int64)  # index body id + 1
        for k, obj in enumerate(spec.objects):
            for b in self.bodies[obj.name]:
                if b >= 0:
                    self.body_kind[b + 1] = k
        self.body_kind_list = self.body_kind.tolist()
        self.saved = pb.saveState(physicsClientId=c)
        self.owner = None        # the episode playing in this world

    # --- building -------------------------------------------------------------
    def _static_body(self) -> int:
        """All walls and obstacles as ONE body: a triangle mesh of their
        upright sides (nothing ever touches a top: the world is planar).

        Measured on a 46-wall maze (pybullet 3.2.7): 4 us per ray against
        this mesh, 9-10 us against the same walls as boxes (compound or
        separate bodies), and about the same collision cost as boxes. (A
        compound made by createCollisionShapeArray keeps at most 16 children,
        silently; that is why it is not used.)"""
        c = self.cid
        verts, idx = static_mesh(self.level)
        shape = pb.createCollisionShape(pb.GEOM_MESH, vertices=verts, indices=idx,
                                        flags=pb.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=c)
        body = pb.createMultiBody(0, shape, physicsClientId=c)
        pb.setCollisionFilterGroupMask(body, -1, G_STATIC, MASKS[G_STATIC], physicsClientId=c)
        pb.changeDynamics(body, -1, lateralFriction=0.3, restitution=0.3, physicsClientId=c)
        return body

    def _make_body(self, obj: ObjectSpec, k: int) -> int:
        c = self.cid
        if obj.shape == "sphere":
            shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=obj.radius, physicsClientId=c)
        elif obj.shape == "cylinder":
            shape = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=obj.radius, height=obj.height,
                                            physicsClientId=c)
        elif obj.shape == "capsule":
            shape = pb.createCollisionShape(pb.GEOM_CAPSULE, radius=obj.radius,
                                            height=max(obj.height - 2 * obj.radius, 1e-3), physicsClientId=c)
        else:
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(obj.half_extents), physicsClientId=c)
        mass = obj.mass if obj.body == "dynamic" else 0.0
        body = pb.createMultiBody(mass, shape, basePosition=self.park_position(obj.name, k), physicsClientId=c)
        dyn = dict(lateralFriction=obj.friction, restitution=obj.restitution,
                   linearDamping=obj.damping, angularDamping=obj.damping,
                   activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
        if obj.character is not None:
            dyn["localInertiaDiagonal"] = [0.0, 0.0, 0.0]   # characters never tip or spin
        elif obj.body == "dynamic":
            dyn["rollingFriction"] = 0.001
        pb.changeDynamics(body, -1, **dyn)
        pb.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=c)
        return body

    def park_position(self, kind: str, k: int) -> list[float]:
        i = self._kind_index[kind]
        return [1000.0 + 3.0 * k, 1000.0 + 3.0 * i, PARK_Z]

    # --- per rollout ------------------------------------------------------------
    def restore(self):
        pb.restoreState(self.saved, physicsClientId=self.cid)

    def place(self, kind: str, body: int, x: float, y: float, z: float,
              vel: tuple = (0.0, 0.0, 0.0)):
        """Put a pooled body into play at (x, y, z)."""
        if body < 0:
            return
        c = self.cid
        pb.resetBasePositionAndOrientation(body, [x, y, z], [0, 0, 0, 1], physicsClientId=c)
        pb.resetBaseVelocity(body, list(vel), [0, 0, 0], physicsClientId=c)
        g = self.groups[kind]
        pb.setCollisionFilterGroupMask(body, -1, g, MASKS[g], physicsClientId=c)

    def park(self, kind: str, body: int, k: int):
        if body < 0:
            return
        c = self.cid
        pb.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=c)
        pb.resetBasePositionAndOrientation(body, self.park_position(kind, k), [0, 0, 0, 1], physicsClientId=c)
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def set_velocity(self, body: int, vx: float, vy: float, vz: float = 0.0):
        pb.resetBaseVelocity(body, (vx, vy, vz), (0.0, 0.0, 0.0), physicsClientId=self.cid)

    def step(self):
        pb.stepSimulation(physicsClientId=self.cid)

    def cast(self, frm: np.ndarray, to: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hit fractions and hit body ids (-1: nothing), as lists, of rays
        frm -> to ((N, 3) float64 arrays, or lists of (x, y, z)), in as few
        pybullet calls as its limit allows."""
        n = len(frm)
        if n <= MAX_RAYS:
            res = pb.rayTestBatch(frm, to, numThreads=1, physicsClientId=self.cid)
        else:
            res = []
            for s in range(0, n, MAX_RAYS):
                res.extend(pb.rayTestBatch(frm[s:s + MAX_RAYS], to[s:s + MAX_RAYS], numThreads=1,
                                           physicsClientId=self.cid))
        return [r[2] for r in res], [r[0] for r in res]

    def close(self):
        # pybullet reuses client ids: disconnect only once, or a later World's
        # client would be cut off by this one's garbage collection.
        if self.cid is None:
            return
        cid, self.cid = self.cid, None
        try:
            pb.disconnect(physicsClientId=cid)
        except pb.error:
            pass

    def __del__(self):
        if getattr(self, "cid", None) is not None:
            self.close()


def merged_boxes(boxes: list[tuple]) -> list[tuple]:
    """Collinear wall pieces that touch or overlap, joined (fewer triangles,
    cheaper rays). Boxes are (cx, cy, hx, hy, height)."""
    def join(items, axis):
        out = []
        key = (lambda b: (round(b[1], 6), round(b[3], 6), b[4], b[0])) if axis == 0 else \
              (lambda b: (round(b[0], 6), round(b[2], 6), b[4], b[1]))
        for b in sorted(items, key=key):
            if out:
                a = out[-1]
                same_line = (abs(a[1] - b[1]) < 1e-6 and abs(a[3] - b[3]) < 1e-6) if axis == 0 else \
                            (abs(a[0] - b[0]) < 1e-6 and abs(a[2] - b[2]) < 1e-6)
                if same_line and a[4] == b[4]:
                    lo_a, hi_a = (a[0] - a[2], a[0] + a[2]) if axis == 0 else (a[1] - a[3], a[1] + a[3])
                    lo_b, hi_b = (b[0] - b[2], b[0] + b[2]) if axis == 0 else (b[1] - b[3], b[1] + b[3])
                    if lo_b <= hi_a + 1e-6:
                        lo, hi = min(lo_a, lo_b), max(hi_a, hi_b)
                        if axis == 0:
                            out[-1] = ((lo + hi) / 2, a[1], (hi - lo) / 2, a[3], a[4])
                        else:
                            out[-1] = (a[0], (lo + hi) / 2, a[2], (hi - lo) / 2, a[4])
                        continue
            out.append(b)
        return out
    return join(join(list(boxes), 0), 1)


def static_mesh(level) -> tuple[list, list]:
    """Vertices and triangle indices of the level's walls' and pillars' sides."""
    verts: list = []
    idx: list = []
    def quad(p0, p1, h):
        base = len(verts)
        verts.extend([[p0[0], p0[1], 0.0], [p1[0], p1[1], 0.0], [p1[0], p1[1], h], [p0[0], p0[1], h]])
        idx.extend([base, base + 1, base + 2, base, base + 2, base + 3])
    for cx, cy, hx, hy, h in merged_boxes(level.boxes):
        corners = [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]
        for k in range(4):
            quad(corners[k], corners[(k + 1) % 4], h)
    for cx, cy, r, h in level.cylinders:
        ring = [(cx + r * math.cos(2 * math.pi * k / SIDES_PER_CYLINDER),
                 cy + r * math.sin(2 * math.pi * k / SIDES_PER_CYLINDER)) for k in range(SIDES_PER_CYLINDER)]
        for k in range(SIDES_PER_CYLINDER):
            quad(ring[k], ring[(k + 1) % SIDES_PER_CYLINDER], h)
    return verts, idx


def rest_height(obj: ObjectSpec) -> float:
    """Height of the object's centre when it stands on the ground."""
    return obj.height / 2 if obj.shape != "sphere" else obj.radius


__all__ = ["World", "HZ", "DT", "rest_height", "static_mesh"]
