"""The game description language: YAML -> a validated GameSpec.

docs/games.md is the reference for every key; docs/architecture.md fixes
these classes as the engine's and the search's view of a game. Sizes are the
original's: diameters, in tiles.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, NoReturn

from beyond_grid.specio import SpecError
from dsl import DslError, Env, Node, Type
from dsl import check as dsl_check
from dsl import parse as dsl_parse
from dsl.errors import not_utf8
from dsl.grammar import RULES
from dsl.types import SENSOR_TYPES, parse_type

SHAPES = ("sphere", "cylinder", "capsule", "cuboid")


def repeated_seed(seeds) -> int | None:
    """The least seed a seed list names more than once (it would count twice), or None."""
    twice = sorted({x for x in seeds if seeds.count(x) > 1})
    return twice[0] if twice else None


@dataclass(frozen=True)
class Shape:
    kind: str                      # sphere | cylinder | capsule | cuboid
    size: tuple[float, ...]        # sphere (d,), cylinder/capsule (d, h), cuboid (x, y, z)

    @property
    def extent(self) -> tuple[float, float]:
        """The 2-D footprint (size x, size y)."""
        if self.kind == "cuboid":
            return float(self.size[0]), float(self.size[1])
        return float(self.size[0]), float(self.size[0])

    @property
    def radius(self) -> float:
        """The original's AverageRadius2D: (size x + size y) / 4."""
        sx, sy = self.extent
        return (sx + sy) / 4.0

    @property
    def box(self) -> bool:
        """Collides as a rounded rectangle (cuboids) rather than a circle."""
        return self.kind == "cuboid"

    @property
    def height(self) -> float:
        if self.kind == "sphere":
            return float(self.size[0])
        return float(self.size[-1])


@dataclass(frozen=True)
class SensorSpec:
    name: str
    expr: Node
    type: Type
    slot: int
    required: bool = False
    visual: bool = False


@dataclass(frozen=True)
class VarSpec:
    """A `let`: set once when the object is created, changed by `=` and `-=`."""
    name: str
    init: Node
    type: Type
    slot: int


@dataclass(frozen=True)
class TemplateSpec:
    name: str
    index: int
    shape: Shape
    speed: float = 1.0
    color: str = "ffffff"
    passable: bool = False
    blocks_vision: bool = False
    hp: float = 1.0
    sensors: tuple[SensorSpec, ...] = ()
    lets: tuple[VarSpec, ...] = ()
    script: Node | None = None         # per-frame program: NPC script, or the player's file policy
    on_collision: Node | None = None   # #0 = the other object
    on_use: Node | None = None
    on_frame: Node | None = None
    functions: tuple[str, ...] = ()    # grammar rows the search adds (player)
    patterns: tuple[Node, ...] = ()    # the game's antipatterns (player)
    template_names: tuple[str, ...] = ()   # every template of the game, by index
    tiles: bool = False                    # the game has a tile layer

    @property
    def radius(self) -> float:
        return self.shape.radius

    @property
    def sensor_types(self) -> dict[str, Type]:
        return {s.name: s.type for s in self.sensors}

    @property
    def required(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sensors if s.required)

    @property
    def slots(self) -> int:
        return len(self.sensors) + len(self.lets)

    def env(self, binders: tuple[Type, ...] = (), effects: bool = True):
        """The names this template's programs may use (its sensors and lets)."""
        names = {s.name: (s.slot, s.type) for s in self.sensors}
        names.update({v.name: (v.slot, v.type) for v in self.lets})
        return Env(names=names, templates=self.template_names, binders=binders,
                   effects=effects, tiles=self.tiles)


@dataclass(frozen=True)
class LevelRule:
    """One rewrite step (docs/games.md, "Levels"): `op` is apply | markov |
    for | par; `rules` the (pattern, replacement) pairs; `count` for `for`;
    `body` the nested steps of `for`."""
    op: str
    rules: tuple[tuple[str, str], ...] = ()
    count: int = 1
    body: tuple[LevelRule, ...] = ()


