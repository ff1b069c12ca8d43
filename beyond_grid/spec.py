"""The game description language: YAML -> a validated GameSpec.

docs/games.md is the reference for every key. Loading checks everything a
game needs before any physics is built: shapes and sizes, names that other
parts refer to, DSL programs of non-player characters (type-checked against
their sensors), event triggers, conditions and effects.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dsl import DslError, Signature, parse, typecheck
from beyond_grid.specio import Field, SpecError, load_yaml

SHAPES = ("sphere", "cylinder", "capsule", "cuboid")
BODIES = ("dynamic", "static", "ghost")
BUILTINS = ("wander", "still")
GENERATORS = ("boxes", "pillars", "maze", "rooms", "walls", "posts")
TRIGGERS = ("use", "contact", "frame", "start")
BINDINGS = {"use": ("actor", "target"), "contact": ("a", "b"), "frame": (), "start": ()}


@dataclass(frozen=True)
class Arena:
    width: float
    height: float
    wall_height: float = 1.0
    wall_thickness: float = 0.5


@dataclass(frozen=True)
class Generator:
    kind: str
    params: dict


@dataclass(frozen=True)
class Spawn:
    mode: str = "random"                   # random | at | region
    points: tuple = ()                     # for at: one (x, y) per instance, cycled
    region: tuple | None = None            # (x0, y0, x1, y1) for region
    away_from: tuple = ()                  # ((template, distance), ...)
    near: tuple | None = None              # (template, distance)
    facing: Any = "random"                 # random | (fx, fy) | ("toward", template)
    clearance: float = 0.0                 # extra free space around it, metres


@dataclass(frozen=True)
class Sensor:
    name: str
    query: str                             # nearest | empty | attacker | var
    templates: tuple = ()
    visible: bool = False                  # nearest: only if in line of sight
    team: str | None = None                # nearest: own | other
    free: bool = False                     # nearest: not held by anyone
    var: str | None = None

    @property
    def type(self) -> str:
        return {"nearest": "object", "var": "float"}.get(self.query, "bool")


@dataclass(frozen=True)
class Controller:
    kind: str                              # policy | program | builtin
    program: str | None = None
    builtin: str | None = None
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Character:
    speed: float
    turn_rate: float                       # degrees per second
    controller: Controller
    sensors: tuple = ()                    # (Sensor, ...)
    templates: tuple = ()                  # names rundist may use


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    shape: str
    radius: float
    height: float
    half_extents: tuple                    # cuboid (hx, hy, hz); others derived
    colour: str
    body: str
    rays: bool                             # visible to rays
    mass: float
    friction: float
    restitution: float
    damping: float
    count: int
    pool: int
    spawn: Spawn
    team: str | None
    character: Character | None

    @property
    def footprint(self) -> float:
        """Radius of the object's outline in the ground plane."""
        if self.shape == "cuboid":
            return (self.half_extents[0] ** 2 + self.half_extents[1] ** 2) ** 0.5
        return self.radius


@dataclass(frozen=True)
class Clause:
    """One condition or effect: its kind and validated arguments."""
    kind: str
    args: dict


@dataclass(frozen=True)
class Event:
    trigger: str
    by: tuple = ()                          # use: who may trigger
    near: tuple | None = None               # use: (template, within)
    between: tuple = ()                     # contact: (A, B)
    every: int = 1                          # frame: period
    cooldown: int = 0
    conditions: tuple = ()
    effects: tuple = ()


@dataclass(frozen=True)
class Tiles:
    cell: float
    region: tuple                           # (x0, y0, x1, y1)
    cleared_by: tuple
    reward: float


