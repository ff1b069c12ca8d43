"""A tool session: one agent's budgeted, logged access to the tool on one game
(the original's `log.lisp` and `disc-<game>.lisp`; docs/agent.md section 6).

A session is a folder:

    session.json       what the session is (game, mode, tools, seeds, minutes,
                       its start as a Unix time) and where it stands (policy
                       tests so far, the best policy), rewritten atomically
                       after every call
    log.jsonl          every call, refused ones too: time, seconds since the
                       start, method, params, ok, error, a short result, the
                       cumulative policy tests, the server's pid
    discoveries.jsonl  every new best (by minimum score over the seeds): the
                       policy tests up to it, score, size, per-seed scores,
                       the policy, the method that found it

Policy tests are counted as the original counts them: an evaluate +1, a
sketch search + the candidates it scored. The budget runs from the session's
start (written when it is created, so a server that is restarted does not
restart the clock); a call after it is refused ("Time (N minutes) is up;
nothing was run"). Several server processes may share a session: updates
are made under a file lock.
"""
from __future__ import annotations

import json
import os
import time
from contextlib import contextmanager
from pathlib import Path

from agent_tools.tool import RpcError, Tool, _clean, _params_error

MODES = ("sketching", "coding")
ALIASES = {"sketch": "sketching"}
MODE_TOOLS = {"sketching": ("check", "evaluate", "sketch", "describe"), "coding": ("check", "evaluate")}
SESSION_FILE, LOG_FILE, DISCOVERIES_FILE = "session.json", "log.jsonl", "discoveries.jsonl"
SERVERS_FILE = "servers.jsonl"   # one line per server process started on the session (pid, time)


class SessionError(ValueError):
    """A session folder that cannot be used (one line)."""


def canonical_mode(mode: str) -> str:
    """`sketching` or `coding` (`sketch` is an alias of `sketching`)."""
    m = ALIASES.get(mode, mode)
    if m not in MODES:
        raise SessionError(f"--mode must be sketching (or sketch) or coding, got {mode!r}")
    return m


def summarize(method: str, result: dict) -> dict:
    """A tool result, short, for the log."""
    if method == "check":
        return {"size": result.get("size"), "text": result.get("text")}
    if method == "evaluate":
        return {"min": result.get("min"), "mean": result.get("mean"), "size": result.get("size"),
                "text": result.get("text"), "scores": result.get("scores")}
    if method == "sketch":
        best = result.get("best") or []
        top = max(best, key=lambda r: (r["score"] is not None, r["score"] or 0)) if best else None
        return {"sketch": result.get("sketch"), "hole": result.get("hole"), "max_size": result.get("max_size"),
                "tested": result.get("tested"), "stopped": result.get("stopped"),
                "best": None if top is None else {"policy": top["policy"], "score": top["score"]}}
    if method == "describe":
        return {"name": result.get("name")}
    return {}


def _write_atomic(path: Path, data: dict):
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(_clean(data), fh, indent=1)
        fh.write("\n")
    os.replace(tmp, path)


