"""`beyond-grid agent`: an LLM agent on a game through an OpenAI-compatible
endpoint (chat completions with tool calling; docs/agent.md section 4).

Mode `sketching` (alias `sketch`; the paper's agentic sketching, section 5.2) gives the model
check, evaluate, sketch and describe; mode `coding` (the coding-agent
baseline, section 6) check and evaluate only. Every tool runs through
`agent_tools.tool.Tool` on the runner's game and seeds. The loop sends the
conversation, runs the reply's tool calls and returns their results, until
the model answers without a tool call, the wall-clock budget is spent or
`max_turns` replies have come. Every call is logged to OUT/log.jsonl;
policy tests are counted as the original does (an evaluate +1, a sketch +
the candidates it tested); the best policy by minimum score is kept in
OUT/best.dsl and OUT/summary.json.
"""
from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Any

from agent_tools.session import MODE_TOOLS as _SESSION_TOOLS
from agent_tools.session import MODES, SessionError, canonical_mode, summarize
from agent_tools.tool import RpcError, Tool, _clean

MODE_TOOLS = {**_SESSION_TOOLS, "sketch": _SESSION_TOOLS["sketching"]}   # sketch: sketching's alias

RESULT_CHARS = 20000       # a tool result longer than this is cut before it goes back to the model


class AgentError(Exception):
    """A problem reported in one line (exit status 2)."""


def _fn(name: str, description: str, props: dict, required: list[str]) -> dict:
    return {"type": "function", "function": {
        "name": name, "description": description,
        "parameters": {"type": "object", "properties": props, "required": required,
                       "additionalProperties": False}}}


POLICY = {"type": "string", "description": "a complete policy: one DSL expression of type action"}
TOOLS = {
    "check": _fn("check", "Type-check a policy: {ok, size, text}.", {"policy": POLICY}, ["policy"]),
    "evaluate": _fn("evaluate", "Score a policy on every seed: {seeds, scores, min, mean, size, text, trace}. "
                                "The objective is `min`.", {"policy": POLICY}, ["policy"]),
    "sketch": _fn("sketch", "Symbolic search: fill the sketch's HOLE with every fragment up to max_size nodes; "
                            "the best completed policy per fragment size.",
                  {"sketch": {"type": "string", "description": "a policy with a hole: HOLE, or HOLE:type"},
                   "max_size": {"type": "integer", "description": "largest fragment size (default 10)"},
                   "antipatterns": {"type": "array", "items": {"type": "string"},
                                    "description": "fragments (DSL, may use #0) the search must not contain"},
                   "minutes": {"type": "number", "description": "time limit for this search"}},
                  ["sketch"]),
    "describe": _fn("describe", "The game's description as JSON.", {}, []),
}


@dataclass
class Best:
    policy: str | None = None
    score: float | None = None
    size: int | None = None
    scores: list | dict | None = None
    found_at: float | None = None
    via: str | None = None
    tests: int | None = None