@dataclass(frozen=True)
class GameSpec:
    name: str
    file: str
    summary: str
    rules: str
    frames: int
    seeds: int
    arena: Arena
    level: tuple
    objects: tuple
    events: tuple
    tiles: Tiles | None
    vars: dict
    ray_height: float
    ray_range: float
    reward_bound: tuple | None              # (amount, frames): at most `amount` per window of `frames`
    reference: str | None                   # a hand-written policy
    trivial: str | None                     # a trivial baseline policy
    source: str

    def object(self, name: str) -> ObjectSpec:
        return next(o for o in self.objects if o.name == name)

    @property
    def policy_object(self) -> ObjectSpec:
        return next(o for o in self.objects if o.character and o.character.controller.kind == "policy")

    @property
    def features(self) -> frozenset[str]:
        feats = set()
        if self.tiles is not None:
            feats.add("tiles")
        if any(e.kind == "pickup" for ev in self.events for e in ev.effects):
            feats.add("equipment")
        return frozenset(feats)

    @property
    def eval_seeds(self) -> list[int]:
        """The seeds a policy's score is the minimum over."""
        return list(range(1, self.seeds + 1))

    def heldout_seeds(self, n: int | None = None) -> list[int]:
        """Seeds never used in evaluation, for checking generalisation."""
        n = self.seeds if n is None else n
        return list(range(100_001, 100_001 + n))

    def signature(self, role: str | None = None) -> Signature:
        """The DSL names available to the character kind `role` (default: the
        one the policy under test drives)."""
        obj = self.object(role) if role else self.policy_object
        ch = obj.character
        return Signature.from_strings({s.name: s.type for s in ch.sensors}, ch.templates, self.features)

    @property
    def reward_per_frame(self) -> float | None:
        """The declared bound as a rate (None: no bound declared)."""
        return None if self.reward_bound is None else self.reward_bound[0] / self.reward_bound[1]

    def max_future_reward(self, frames_left: int) -> float | None:
        """An upper bound on what the policy's team can still gain in
        `frames_left` frames (None: no bound declared)."""
        if self.reward_bound is None:
            return None
        amount, window = self.reward_bound
        return amount * -(-max(frames_left, 0) // window)

    @property
    def has_use(self) -> bool:
        """Whether `use` does anything for the policy's characters."""
        me = self.policy_object.name
        return any(ev.trigger == "use" and (not ev.by or me in ev.by) for ev in self.events)


# --- loading ------------------------------------------------------------------

def load_spec(path: str | Path) -> GameSpec:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"{path.name}: cannot read: {exc.strerror}") from None
    return parse_spec(text, path.name)


def parse_spec(text: str, file: str = "game.yaml") -> GameSpec:
    root = Field(load_yaml(text, file), "", file)
    root.mapping(["name", "summary", "rules", "frames", "seeds", "arena", "level", "objects",
                  "events", "tiles", "vars", "physics", "reward_per_frame", "reward_bound", "reference",
                  "trivial"])
    arena = _arena(root.get("arena"))
    objects = tuple(_object(f, arena) for f in root.get("objects").list(min_len=1))
    names = [o.name for o in objects]
    for i, n in enumerate(names):
        if names.index(n) != i:
            root.get("objects").child(i, None).child("name", n).fail(f"duplicate object name '{n}'")
    policy = [o for o in objects if o.character and o.character.controller.kind == "policy"]
    if not policy:
        root.get("objects").fail("no object has 'controller: policy' (the character under test)")
    if len(policy) > 1:
        root.get("objects").fail("only one object kind may have 'controller: policy' "
                                 f"(found {', '.join(o.name for o in policy)})")
    vars_ = {k: f.number() for k, f in root.get("vars", {}).items()}
    physics = root.get("physics", {})
    physics.mapping(["ray_height", "ray_range"])
    tiles = _tiles(root.get("tiles"), arena, names) if root.has("tiles") else None
    events = tuple(_event(f, names, vars_) for f in root.get("events", []).list())
    spec = GameSpec(
        name=root.get("name").str(),
        file=file,
        summary=root.get("summary", "").value or "",
        rules=root.get("rules", "").value or "",
        frames=root.get("frames", 3600).integer(1, 10_000_000),
        seeds=root.get("seeds", 50).integer(1, 10_000),
        arena=arena,
        level=tuple(_generator(f) for f in root.get("level", []).list()),
        objects=objects,
        events=events,
        tiles=tiles,
        vars=vars_,
        ray_height=physics.get("ray_height", 0.25).number(0.01),
        ray_range=physics.get("ray_range", 30.0).number(0.5),
        reward_bound=_reward_bound(root),
        reference=root.get("reference").str() if root.has("reference") else None,
        trivial=root.get("trivial").str() if root.has("trivial") else None,
        source=text,
    )
    _check_references(spec, root)
    return spec


def _reward_bound(root: Field):
    if root.has("reward_per_frame") and root.has("reward_bound"):
        root.fail("give either reward_per_frame or reward_bound, not both")
    if root.has("reward_per_frame"):
        return (root.get("reward_per_frame").number(0), 1)
    if root.has("reward_bound"):
        f = root.get("reward_bound")
        f.mapping(["amount", "frames"])
        return (f.get("amount").number(0), f.get("frames").integer(1))
    return None