class Session:
    """A session folder (see the module doc). `create` starts one; `open`
    reads one (a server given `--session DIR`)."""

    def __init__(self, folder: str | Path, info: dict, tool: Tool | None = None):
        self.dir = Path(folder)
        self.info = info
        self.tool = tool or Tool()

    # --- making and reading ------------------------------------------------------
    @classmethod
    def create(cls, folder: str | Path, game: str, mode: str, minutes: float, seeds: int | None = None,
               tool: Tool | None = None) -> Session:
        """A new session (an old one in the folder is replaced); its clock starts now."""
        mode = canonical_mode(mode)
        if not minutes > 0:
            raise SessionError(f"--minutes must be positive, got {minutes:g}")
        tool = tool or Tool()
        try:
            spec = tool.game(game).spec
        except RpcError as exc:
            raise SessionError(exc.message) from None
        except (ValueError, KeyError, OSError) as exc:
            raise SessionError(" ".join(str(exc).split())) from None
        try:
            chosen = spec.first_seeds(seeds)
        except ValueError as exc:
            raise SessionError(f"--seeds {exc}") from None
        folder = Path(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for name in (LOG_FILE, DISCOVERIES_FILE, SERVERS_FILE):
                (folder / name).write_text("", encoding="utf-8")
        except OSError as exc:
            raise SessionError(f"{folder}: cannot write: {exc.strerror or exc}") from None
        info = {"game": spec.name, "mode": mode, "tools": list(MODE_TOOLS[mode]), "minutes": minutes,
                "seeds": chosen, "started": time.time(),
                "started_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "calls": 0, "tests": 0, "best": None}
        _write_atomic(folder / SESSION_FILE, info)
        return cls(folder, info, tool)

    @classmethod
    def open(cls, folder: str | Path, tool: Tool | None = None) -> Session:
        path = Path(folder) / SESSION_FILE
        try:
            info = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise SessionError(f"{path}: no session here (the agent runner creates it)") from None
        except (OSError, ValueError) as exc:
            raise SessionError(f"{path}: unreadable session: {exc}") from None
        need = ("game", "mode", "minutes", "seeds", "started")
        if not isinstance(info, dict) or any(k not in info for k in need):
            raise SessionError(f"{path}: not a session file (needs {', '.join(need)})")
        info["mode"] = canonical_mode(info["mode"])
        return cls(folder, info, tool)

    def read(self) -> dict:
        """session.json as it stands now (other processes may have moved it on)."""
        try:
            return json.loads((self.dir / SESSION_FILE).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return dict(self.info)

    # --- time -----------------------------------------------------------------------
    @property
    def game(self) -> str:
        return self.info["game"]

    @property
    def mode(self) -> str:
        return self.info["mode"]

    @property
    def tools(self) -> tuple[str, ...]:
        return MODE_TOOLS[self.mode]

    def elapsed(self) -> float:
        return time.time() - float(self.info["started"])

    def left(self) -> float:
        return float(self.info["minutes"]) * 60.0 - self.elapsed()

    def register_server(self) -> None:
        """Note this process as one of the session's servers (the runner ends
        them at the budget: an agent may start its MCP server in a process
        group of its own)."""
        with self._locked(), open(self.dir / SERVERS_FILE, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"pid": os.getpid(), "t": round(self.elapsed(), 3)}) + "\n")

    def servers(self) -> list[int]:
        """The pids of the servers started on this session."""
        return [int(r["pid"]) for r in read_jsonl(self.dir / SERVERS_FILE) if isinstance(r.get("pid"), int)]

    # --- calls ----------------------------------------------------------------------
    @contextmanager
    def _locked(self):
        import fcntl
        with open(self.dir / ".lock", "a+") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def _params(self, method: str, params: dict) -> dict:
        params = {k: v for k, v in (params or {}).items() if v is not None}
        g = params.pop("game", None)
        if g is not None and (not isinstance(g, str) or g.lower() != self.game.lower()):
            raise _params_error(f"{method}: this session is on {self.game}; 'game' cannot be {json.dumps(g)}")
        params["game"] = self.game
        if method == "evaluate":
            if "seeds" in params:
                raise _params_error("evaluate: the session fixes the seeds (its objective); leave 'seeds' out")
            params["seeds"] = list(self.info["seeds"])
        if method == "sketch":
            if "seeds" in params:
                raise _params_error("sketch: the session fixes the seeds; leave 'seeds' out")
            params["seeds"] = len(self.info["seeds"])
            cap = max(self.left() / 60.0, 1e-3)
            m = params.get("minutes")
            if isinstance(m, (int, float)) and not isinstance(m, bool) and m > 0:
                params["minutes"] = min(float(m), cap)
            else:
                params["minutes"] = cap
        return params

    def call(self, method: str, params: dict | None = None) -> dict:
        """Run one of the session's tools (budget, seeds and game fixed by the
        session); log it, count its tests, record a new best. Raises RpcError
        (the message goes back to the agent) for a refused or bad call."""
        given = dict(params or {})
        err: str | None = None
        result = None
        if method not in self.tools:
            err = f"unknown tool '{method}' (this {self.mode} session's tools: {', '.join(self.tools)})"
        elif self.left() <= 0:
            err = f"Time ({float(self.info['minutes']):g} minutes) is up; nothing was run"
        code = -32602
        if err is None:
            try:
                result = _clean(self.tool.call(method, self._params(method, given)))
            except RpcError as exc:
                err, code = exc.message, exc.code
            except Exception as exc:   # never a traceback to the agent
                err = f"internal error: {type(exc).__name__}: {' '.join(str(exc).split())[:300]}"
                code = -32603
        self._record(method, given, result, err)
        if err is not None:
            raise RpcError(code, err)
        assert result is not None
        return result

    def _record(self, method: str, params: dict, result: dict | None, err: str | None):
        now = time.time()
        with self._locked():
            info = self.read()
            tests = int(info.get("tests") or 0)
            found = []
            if result is not None and method == "evaluate":
                tests += 1
                found.append((result["text"], result["min"], result["size"], result["scores"]))
            elif result is not None and method == "sketch":
                tests += int(result.get("tested") or 0)
                for row in result.get("best") or ():
                    found.append((row["policy"], row["score"], row["policy_size"], row["scores"]))
            best = info.get("best")
            new = []
            for policy, score, size, scores in found:
                if score is None:
                    continue
                if best is None or best.get("score") is None or score > best["score"]:
                    best = {"policy": policy, "score": score, "size": size, "scores": scores,
                            "tests": tests, "via": method, "t": round(now - float(info["started"]), 3)}
                    new.append(best)
            info["tests"] = tests
            info["calls"] = int(info.get("calls") or 0) + 1
            info["best"] = best
            rec = {"time": time.strftime("%H:%M:%S", time.localtime(now)),
                   "t": round(now - float(info["started"]), 3), "method": method, "params": params,
                   "ok": err is None, "error": err,
                   "result": None if result is None else summarize(method, result), "tests": tests,
                   "pid": os.getpid()}
            with open(self.dir / LOG_FILE, "a", encoding="utf-8") as fh:
                fh.write(json.dumps(_clean(rec)) + "\n")
            if new:
                with open(self.dir / DISCOVERIES_FILE, "a", encoding="utf-8") as fh:
                    for b in new:
                        fh.write(json.dumps(_clean(b)) + "\n")
            _write_atomic(self.dir / SESSION_FILE, info)
            self.info = info


class SessionTool(Tool):
    """A session as a `Tool` (for `agent_tools.tool.serve`: JSON-RPC on stdio,
    `python -m agent_tools.tool --session DIR`): every call goes through
    `Session.call`."""

    def __init__(self, folder: str | Path):
        super().__init__()
        self.session = Session.open(folder)

    def call(self, method: str, params):
        if params is not None and not isinstance(params, dict):
            raise _params_error(f"{method}: params must be an object")
        return self.session.call(method, params or {})


def read_jsonl(path: str | Path) -> list[dict]:
    """The JSON objects of a .jsonl file (a line cut short by a kill is skipped)."""
    out: list[dict] = []
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return out
    for line in text.splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if isinstance(rec, dict):
            out.append(rec)
    return out


__all__ = ["ALIASES", "DISCOVERIES_FILE", "LOG_FILE", "MODES", "MODE_TOOLS", "SERVERS_FILE", "SESSION_FILE", "Session",
           "SessionError", "SessionTool", "canonical_mode", "read_jsonl", "summarize"]