@dataclass(frozen=True)
class GameSpec:
    name: str
    file: str
    source: str                       # the YAML text (workers re-parse it)
    width: float
    height: float
    frames: int
    seeds: tuple[int, ...]            # evaluation seeds
    templates: tuple[TemplateSpec, ...]
    player: str
    level: tuple[LevelRule, ...] = ()
    setup: tuple[Node, ...] = ()
    on_frame: Node | None = None
    search: dict[str, Any] = field(default_factory=dict)   # length, max_length, min_length
    policies: dict[str, Any] = field(default_factory=dict)  # original, original_alternatives, reference, trivial
    uses_physics: bool = False        # the game throws or drops
    summary: str = ""
    rules: str = ""
    heldout_base: int = 1000

    def template(self, name: str) -> TemplateSpec:
        for t in self.templates:
            if t.name == name:
                return t
        raise SpecError(f"{self.file}: no template named '{name}'")

    @property
    def template_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.templates)

    @property
    def player_template(self) -> TemplateSpec:
        return self.template(self.player)

    @property
    def has_use(self) -> bool:
        return self.player_template.on_use is not None

    @property
    def tiles(self) -> bool:
        return self.player_template.tiles

    def first_seeds(self, n: int | None = None) -> list[int]:
        """The first n evaluation seeds (all of them when n is None); a
        ValueError whose message the caller prefixes with its option's name
        ("--seeds", "evaluate: 'seeds'") when n is out of range."""
        if n is None:
            return list(self.seeds)
        if n < 1:
            raise ValueError(f"must be at least 1, got {n}")
        if n > len(self.seeds):
            raise ValueError(f"{n}: {self.name} has {len(self.seeds)} evaluation seeds")
        return list(self.seeds[:n])

    def heldout_seeds(self, n: int | None = None) -> list[int]:
        n = len(self.seeds) if n is None else n
        return list(range(self.heldout_base, self.heldout_base + n))

    def policy_names(self) -> list[str]:
        """The spec's named policies: `original` (the original game file's
        active policy), `original:2`, `original:3`, ... (its commented-out
        alternatives, in file order; `original:1` is `original`),
        `reference` (ours) and `trivial`."""
        alts = len(self.policies.get("original_alternatives") or ())
        return ["original", *(f"original:{k}" for k in range(2, alts + 2)), "reference", "trivial"]

    def named_policy(self, name: str) -> str | None:
        """The text of the policy called `name` (see policy_names), None where
        `name` is no policy name (program text, a file); SpecError (one line)
        for `original:N` beyond the file's alternatives."""
        m = re.fullmatch(r"original:(\d+)", name)
        if m is None:
            if name not in POLICY_NAMES:
                return None
            text = self.policies.get(name)
            if not text:
                raise SpecError(f"{self.name} has no {name} policy in its spec")
            return str(text)
        k = int(m.group(1))
        alts = list(self.policies.get("original_alternatives") or ())
        if k == 1:
            return self.named_policy("original")
        if not 2 <= k <= len(alts) + 1:
            have = ", ".join(n for n in self.policy_names() if n.startswith("original"))
            raise SpecError(f"{self.name} has no policy {name}; its file keeps {have}")
        return str(alts[k - 2])


# =====================================================================================
# The loader: YAML text -> GameSpec (docs/games.md is the reference for every key)
# =====================================================================================

TOP_KEYS = ("name", "summary", "rules", "arena", "frames", "seeds", "search", "player", "level",
            "templates", "on_frame", "setup", "policies", "heldout_base")
TEMPLATE_KEYS = ("shape", "speed", "color", "passable", "blocks_vision", "hp", "sensors", "let",
                 "policy", "on_collision", "on_use", "on_frame", "functions", "patterns")