def _arena(f: Field) -> Arena:
    f.mapping(["size", "wall_height", "wall_thickness"])
    w, h = f.get("size").pair(lo=2.0)
    return Arena(w, h, f.get("wall_height", 1.0).number(0.1), f.get("wall_thickness", 0.5).number(0.05))


def _generator(f: Field) -> Generator:
    m = f.mapping()
    if len(m) != 1:
        f.fail(f"a level step is one generator, as in '- boxes: {{...}}' ({', '.join(GENERATORS)})")
    kind = next(iter(m))
    Field(kind, f.path, f.file).choice(GENERATORS, "level generator")
    p = f.get(kind)
    allowed = {
        "boxes": ["count", "size", "margin", "height"],
        "pillars": ["count", "radius", "margin", "height"],
        "maze": ["cells", "wall", "loops", "height"],
        "rooms": ["rooms", "door", "wall", "furniture", "furniture_size", "height"],
        "walls": None,
        "posts": None,
    }[kind]
    if kind == "posts":
        posts = []
        for item in p.list():
            vals = item.list()
            if len(vals) not in (3, 4):
                item.fail("a post is [x, y, radius] or [x, y, radius, height]")
            posts.append((vals[0].number(), vals[1].number(), vals[2].number(0.05),
                          vals[3].number(0.05) if len(vals) == 4 else None))
        return Generator(kind, {"posts": tuple(posts)})
    if kind == "walls":
        segs = []
        for s in p.list():
            vals = s.list()
            if len(vals) not in (4, 5):
                s.fail("a wall is [x0, y0, x1, y1] or [x0, y0, x1, y1, thickness]")
            seg = tuple(v.number() for v in vals)
            if seg[0] != seg[2] and seg[1] != seg[3]:
                s.fail("a wall must be horizontal (y0 = y1) or vertical (x0 = x1)")
            segs.append(seg)
        return Generator(kind, {"segments": tuple(segs)})
    p.mapping(allowed)
    params: dict = {}
    if kind in ("boxes", "pillars"):
        params["count"] = p.get("count").span(0, integer=True)
        params["margin"] = p.get("margin", 1.5).number(0)
        params["height"] = p.get("height", 1.0).number(0.05)
        if kind == "boxes":
            size = p.get("size", [[1.0, 3.0], [1.0, 3.0]]).list()
            if len(size) != 2:
                p.get("size").fail("expected [[wmin, wmax], [hmin, hmax]]")
            params["size"] = (size[0].span(0.1), size[1].span(0.1))
        else:
            params["radius"] = p.get("radius", [0.5, 1.2]).span(0.05)
    elif kind == "maze":
        cx, cy = p.get("cells").pair(lo=1)
        params["cells"] = (int(cx), int(cy))
        params["wall"] = p.get("wall", 0.3).number(0.05)
        params["loops"] = p.get("loops", 0.1).number(0, 1)
        params["height"] = p.get("height", 1.0).number(0.05)
    elif kind == "rooms":
        rx, ry = p.get("rooms", [2, 2]).pair(lo=1)
        params["rooms"] = (int(rx), int(ry))
        params["door"] = p.get("door", 2.0).number(0.5)
        params["wall"] = p.get("wall", 0.3).number(0.05)
        params["furniture"] = p.get("furniture", [1, 3]).span(0, integer=True)
        size = p.get("furniture_size", [[0.8, 2.0], [0.8, 2.0]]).list()
        params["furniture_size"] = (size[0].span(0.1), size[1].span(0.1))
        params["height"] = p.get("height", 1.0).number(0.05)
    return Generator(kind, params)


def _colour(f: Field) -> str:
    s = f.str()
    from PIL import ImageColor
    try:
        ImageColor.getrgb(s)
    except ValueError:
        f.fail(f"unknown colour '{s}' (a name like 'red' or '#rrggbb')")
    return s