@dataclass
class AgentRun:
    """One agent run on one game. `client` is an `openai.OpenAI` (or anything
    with `.chat.completions.create`)."""
    game: str
    mode: str
    model: str
    client: Any
    out: str
    minutes: float = 20.0
    max_turns: int = 200
    seeds: int | None = None
    request_timeout: float = 600.0
    quiet: bool = False
    tool: Tool = field(default_factory=Tool)

    def __post_init__(self):
        try:
            self.mode = canonical_mode(self.mode)
        except SessionError as exc:
            raise AgentError(str(exc)) from None
        if not self.minutes > 0:
            raise AgentError(f"--minutes must be positive, got {self.minutes:g}")
        if self.max_turns < 1:
            raise AgentError(f"--max-turns must be at least 1, got {self.max_turns}")
        try:
            g = self.tool.game(self.game)
        except (RpcError, ValueError, KeyError) as exc:
            raise AgentError(getattr(exc, "message", None) or " ".join(str(exc).split())) from None
        self.spec = g.spec
        try:
            self.seed_list = self.spec.first_seeds(self.seeds)
        except ValueError as exc:
            raise AgentError(f"--seeds {exc}") from None
        self.calls = 0
        self.tests = 0
        self.turns = 0
        self.best = Best()
        self.start = 0.0

    # --- time ---------------------------------------------------------------------------
    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def left(self) -> float:
        return self.minutes * 60.0 - self.elapsed()

    # --- output -------------------------------------------------------------------------
    def log(self, rec: dict) -> None:
        rec = {"t": round(self.elapsed(), 3), "time": time.strftime("%H:%M:%S"), **rec}
        self._log.write(json.dumps(_clean(rec)) + "\n")
        self._log.flush()

    def say(self, msg: str) -> None:
        if not self.quiet:
            print(msg, file=sys.stderr, flush=True)

    def offer(self, policy: str, score, size, scores, via: str) -> None:
        if score is None:
            return
        if self.best.score is None or score > self.best.score:
            self.best = Best(policy, score, size, scores, round(self.elapsed(), 3), via, self.tests)
            with open(os.path.join(self.out, "best.dsl"), "w", encoding="utf-8") as fh:
                fh.write(policy + "\n")
            self.say(f"[{self.elapsed():6.0f}s] best {score:g} (size {size}, {via}): {policy}")

    # --- tools --------------------------------------------------------------------------
    def execute(self, name: str, raw_args: str) -> str:
        """One tool call from the model -> the text that goes back to it."""
        self.calls += 1
        err: str | None
        try:
            args = json.loads(raw_args or "{}")
        except ValueError as exc:
            args = None
            err = f"arguments are not JSON: {exc}"
        else:
            err = None if isinstance(args, dict) else "arguments must be a JSON object"
        if err is None and name not in MODE_TOOLS[self.mode]:
            err = f"unknown tool '{name}' (tools: {', '.join(MODE_TOOLS[self.mode])})"
        if err is None and self.left() <= 0:
            err = f"Time ({self.minutes:g} minutes) is up; nothing was run"
        result = None
        if err is None:
            params = dict(args)
            params["game"] = self.game
            if name in ("evaluate", "sketch"):
                params["seeds"] = self.seed_list if name == "evaluate" else len(self.seed_list)
            if name == "sketch":
                cap = max(self.left() / 60.0, 1e-3)
                m = params.get("minutes")
                if isinstance(m, (int, float)) and not isinstance(m, bool) and m > 0:
                    params["minutes"] = min(float(m), cap)
                else:
                    params["minutes"] = cap
            try:
                result = _clean(self.tool.call(name, params))
            except RpcError as exc:
                err = exc.message
            except Exception as exc:      # never a traceback to the model
                err = f"internal error: {type(exc).__name__}: {' '.join(str(exc).split())[:300]}"
        if result is not None:
            if name == "evaluate":
                self.tests += 1
                self.offer(result["text"], result["min"], result["size"], result["scores"], "evaluate")
            elif name == "sketch":
                self.tests += int(result.get("tested") or 0)
                for row in result.get("best") or ():
                    self.offer(row["policy"], row["score"], row["policy_size"], row["scores"], "sketch")
        self.log({"kind": "call", "turn": self.turns, "method": name, "args": args if args is not None else raw_args,
                  "ok": err is None, "result": summarize(name, result) if result is not None else None,
                  "error": err, "tests": self.tests})
        if err is not None:
            return json.dumps({"error": err})
        text = json.dumps(result)
        if len(text) > RESULT_CHARS:
            text = text[:RESULT_CHARS] + " ... (cut)"
        return text

    # --- the loop -----------------------------------------------------------------------
    def _create(self, messages, first: bool):
        timeout = max(1.0, min(self.request_timeout, self.left() + 1.0))
        client = self.client
        if first and hasattr(client, "with_options"):
            client = client.with_options(max_retries=0)
        return client.chat.completions.create(
            model=self.model, messages=messages, tools=[TOOLS[n] for n in MODE_TOOLS[self.mode]],
            timeout=timeout)

    def run(self) -> dict:
        import openai

        from agent_tools.prompts import system_prompt
        try:
            os.makedirs(self.out, exist_ok=True)
            self._log = open(os.path.join(self.out, "log.jsonl"), "w", encoding="utf-8")  # noqa: SIM115 (open for the run)
        except OSError as exc:
            raise AgentError(f"--out {self.out}: cannot write: {exc.strerror or exc}") from None
        self.start = time.monotonic()
        prompt = system_prompt(self.spec, self.mode, self.seed_list, self.minutes, self.max_turns)
        messages: list[dict] = [
            {"role": "system", "content": prompt},
            {"role": "user", "content": f"Find the best policy for {self.spec.name}. Use the tools."}]
        base = str(getattr(self.client, "base_url", "?")).rstrip("/")
        self.log({"kind": "start", "game": self.spec.name, "mode": self.mode, "model": self.model, "base_url": base,
                  "minutes": self.minutes, "max_turns": self.max_turns, "seeds": self.seed_list,
                  "tools": list(MODE_TOOLS[self.mode]), "prompt_chars": len(prompt)})
        stopped = "max turns"
        try:
            while self.turns < self.max_turns:
                if self.left() <= 0:
                    stopped = "time"
                    break
                try:
                    resp = self._create(messages, first=self.turns == 0)
                except openai.APIConnectionError as exc:
                    if self.turns == 0:
                        raise AgentError(f"no model endpoint at {base} ({_cause(exc)})") from None
                    stopped = f"endpoint error: {_cause(exc)}"
                    break
                except openai.APIStatusError as exc:
                    msg = " ".join(str(exc).split())[:300]
                    if self.turns == 0:
                        raise AgentError(f"model endpoint {base} answered {exc.status_code}: {msg}") from None
                    stopped = f"endpoint error: {exc.status_code}: {msg}"
                    break
                except openai.APIError as exc:
                    msg = " ".join(str(exc).split())[:300]
                    if self.turns == 0:
                        raise AgentError(f"model endpoint {base}: {msg}") from None
                    stopped = f"endpoint error: {msg}"
                    break
                self.turns += 1
                if not getattr(resp, "choices", None):
                    stopped = "empty reply"
                    break
                msg = resp.choices[0].message
                calls = list(msg.tool_calls or ())
                self.log({"kind": "reply", "turn": self.turns, "content": msg.content,
                          "tool_calls": len(calls)})
                entry: dict = {"role": "assistant", "content": msg.content}
                if calls:
                    entry["tool_calls"] = [{"id": c.id, "type": "function",
                                            "function": {"name": c.function.name,
                                                         "arguments": c.function.arguments}} for c in calls]
                messages.append(entry)
                if not calls:
                    stopped = "model stopped"
                    break
                for c in calls:
                    messages.append({"role": "tool", "tool_call_id": c.id,
                                     "content": self.execute(c.function.name, c.function.arguments)})
            else:
                stopped = "max turns"
            if stopped == "max turns" and self.left() <= 0:
                stopped = "time"
        except KeyboardInterrupt:
            stopped = "interrupted"
        except AgentError:
            self._log.close()
            raise
        summary = self.summary(stopped)
        self.log({"kind": "end", **{k: summary[k] for k in ("stopped", "tool_calls", "tests", "turns", "score")}})
        self._log.close()
        with open(os.path.join(self.out, "summary.json"), "w", encoding="utf-8") as fh:
            json.dump(_clean(summary), fh, indent=1)
            fh.write("\n")
        return summary

    def summary(self, stopped: str) -> dict:
        b = self.best
        return {"game": self.spec.name, "mode": self.mode, "model": self.model, "seeds": self.seed_list,
                "minutes": self.minutes, "max_turns": self.max_turns, "stopped": stopped,
                "elapsed": round(self.elapsed(), 3), "turns": self.turns, "tool_calls": self.calls,
                "tests": self.tests, "best": b.policy, "score": b.score, "size": b.size, "scores": b.scores,
                "found_at": b.found_at, "found_via": b.via, "tests_at_best": b.tests}


