"""`beyond-grid tool`: newline-delimited JSON-RPC 2.0 on stdin/stdout (docs/agent.md).

One request a line; one response a line for each request with an id (a
notification, with no id, gets none). Methods: games, describe, check,
evaluate, sketch, render. Errors are JSON-RPC errors: -32700 parse error (id
null), -32600 invalid request, -32601 method not found, -32602 invalid params
(with the DSL's or the spec's one-line message), -32603 internal error (one
line). The server goes on after every bad request and never prints a
traceback. Anything the engine prints goes to stderr, never into the protocol.
"""
from __future__ import annotations

import json
import math
import os
import sys

PARSE_ERROR, INVALID_REQUEST, METHOD_NOT_FOUND, INVALID_PARAMS, INTERNAL_ERROR = (
    -32700, -32600, -32601, -32602, -32603)
GAME_CACHE = 4


class RpcError(Exception):
    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code
        self.message = message


def _params_error(msg: str) -> RpcError:
    return RpcError(INVALID_PARAMS, msg)


def _clean(x):
    """JSON without NaN or infinities (written as null)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


class Params:
    def __init__(self, method: str, params, allowed: tuple[str, ...]):
        if params is None:
            params = {}
        if not isinstance(params, dict):
            raise _params_error(f"{method}: params must be an object, as {{\"game\": \"Chase\"}}")
        unknown = sorted(set(params) - set(allowed))
        if unknown:
            raise _params_error(f"{method}: unknown param '{unknown[0]}' (known: {', '.join(allowed) or 'none'})")
        self.method, self.p = method, params

    def get(self, name: str, kind, required: bool = True, default=None):
        if name not in self.p or self.p[name] is None:
            if required:
                raise _params_error(f"{self.method}: missing param '{name}'")
            return default
        v = self.p[name]
        ok = isinstance(v, kind) and not (isinstance(v, bool) and kind is not bool)
        if not ok:
            what = {str: "a string", int: "an integer", (int, float): "a number"}.get(kind, str(kind))
            raise _params_error(f"{self.method}: '{name}' must be {what}, got {json.dumps(v)[:60]}")
        return v


class Tool:
    """The methods, on a cache of built games."""

    def __init__(self, engine: str | None = None):
        """`engine`: the engine every game is built by (beyond_grid.engines;
        default the seam's, native)."""
        from beyond_grid.engines import DEFAULT_ENGINE, check_engine
        self.engine = check_engine(engine or DEFAULT_ENGINE)
        self._games: dict = {}

    # --- helpers ------------------------------------------------------------------------
    def game(self, name: str):
        key = name.lower()
        g = self._games.get(key)
        if g is None:
            from beyond_grid.engines import load_game
            g = load_game(name, engine=self.engine)
            if len(self._games) >= GAME_CACHE:
                self._games.pop(next(iter(self._games)))
            self._games[key] = g
        return g

    def policy(self, game, text: str):
        named = game.spec.named_policy(text)      # SpecError: a params error (call)
        return game.compile(text if named is None else named, origin="policy")

    @staticmethod
    def seeds(game, p: Params) -> list[int]:
        v = p.p.get("seeds")
        if v is None or (isinstance(v, int) and not isinstance(v, bool)):
            try:
                return game.spec.first_seeds(v)
            except ValueError as exc:
                hint = " (a list names any others)" if v and v > 1 else ""
                raise _params_error(f"{p.method}: 'seeds' {exc}{hint}") from None
        if isinstance(v, list) and v and all(isinstance(s, int) and not isinstance(s, bool) for s in v):
            from beyond_grid.spec import repeated_seed
            twice = repeated_seed(v)
            if twice is not None:
                raise _params_error(f"{p.method}: 'seeds': seed {twice} is given more than once")
            return list(v)
        raise _params_error(f"{p.method}: 'seeds' must be a count (the first N evaluation seeds) "
                            f"or a non-empty list of integers")

    # --- methods ------------------------------------------------------------------------
    def m_games(self, params):
        Params("games", params, ())
        from beyond_grid.registry import game_files, load_game_spec
        return {"games": [{"name": n, "summary": load_game_spec(str(path)).summary}
                          for n, path in game_files().items()]}

    def m_describe(self, params):
        p = Params("describe", params, ("game",))
        from beyond_grid.describe import describe_json
        return describe_json(self.game(p.get("game", str)).spec)

    def m_check(self, params):
        p = Params("check", params, ("game", "policy"))
        game = self.game(p.get("game", str))
        pol = self.policy(game, p.get("policy", str))
        return {"ok": True, "size": pol.node.size, "text": pol.text}

    def m_evaluate(self, params):
        p = Params("evaluate", params, ("game", "policy", "seeds"))
        game = self.game(p.get("game", str))
        pol = self.policy(game, p.get("policy", str))
        seeds = self.seeds(game, p)
        events: dict[str, int] = {}

        def count(rec):
            for ev in rec.get("events") or ():
                t = ev.get("type", "?")
                events[t] = events.get(t, 0) + 1
        scores, ends = [], []
        for s in seeds:
            ep = game.episode(s, pol, trace=count)
            scores.append(float(ep.run()))
            ends.append((ep.frame, "frame limit" if ep.frame >= ep.frames_limit else "no player left"))
        w = min(range(len(seeds)), key=lambda i: (scores[i], i))
        return {"seeds": seeds, "scores": scores, "min": min(scores), "mean": sum(scores) / len(scores),
                "size": pol.node.size, "text": pol.text,
                "trace": {"events": dict(sorted(events.items())),
                          "worst": {"seed": seeds[w], "score": scores[w], "frame": ends[w][0],
                                    "reason": ends[w][1]}}}

    def m_sketch(self, params):
        p = Params("sketch", params, ("game", "sketch", "max_size", "antipatterns", "seeds", "minutes"))
        from beyond_grid.engines import engine_factory
        from synth.search import SearchConfig, check_seed_count
        from synth.sketch import sketch_search
        game = self.game(p.get("game", str))
        text = p.get("sketch", str)
        max_size = p.get("max_size", int, required=False)
        anti = p.p.get("antipatterns") or []
        if not isinstance(anti, list) or not all(isinstance(a, str) for a in anti):
            raise _params_error("sketch: 'antipatterns' must be a list of DSL strings")
        seeds = p.get("seeds", int, required=False)
        minutes = p.get("minutes", (int, float), required=False)
        cfg = SearchConfig(minutes=None if minutes is None else float(minutes), max_size=max_size,
                           workers=0, seeds=seeds)
        try:
            cfg.check()
            check_seed_count(game.spec, seeds)
        except ValueError as exc:
            raise _params_error(f"sketch: {exc}".replace("--max-size", "max_size")
                                .replace("--minutes", "minutes").replace("--seeds", "'seeds'")) from None
        res = sketch_search(game.spec, text, cfg, tuple(anti), None, engine_factory(self.engine)).run()
        return {"sketch": res.sketch, "hole": res.hole, "binder": res.binder, "max_size": res.max_size,
                "best": [{"size": r["size"], "fragment": r["fragment"], "fragment_size": r["fragment_size"],
                          "policy": r["policy"], "policy_size": r["policy_size"], "score": r["score"],
                          "scores": r["scores"]} for r in res.by_size],
                "tested": res.tested, "stopped": res.stopped, "elapsed": res.elapsed}

    def m_render(self, params):
        p = Params("render", params, ("game", "policy", "seed", "path", "every", "frame"))
        from beyond_grid.render import check_output, record
        game = self.game(p.get("game", str))
        pol = self.policy(game, p.get("policy", str))
        seed = p.get("seed", int, required=False, default=game.spec.seeds[0])
        path = p.get("path", str)
        try:
            check_output(path)
        except ValueError as exc:
            raise _params_error(f"render: path {exc}") from None
        parent = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(parent):
            raise _params_error(f"render: {path}: no directory {parent}")
        every = p.get("every", int, required=False, default=3)
        frame = p.get("frame", int, required=False)
        if every < 1:
            raise _params_error(f"render: every must be at least 1, got {every}")
        if frame is not None and frame < 1:
            raise _params_error(f"render: frame must be at least 1, got {frame}")
        try:
            info = record(game, pol, seed, path, every=every, frame=frame)
        except OSError as exc:
            raise _params_error(f"render: {path}: cannot write: {exc.strerror or exc}") from None
        return info

    # --- dispatch -----------------------------------------------------------------------
    def call(self, method: str, params):
        fn = getattr(self, "m_" + method, None) if method.isidentifier() else None
        if fn is None:
            raise RpcError(METHOD_NOT_FOUND, f"method not found: '{method}' (methods: games, describe, "
                                             f"check, evaluate, sketch, render)")
        from beyond_grid.specio import SpecError
        from dsl import DslError
        from synth.sketch import SketchError
        try:
            return fn(params)
        except RpcError:
            raise
        except DslError as err:
            raise _params_error(err.one_line()) from None
        except (SpecError, SketchError, ValueError, KeyError) as err:
            raise _params_error(" ".join(str(err).split()) or type(err).__name__) from None
        except RecursionError:
            raise _params_error("the input nests too deeply") from None

    def handle(self, msg):
        """One decoded request -> a response dict, or None for a notification."""
        if not isinstance(msg, dict):
            return _error(None, INVALID_REQUEST, "invalid request: expected a JSON object")
        has_id = "id" in msg
        rid = msg.get("id")
        if has_id and not (rid is None or isinstance(rid, str)
                           or (isinstance(rid, (int, float)) and not isinstance(rid, bool))):
            return _error(None, INVALID_REQUEST, "invalid request: 'id' must be a string, a number or null")
        if msg.get("jsonrpc") != "2.0":
            return _error(rid, INVALID_REQUEST, "invalid request: 'jsonrpc' must be \"2.0\"")
        method = msg.get("method")
        if not isinstance(method, str):
            return _error(rid, INVALID_REQUEST, "invalid request: 'method' must be a string")
        if "params" in msg and not isinstance(msg["params"], (dict, list)):
            return _error(rid, INVALID_REQUEST, "invalid request: 'params' must be an object or an array")
        try:
            result = self.call(method, msg.get("params"))
            out = {"jsonrpc": "2.0", "result": _clean(result), "id": rid}
        except RpcError as err:
            out = _error(rid, err.code, err.message)
        except KeyboardInterrupt:
            raise
        except BaseException as err:          # never a traceback
            line = " ".join(str(err).split())[:500]
            out = _error(rid, INTERNAL_ERROR, f"internal error: {type(err).__name__}: {line}")
        return out if has_id else None

    def handle_line(self, line: str) -> str | None:
        """One line of input -> one line of output (no newline), or None."""
        if not line.strip():
            return None
        try:
            msg = json.loads(line)
        except (ValueError, RecursionError) as exc:
            return json.dumps(_error(None, PARSE_ERROR, f"parse error: {str(exc).splitlines()[0][:200]}"))
        if isinstance(msg, list):
            if not msg:
                return json.dumps(_error(None, INVALID_REQUEST, "invalid request: an empty batch"))
            outs = [o for o in (self.handle(m) for m in msg) if o is not None]
            return json.dumps(outs) if outs else None
        out = self.handle(msg)
        return None if out is None else json.dumps(out)


def _error(rid, code: int, message: str) -> dict:
    return {"jsonrpc": "2.0", "error": {"code": code, "message": message}, "id": rid}


def serve(stdin=None, stdout=None, tool: Tool | None = None) -> int:
    """Answer requests from `stdin` (default: the process's) until it ends.
    With the process's stdout, file descriptor 1 is pointed at stderr while
    serving, so that nothing but responses reaches the protocol. `tool`: a
    Tool (default a new one), e.g. a session's (agent_tools.session.SessionTool)."""
    if stdin is None:
        stdin = sys.stdin
    if stdout is None:
        sys.stdout.flush()
        fd = os.dup(1)
        os.dup2(2, 1)
        stdout = os.fdopen(fd, "w", encoding="utf-8", buffering=1)
        sys.stdout = sys.stderr
    tool = tool or Tool()
    try:
        for line in stdin:
            out = tool.handle_line(line)
            if out is not None:
                stdout.write(out + "\n")
                stdout.flush()
    except KeyboardInterrupt:
        return 130
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m agent_tools.tool [--session DIR]`: `beyond-grid tool`, or a session's tools
    (agent_tools.session: game, seeds and budget fixed, every call logged and counted)."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m agent_tools.tool", description="The JSON-RPC 2.0 tool on stdio.")
    ap.add_argument("--session", default=None, metavar="DIR", help="serve this session's tools")
    args = ap.parse_args(argv)
    if args.session is None:
        return serve()
    from agent_tools.session import SessionError, SessionTool
    try:
        tool = SessionTool(args.session)
    except SessionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return serve(tool=tool)


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["INTERNAL_ERROR", "INVALID_PARAMS", "INVALID_REQUEST", "METHOD_NOT_FOUND", "PARSE_ERROR",
           "RpcError", "Tool", "main", "serve"]