def _object(f: Field, arena: Arena) -> ObjectSpec:
    f.mapping(["name", "shape", "radius", "height", "size", "colour", "body", "rays", "mass",
               "friction", "restitution", "damping", "count", "pool", "spawn", "team", "character"])
    name = f.get("name").name()
    shape = f.get("shape").choice(SHAPES, "shape")
    if shape == "cuboid":
        size = f.get("size").list()
        if len(size) != 3:
            f.get("size").fail("a cuboid's size is [x, y, z] in metres")
        hx, hy, hz = (s.number(0.01) / 2 for s in size)
        radius, height = max(hx, hy), 2 * hz
    else:
        if f.has("size"):
            f.get("size").fail(f"'size' is for cuboids; a {shape} has 'radius' and 'height'")
        radius = f.get("radius").number(0.01)
        height = 2 * radius if shape == "sphere" else f.get("height", 2 * radius).number(0.01)
        if shape == "capsule" and height < 2 * radius:
            f.get("height").fail(f"a capsule's height (end to end) must be at least 2 x radius = {2 * radius}")
        hx = hy = radius
        hz = height / 2
    has_char = f.has("character")
    # a kind that is given a mass is meant to move
    body = f.get("body", "dynamic" if has_char or f.has("mass") else "static").choice(BODIES, "body")
    if has_char and body != "dynamic":
        f.get("body").fail("a character's body must be dynamic")
    rays = f.get("rays", body != "ghost").bool()
    count = f.get("count", 1).integer(0, 10_000)
    pool = f.get("pool", count).integer(0, 10_000)
    if pool < count:
        f.get("pool").fail(f"pool ({pool}) must be at least count ({count})")
    if pool == 0:
        f.get("pool").fail("an object kind with count 0 needs a pool above 0 (how many can exist at once)")
    default_mass = {"dynamic": 1.0, "static": 0.0, "ghost": 0.0}[body]
    mass = f.get("mass", default_mass).number(0)
    if body == "dynamic" and mass <= 0:
        f.get("mass").fail("a dynamic body needs a mass above 0")
    if body != "dynamic" and mass > 0:
        f.get("mass").fail(f"a {body} body does not move, so it has no mass; use 'body: dynamic'")
    return ObjectSpec(
        name=name, shape=shape, radius=radius, height=height, half_extents=(hx, hy, hz),
        colour=_colour(f.get("colour", "#888888")), body=body, rays=rays, mass=mass,
        friction=f.get("friction", 0.0 if has_char else 0.5).number(0),
        restitution=f.get("restitution", 0.0).number(0, 1),
        damping=f.get("damping", 0.0).number(0, 1),
        count=count, pool=pool,
        spawn=_spawn(f.get("spawn", "random"), arena),
        team=f.get("team").name() if f.has("team") else None,
        character=_character(f.get("character")) if has_char else None,
    )


def _spawn(f: Field, arena: Arena) -> Spawn:
    if f.value == "random" or f.value is None:
        return Spawn()
    f.mapping(["at", "region", "away_from", "near", "facing", "clearance"])
    mode, points, region = "random", (), None
    if f.has("at"):
        mode = "at"
        pts = f.get("at").list(min_len=1)
        if all(not isinstance(p.value, list) for p in pts):
            pts = [f.get("at")]
        points = tuple(p.pair() for p in pts)
        for p, (x, y) in zip(pts, points):
            if abs(x) > arena.width / 2 or abs(y) > arena.height / 2:
                p.fail(f"point ({x}, {y}) is outside the arena")
    if f.has("region"):
        if mode == "at":
            f.fail("give either 'at' or 'region', not both")
        vals = f.get("region").list()
        if len(vals) != 4:
            f.get("region").fail("a region is [x0, y0, x1, y1]")
        x0, y0, x1, y1 = (v.number() for v in vals)
        if x0 >= x1 or y0 >= y1:
            f.get("region").fail("a region needs x0 < x1 and y0 < y1")
        mode, region = "region", (x0, y0, x1, y1)
    away = []
    if f.has("away_from"):
        for item in f.get("away_from").list_or_one():
            item.mapping(["object", "distance"])
            away.append((item.get("object").name(), item.get("distance").number(0)))
    near = None
    if f.has("near"):
        n = f.get("near")
        n.mapping(["object", "distance"])
        near = (n.get("object").name(), n.get("distance").number(0.1))
    facing: Any = "random"
    if f.has("facing"):
        fv = f.get("facing")
        if isinstance(fv.value, dict):
            fv.mapping(["toward"])
            facing = ("toward", fv.get("toward").name())
        elif fv.value != "random":
            fx, fy = fv.pair()
            if fx == 0 and fy == 0:
                fv.fail("a facing must not be the zero vector")
            facing = (fx, fy)
    clearance = f.get("clearance", 0.0).number(0)
    return Spawn(mode, points, region, tuple(away), near, facing, clearance)