SENSOR_KEYS = ("expr", "required", "visual", "type")
SEARCH_KEYS = ("length", "max_length", "min_length")
POLICY_KEYS = ("reference", "trivial", "original_alternatives")
POLICY_NAMES = ("original", "reference", "trivial")    # and original:N (GameSpec.named_policy)
LEVEL_OPS = ("apply", "markov", "for", "par")
SHAPE_SIZES = {"sphere": 1, "cylinder": 2, "capsule": 2, "cuboid": 3}

DEFAULT_ARENA = (8, 8)             # the original's Game.size
DEFAULT_FRAMES = 3600
DEFAULT_SEEDS = 5                  # the original's Settings.numSeeds
FIRST_SEED = 3                     # the original's Settings.SEED
DEFAULT_SEARCH = {"length": 10, "max_length": 10, "min_length": 1}
TRIVIAL = "(go (dir self))"
TILE_OPS = frozenset({"tile", "changeTileTo", "par"})
PHYSICS_OPS = frozenset({"throw", "drop"})


def load_spec(path) -> GameSpec:
    """Read and validate a game file (SpecError, one line, if it is broken)."""
    from pathlib import Path
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"{p.name}: cannot read the file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SpecError(f"{p.name}: {not_utf8(exc)}") from None
    return parse_spec(text, p.name)


def parse_spec(text: str, file: str = "<spec>") -> GameSpec:
    """Validate YAML text as a game (SpecError with one line naming `file`,
    the path inside it and what is wrong)."""
    from beyond_grid.specio import load_yaml
    return _Loader(text, file).game(load_yaml(text, file))


def _ops(node: Node):
    for n in node.walk():
        yield n.op