def _cause(exc: BaseException) -> str:
    """The innermost cause's one-line message."""
    seen: BaseException = exc
    for _ in range(20):
        nxt = seen.__cause__ or seen.__context__
        if nxt is None:
            break
        seen = nxt
    text = " ".join(str(seen).split()) or type(seen).__name__
    return text[:200]


def run_agent(args) -> int:
    """`beyond-grid agent` from parsed arguments."""
    import openai
    key = args.api_key or os.environ.get("OPENAI_API_KEY") or "none"
    client = openai.OpenAI(base_url=args.base_url, api_key=key, max_retries=2)
    out = args.out or f"out/agent/{args.game.lower()}-{canonical_mode(args.mode)}"
    run = AgentRun(game=args.game, mode=args.mode, model=args.model, client=client, out=out,
                   minutes=args.minutes, max_turns=args.max_turns, seeds=args.seeds,
                   request_timeout=args.request_timeout, quiet=args.quiet)
    s = run.run()
    print(f"{s['game']} ({s['mode']}, {s['model']}): stopped ({s['stopped']}) after {s['elapsed']:.1f}s; "
          f"{s['turns']} replies, {s['tool_calls']} tool calls, {s['tests']} policy tests")
    if s["best"] is None:
        print("no policy was scored")
    else:
        print(f"best (size {s['size']}, min {s['score']:g} over {len(s['seeds'])} seeds): {s['best']}")
    print(f"wrote {out}/log.jsonl, {out}/summary.json" + (f", {out}/best.dsl" if s["best"] else ""))
    return 1 if s["stopped"].startswith("endpoint error") else 0


__all__ = ["MODES", "MODE_TOOLS", "TOOLS", "AgentError", "AgentRun", "run_agent", "summarize"]