def _character(f: Field) -> Character:
    f.mapping(["speed", "turn_rate", "controller", "sensors", "templates"])
    sensors = tuple(_sensor(name, sf) for name, sf in f.get("sensors", {}).items())
    templates = tuple(t.name() for t in f.get("templates", []).list())
    return Character(
        speed=f.get("speed").number(0),
        turn_rate=f.get("turn_rate").number(0, strict_lo=True),
        controller=_controller(f.get("controller")),
        sensors=sensors,
        templates=templates,
    )


def _controller(f: Field) -> Controller:
    if f.value == "policy":
        return Controller("policy")
    if isinstance(f.value, str):
        f.fail(f"unknown controller '{f.value}' (policy, {{program: ...}}, {{builtin: ...}})")
    m = f.mapping()
    if "program" in m:
        f.mapping(["program"])
        return Controller("program", program=f.get("program").str())
    if "builtin" in m:
        name = f.get("builtin").choice(BUILTINS, "built-in behaviour")
        params = {k: v for k, v in m.items() if k != "builtin"}
        if name == "wander":
            f.mapping(["builtin", "turn_every", "avoid"])
            params = {"turn_every": f.get("turn_every", [30, 120]).span(1, integer=True),
                      "avoid": f.get("avoid", 2.0).number(0)}
        else:
            f.mapping(["builtin"])
        return Controller("builtin", builtin=name, params=params)
    f.fail("a controller is 'policy', {program: \"(...)\"} or {builtin: wander}")


def _sensor(name: str, f: Field) -> Sensor:
    Field(name, f.path, f.file).name()
    m = f.mapping(["nearest", "visible", "team", "free", "empty", "attacker", "var"])
    kinds = [k for k in ("nearest", "empty", "attacker", "var") if k in m]
    if len(kinds) != 1:
        f.fail("a sensor is one query: nearest, empty, attacker or var")
    kind = kinds[0]
    if kind == "nearest":
        templates = tuple(t.name() for t in f.get("nearest").list_or_one())
        team = f.get("team").choice(["own", "other"], "team") if f.has("team") else None
        return Sensor(name, "nearest", templates, f.get("visible", False).bool(), team,
                      f.get("free", False).bool())
    if set(m) - {kind}:
        f.fail(f"'{kind}' takes no options")
    if kind == "empty":
        if f.get("empty").value is not True:
            f.get("empty").fail("write 'empty: true' (holding nothing)")
        return Sensor(name, "empty")
    if kind == "attacker":
        return Sensor(name, "attacker", (f.get("attacker").name(),))
    return Sensor(name, "var", var=f.get("var").name())


def _tiles(f: Field, arena: Arena, names: list[str]) -> Tiles:
    f.mapping(["cell", "region", "cleared_by", "reward"])
    region = (-arena.width / 2, -arena.height / 2, arena.width / 2, arena.height / 2)
    if f.has("region"):
        vals = f.get("region").list()
        if len(vals) != 4:
            f.get("region").fail("a region is [x0, y0, x1, y1]")
        region = tuple(v.number() for v in vals)
    cleared = tuple(c.name() for c in f.get("cleared_by").list_or_one())
    for i, c in enumerate(cleared):
        if c not in names:
            f.get("cleared_by").fail(f"unknown object '{c}' ({', '.join(names)})")
    return Tiles(f.get("cell").number(0.1), region, cleared, f.get("reward", 1.0).number())


# --- events -------------------------------------------------------------------

CONDITIONS = ("holding", "speed_above", "flag", "var_above", "var_below", "visible", "hidden",
              "same_team", "chance")
EFFECTS = ("reward", "spawn", "despawn", "respawn", "pickup", "drop", "consume", "throw", "kick", "end",
           "add", "set_flag", "clear_flag", "kickoff")