class _Loader:
    def __init__(self, text: str, file: str):
        self.text = text
        self.file = file
        self.template_names: tuple[str, ...] = ()
        self.tiles = False
        self.names_of: dict[str, dict] = {}      # template -> its Env names

    # --- DSL text ---------------------------------------------------------------
    def _dsl_fail(self, f, exc: DslError) -> NoReturn:
        msg = exc.one_line()
        if not msg.startswith(f.path):
            msg = f"{f.path}: {exc.message}"
        raise SpecError(f"{self.file}: {msg}") from None

    def parse(self, f) -> Node:
        try:
            return dsl_parse(f.str(), origin=f.path)
        except DslError as exc:
            self._dsl_fail(f, exc)

    def check(self, f, node: Node, env: Env, expected: Type | None) -> Type:
        """The node's type in `env` (Type.VOID as `expected` accepts any)."""
        try:
            return dsl_check(node, env, expected, source=f.value, origin=f.path)
        except DslError as exc:
            self._dsl_fail(f, exc)

    def env(self, names: dict, binders=(), effects=True) -> Env:
        return Env(names=dict(names), templates=self.template_names, binders=tuple(binders),
                   effects=effects, tiles=self.tiles)

    # --- the game -----------------------------------------------------------------
    def game(self, data) -> GameSpec:
        from beyond_grid.specio import Field
        root = Field(data, "", self.file)
        root.mapping(TOP_KEYS)
        name = root.get("name").name()
        width, height = self.arena(root.get("arena", list(DEFAULT_ARENA)))
        frames = root.get("frames", DEFAULT_FRAMES).integer(1)
        n_seeds = root.get("seeds", DEFAULT_SEEDS).integer(1)
        heldout = root.get("heldout_base", 1000).integer(0)
        search = self.search(root.get("search", {}))
        level = tuple(self.level_rule(r) for r in root.get("level", []).list())

        tf = root.get("templates")
        items = tf.items()
        if not items:
            tf.fail("a game needs at least one template")
        self.template_names = tuple(n for n, _ in items)
        for tname, _t in items:
            if not tname.isidentifier():
                tf.child(tname, None).fail(f"'{tname}' is not a valid template name")
        pf = root.get("player")
        player = pf.str()
        if player not in self.template_names:
            pf.fail(f"unknown template '{player}' (templates: {', '.join(self.template_names)})")

        # first pass: parse every program (the game's tile flag depends on all of them)
        raw = [self.template_raw(i, tname, t, tname == player) for i, (tname, t) in enumerate(items)]
        of = root.get("on_frame", None)
        on_frame = None if of.value is None else (of, self.parse(of))
        setup = [(s, self.parse(s)) for s in root.get("setup", []).list()]
        nodes = [n for r in raw for _, n in r["programs"]]
        nodes += [n for _, n in setup] + ([on_frame[1]] if on_frame else [])
        ops = {op for n in nodes for op in _ops(n)}
        self.tiles = bool(ops & TILE_OPS) or any("tile" in r["functions"] for r in raw)
        uses_physics = bool(ops & PHYSICS_OPS)

        # second pass: type-check against each template's names
        templates = tuple(self.template(r) for r in raw)
        genv = self.env({}, effects=True)
        if on_frame:
            self.check(on_frame[0], on_frame[1], genv, Type.VOID)
        for s, n in setup:
            self.check(s, n, genv, Type.VOID)

        me = next(t for t in templates if t.name == player)
        if me.script is None:
            root.child("templates", None).child(player, None).child("policy", None).fail(
                "the player's template needs a policy (the file's baseline)")
        policies = self.policies(root.get("policies", {}), me, raw[me.index]["policy_text"])
        return GameSpec(
            name=name, file=self.file, source=self.text, width=float(width), height=float(height),
            frames=frames, seeds=tuple(range(FIRST_SEED, FIRST_SEED + n_seeds)),
            templates=templates, player=player, level=level,
            setup=tuple(n for _, n in setup), on_frame=on_frame[1] if on_frame else None,
            search=search, policies=policies, uses_physics=uses_physics,
            summary=self.prose(root.get("summary", "")), rules=self.prose(root.get("rules", "")),
            heldout_base=heldout)

    def prose(self, f) -> str:
        if not isinstance(f.value, str):
            f.fail(f"expected text, got {type(f.value).__name__}")
        return f.value.strip()

    def arena(self, f) -> tuple[int, int]:
        items = f.list()
        if len(items) != 2:
            f.fail(f"expected [width, height], got {len(items)} item(s)")
        out = []
        for it in items:
            v = it.number(1)
            if v != int(v):
                it.fail(f"the arena is whole tiles: expected a whole number, got {v}")
            out.append(int(v))
        return out[0], out[1]

    def search(self, f) -> dict:
        f.mapping(SEARCH_KEYS)
        out = {k: f.get(k, DEFAULT_SEARCH[k]).integer(1) for k in SEARCH_KEYS}
        if "length" in f.value and "max_length" not in f.value:
            out["max_length"] = max(out["max_length"], out["length"])
        if out["min_length"] > out["max_length"]:
            f.child("min_length", out["min_length"]).fail(
                f"min_length {out['min_length']} is above max_length {out['max_length']}")
        return out

    # --- level rules ------------------------------------------------------------
    def level_rule(self, f) -> LevelRule:
        from beyond_grid.level import LevelRuleError, check_rule
        m = f.mapping()
        ops = [k for k in m if k in LEVEL_OPS]
        if len(ops) != 1:
            if not ops:
                f.mapping(LEVEL_OPS + ("do",))
                f.fail(f"a level rule is one of {', '.join(LEVEL_OPS)}")
            f.fail(f"one level rule per entry, got {', '.join(ops)}")
        op = ops[0]
        f.mapping((op, "do") if op == "for" else (op,))
        g = f.get(op)

        def pair(p) -> tuple[str, str]:
            items = p.list()
            if len(items) != 2:
                p.fail(f"expected [pattern, replacement], got {len(items)} item(s)")
            a, b = items[0].str(), items[1].str()
            try:
                check_rule(a, b)
            except LevelRuleError as exc:
                p.fail(str(exc))
            return a, b

        if op == "apply":
            return LevelRule("apply", (pair(g),))
        if op == "markov":
            rules = g.list(1)
            return LevelRule("markov", tuple(pair(r) for r in rules))
        if op == "par":
            a, b = pair(g)
            if len(a) != 1 or len(b) != 1:
                g.fail(f"par rewrites one tile code into another, got '{a}' -> '{b}'")
            return LevelRule("par", ((a, b),))
        count = g.integer(0)
        body = f.get("do")
        steps = body.list(1) if isinstance(body.value, list) else [body]
        return LevelRule("for", count=count, body=tuple(self.level_rule(s) for s in steps))

    # --- templates ----------------------------------------------------------------
    def shape(self, f) -> Shape:
        if f.value is None:
            return Shape("cuboid", (1.0, 1.0, 1.0))
        items = f.list(1)
        kind = items[0].choice(SHAPES, "shape")
        n = SHAPE_SIZES[kind]
        if len(items) - 1 != n:
            f.fail(f"{kind} takes {n} size(s) (diameters{', height' if n == 2 else ''}), got {len(items) - 1}")
        return Shape(kind, tuple(it.number(0, strict_lo=True) for it in items[1:]))

    def template_raw(self, index: int, name: str, f, is_player: bool) -> dict:
        f.mapping(TEMPLATE_KEYS)
        color = f.get("color", "ffffff")
        if not (isinstance(color.value, str) and len(color.value.lstrip("#")) == 6
                and all(c in "0123456789abcdefABCDEF" for c in color.value.lstrip("#"))):
            color.fail("expected a colour as six hex digits in quotes, such as \"ff6c24\"")
        functions = []
        ff = f.get("functions", [])
        names = self._construct_names()
        for it in ff.list():
            fn = it.str()
            if fn not in names:
                it.fail(f"unknown function '{fn}'")
            if fn in self._effect_names():
                it.fail(f"'{fn}' has an effect; the search adds only constructs without one")
            if fn in functions:
                it.fail(f"'{fn}' is listed twice")
            functions.append(fn)

        sensors, lets = [], []
        seen: set[str] = set()
        sf = f.get("sensors", {})
        for sname, s in sf.items():
            self.var_name(s, sname, seen)
            if isinstance(s.value, dict):
                s.mapping(SENSOR_KEYS)
                expr = s.get("expr")
                flags = (s.get("required", False).bool(), s.get("visual", False).bool())
                declared = s.get("type", None)
                dtype = None
                if declared.value is not None:
                    dtype = parse_type(str(declared.value))
                    if dtype is None:
                        declared.fail(f"unknown type '{declared.value}'")
            else:
                expr, flags, dtype = s, (False, False), None
            sensors.append((sname, expr, self.parse(expr), flags, dtype))
        lf = f.get("let", {})
        for vname, v in lf.items():
            self.var_name(v, vname, seen)
            lets.append((vname, v, self.parse(v)))

        progs = {}
        for key in ("policy", "on_collision", "on_use", "on_frame"):
            pf = f.get(key, None)
            if pf.value is not None:
                progs[key] = (pf, self.parse(pf))
        patterns = [(p, self.parse(p)) for p in f.get("patterns", []).list()]
        programs = [(e, n) for _, e, n, _, _ in sensors] + [(e, n) for _, e, n in lets]
        programs += list(progs.values())
        return dict(index=index, name=name, f=f, is_player=is_player,
                    shape=self.shape(f.get("shape", None)),
                    speed=f.get("speed", 1.0).number(0, strict_lo=True),
                    color=color.value.lstrip("#").lower(),
                    passable=f.get("passable", False).bool(),
                    blocks_vision=f.get("blocks_vision", False).bool(),
                    hp=f.get("hp", 1.0).number(0, strict_lo=True),
                    functions=tuple(functions), sensors=sensors, lets=lets, progs=progs,
                    patterns=patterns, programs=programs,
                    policy_text=progs["policy"][0].value.strip() if "policy" in progs else None)

    def var_name(self, f, name: str, seen: set):
        if not name.isidentifier():
            f.fail(f"'{name}' is not a valid name (letters, digits and _, not starting with a digit)")
        if name in seen:
            f.fail(f"'{name}' is already a sensor or let of this template")
        if name in self.template_names:
            f.fail(f"'{name}' is a template's name; a sensor or let needs another")
        if name in self._construct_names():
            f.fail(f"'{name}' is a construct of the language; a sensor or let needs another name")
        seen.add(name)

    @staticmethod
    def _effect_names() -> frozenset:
        """Constructs whose every row has an effect."""
        rows: dict[str, list] = {}
        for r in RULES:
            rows.setdefault(r.name, []).append(r)
        return frozenset(n for n, rs in rows.items() if all(r.effect for r in rs))

    @staticmethod
    def _construct_names() -> frozenset:
        return frozenset(r.name for r in RULES)

    def template(self, r: dict) -> TemplateSpec:
        names: dict[str, tuple[int, Type]] = {}
        sensors, lets = [], []
        for slot, (sname, expr, node, (required, visual), dtype) in enumerate(r["sensors"]):
            t = self.check(expr, node, self.env(names, effects=False), None)
            if t not in SENSOR_TYPES:
                expr.fail(f"sensor '{sname}' is of type {t}; a sensor holds a value "
                          f"({', '.join(str(x) for x in SENSOR_TYPES)})")
            if dtype is not None and t != dtype:
                expr.fail(f"sensor '{sname}' is declared {dtype} but its expression is {t}")
            names[sname] = (slot, t)
            sensors.append(SensorSpec(sname, node, t, slot, required, visual))
        for k, (vname, expr, node) in enumerate(r["lets"]):
            slot = len(sensors) + k
            t = self.check(expr, node, self.env(names, effects=False), None)
            if t not in SENSOR_TYPES:
                expr.fail(f"let '{vname}' is of type {t}; a let holds a value "
                          f"({', '.join(str(x) for x in SENSOR_TYPES)})")
            names[vname] = (slot, t)
            lets.append(VarSpec(vname, node, t, slot))

        progs = r["progs"]
        nodes = {}
        for key, (pf, node) in progs.items():
            if key == "policy":
                env = self.env(names, effects=not r["is_player"])
                self.check(pf, node, env, Type.ACTION)
            elif key == "on_collision":
                self.check(pf, node, self.env(names, (Type.OBJECT,), effects=True), Type.VOID)
            else:
                self.check(pf, node, self.env(names, effects=True), Type.VOID)
            nodes[key] = node
        penv = self.env(names, (Type.VECTOR,), effects=False)
        for pf, node in r["patterns"]:
            self.check(pf, node, penv, None)
        self.names_of[r["name"]] = names
        return TemplateSpec(
            name=r["name"], index=r["index"], shape=r["shape"], speed=r["speed"], color=r["color"],
            passable=r["passable"], blocks_vision=r["blocks_vision"], hp=r["hp"],
            sensors=tuple(sensors), lets=tuple(lets), script=nodes.get("policy"),
            on_collision=nodes.get("on_collision"), on_use=nodes.get("on_use"),
            on_frame=nodes.get("on_frame"), functions=r["functions"],
            patterns=tuple(n for _, n in r["patterns"]), template_names=self.template_names,
            tiles=self.tiles)

    # --- policies -----------------------------------------------------------------
    def policies(self, f, me: TemplateSpec, original: str) -> dict:
        f.mapping(POLICY_KEYS)
        env = self.env(self.names_of[me.name], effects=False)
        out: dict[str, Any] = {"original": original}
        for key in ("reference", "trivial"):
            pf = f.get(key, original if key == "reference" else TRIVIAL)
            self.check(pf, self.parse(pf), env, Type.ACTION)
            out[key] = pf.value.strip()
        alts = []
        for af in f.get("original_alternatives", []).list():
            self.parse(af)           # verbatim: parsed, not type-checked (some name things the original dropped)
            alts.append(af.value.strip())
        out["original_alternatives"] = alts
        return out