def _event(f: Field, names: list[str], vars_: dict) -> Event:
    f.mapping(["on", "by", "near", "between", "every", "cooldown", "if", "do"])
    trigger = f.get("on").choice(TRIGGERS, "trigger")
    bound = BINDINGS[trigger]
    by: tuple = ()
    near = None
    between: tuple = ()
    if trigger == "use":
        by = tuple(b.name() for b in f.get("by", []).list_or_one()) if f.has("by") else ()
        if f.has("near"):
            n = f.get("near")
            n.mapping(["object", "within"])
            near = (n.get("object").name(), n.get("within").number(0))
    elif f.has("by") or f.has("near"):
        f.fail("'by' and 'near' belong to 'on: use' events")
    if trigger == "contact":
        pair = f.get("between").list()
        if len(pair) != 2:
            f.get("between").fail("contact is between two object kinds: [a, b]")
        between = tuple(p.name() for p in pair)
    elif f.has("between"):
        f.fail("'between' belongs to 'on: contact' events")
    every = f.get("every", 1).integer(1) if trigger == "frame" else 1
    ctx = _Ctx(names, set(bound), vars_, f.file)
    conds = tuple(_clause(c, CONDITIONS, ctx, "condition") for c in f.get("if", []).list())
    effects = tuple(_clause(e, EFFECTS, ctx, "effect") for e in f.get("do").list(min_len=1))
    return Event(trigger, by, near, between, every, f.get("cooldown", 0).integer(0), conds, effects)


@dataclass
class _Ctx:
    names: list
    bound: set
    vars: dict
    file: str

    def ref(self, f: Field) -> str:
        """An object reference: a bound name (actor, target, a, b) or an
        object kind (its first live instance)."""
        s = f.name()
        if s in self.bound or s in self.names:
            return s
        options = sorted(self.bound) + self.names
        f.fail(f"unknown object '{s}' (here: {', '.join(options)})")

    def kind(self, f: Field) -> str:
        s = f.name()
        if s not in self.names:
            f.fail(f"unknown object kind '{s}' ({', '.join(self.names)})")
        return s

    def var(self, f: Field) -> str:
        s = f.name()
        if s not in self.vars:
            f.fail(f"unknown variable '{s}' (declared: {', '.join(self.vars) or 'none'})")
        return s


def _clause(f: Field, table: tuple, ctx: _Ctx, what: str) -> Clause:
    if isinstance(f.value, str):
        kind, arg = f.value, Field(True, f.path, f.file)
    else:
        m = f.mapping()
        if len(m) != 1:
            f.fail(f"an {what} is one key, as in '- {table[0]}: ...' ({', '.join(table)})")
        kind = str(next(iter(m)))
        arg = f.get(kind)
    Field(kind, f.path, f.file).choice(table, what)
    return Clause(kind, _ARGS[kind](arg, ctx))


def _who_what(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["who", "what"])
    what = f.get("what", "something").value
    if what not in ("nothing", "something") and what not in ctx.names:
        f.get("what").fail(f"expected nothing, something or an object kind, got {what!r}")
    return {"who": ctx.ref(f.get("who", "actor")), "what": what}


def _reward(f: Field, ctx: _Ctx) -> dict:
    if not isinstance(f.value, dict):
        return {"amount": f.number(), "var": None, "team": None, "of": None}
    f.mapping(["amount", "team", "of", "var"])
    out = {"amount": f.get("amount", 1.0).number() if not f.has("var") else None,
           "var": ctx.var(f.get("var")) if f.has("var") else None,
           "team": f.get("team").choice(["own", "other"], "team") if f.has("team") else None,
           "of": ctx.ref(f.get("of")) if f.has("of") else None}
    if out["team"] and not out["of"]:
        f.fail("'team' needs 'of' (whose team: own or other)")
    return out


def _spawn_effect(f: Field, ctx: _Ctx) -> dict:
    if isinstance(f.value, str):
        return {"object": ctx.kind(f), "count": 1, "near": None}
    f.mapping(["object", "count", "near"])
    near = None
    if f.has("near"):
        n = f.get("near")
        n.mapping(["object", "distance"])
        near = (ctx.ref(n.get("object")), n.get("distance").number(0.1))
    return {"object": ctx.kind(f.get("object")), "count": f.get("count", 1).integer(1), "near": near}


def _flag(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["of", "name"])
    return {"of": ctx.ref(f.get("of")), "name": f.get("name").name()}


def _var_cmp(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["var", "value"])
    return {"var": ctx.var(f.get("var")), "value": f.get("value").number()}


def _add(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["var", "amount", "min", "max"])
    return {"var": ctx.var(f.get("var")), "amount": f.get("amount").number(),
            "min": f.get("min", -1e18).number(), "max": f.get("max", 1e18).number()}


def _sight(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["viewer", "target"])
    return {"viewer": ctx.ref(f.get("viewer")), "target": ctx.ref(f.get("target"))}


def _pair_refs(f: Field, ctx: _Ctx) -> dict:
    refs = f.list()
    if len(refs) != 2:
        f.fail("expected two objects: [a, b]")
    return {"a": ctx.ref(refs[0]), "b": ctx.ref(refs[1])}


def _speed(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["of", "value"])
    return {"of": ctx.ref(f.get("of")), "value": f.get("value").number(0)}


def _throw(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["who", "speed"])
    return {"who": ctx.ref(f.get("who", "actor")), "speed": f.get("speed").number(0)}


def _kick(f: Field, ctx: _Ctx) -> dict:
    f.mapping(["object", "speed"])
    return {"object": ctx.ref(f.get("object", "target")), "speed": f.get("speed").number(0)}


def _pickup(f: Field, ctx: _Ctx) -> dict:
    if f.value is True or isinstance(f.value, str):
        item = "target" if f.value is True else ctx.ref(f)
        return {"who": "actor", "item": item}
    f.mapping(["who", "item"])
    return {"who": ctx.ref(f.get("who", "actor")), "item": ctx.ref(f.get("item"))}


def _ref_or_true(default: str):
    def read(f: Field, ctx: _Ctx) -> dict:
        return {"of": default if f.value is True else ctx.ref(f)}
    return read


def _true(f: Field, ctx: _Ctx) -> dict:
    if f.value is not True:
        f.fail("takes no arguments; write it alone")
    return {}


def _chance(f: Field, ctx: _Ctx) -> dict:
    return {"p": f.number(0, 1)}


_ARGS = {
    "holding": _who_what, "speed_above": _speed, "flag": _flag, "var_above": _var_cmp,
    "var_below": _var_cmp, "visible": _sight, "hidden": _sight, "same_team": _pair_refs,
    "chance": _chance,
    "reward": _reward, "spawn": _spawn_effect, "despawn": _ref_or_true("b"),
    "respawn": _ref_or_true("b"), "pickup": _pickup, "drop": _ref_or_true("actor"),
    "consume": _ref_or_true("actor"),
    "throw": _throw, "kick": _kick, "end": _true, "add": _add, "set_flag": _flag,
    "clear_flag": _flag, "kickoff": _true,
}


def _check_references(spec: GameSpec, root: Field) -> None:
    names = {o.name for o in spec.objects}
    objs = root.get("objects").list()
    for i, o in enumerate(spec.objects):
        of = objs[i]
        for t, _d in o.spawn.away_from:
            if t not in names:
                of.get("spawn").fail(f"away_from: unknown object kind '{t}'")
        if o.spawn.near and o.spawn.near[0] not in names:
            of.get("spawn").fail(f"near: unknown object kind '{o.spawn.near[0]}'")
        if isinstance(o.spawn.facing, tuple) and o.spawn.facing[0] == "toward" and o.spawn.facing[1] not in names:
            of.get("spawn").fail(f"facing: unknown object kind '{o.spawn.facing[1]}'")
        ch = o.character
        if ch is None:
            continue
        cf = of.get("character")
        for s in ch.sensors:
            for t in s.templates:
                if t not in names:
                    cf.get("sensors").child(s.name, None).fail(f"unknown object kind '{t}'")
            if s.query == "var" and s.var not in spec.vars:
                cf.get("sensors").child(s.name, None).fail(f"unknown variable '{s.var}'")
        for t in ch.templates:
            if t not in names:
                cf.get("templates").fail(f"unknown object kind '{t}'")
        try:
            sig = spec.signature(o.name)
        except DslError as err:
            cf.get("sensors").fail(err.message)
        if ch.controller.kind == "program":
            pf = cf.get("controller").get("program")
            try:
                typecheck(parse(ch.controller.program, origin=f"{spec.file}: {pf.path}"), sig,
                          source=ch.controller.program, origin=f"{spec.file}: {pf.path}")
            except DslError as err:
                raise SpecError(err.one_line()) from None
    for ev_f, ev in zip(root.get("events", []).list(), spec.events):
        for t in ev.by + ev.between + ((ev.near[0],) if ev.near else ()):
            if t not in names:
                ev_f.fail(f"unknown object kind '{t}' ({', '.join(sorted(names))})")
    for key in ("reference", "trivial"):
        text = getattr(spec, key)
        if text is None:
            continue
        try:
            typecheck(parse(text, origin=f"{spec.file}: {key}"), spec.signature(), source=text,
                      origin=f"{spec.file}: {key}")
        except DslError as err:
            raise SpecError(err.one_line()) from None
