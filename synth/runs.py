"""An output folder for a search run, and the run to its end: the plumbing
every kind of search shares (a plain search, a sketch, an auto sketch), so
the command line and other callers only choose a search and print.

    state = checkpoint_to_resume(out, resume=False, overwrite=False)   # before anything is written
    recorder = open_recorder(out, resumed=state is not None)
    result = run_to_end(Search(spec, cfg, recorder, factory, checkpoint=recorder.checkpoint, resume=state))

Every failure to start or go on is a RunError: one line, naming the folder or
the option.
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from synth.record import Recorder

# the search's modules are imported when a run starts: the command line
# imports this module for RunError alone, and starts in ~0.1 s


class RunError(ValueError):
    """A run that cannot start or go on (one line)."""


def checkpoint_to_resume(out: str, *, resume: bool = False, overwrite: bool = False,
                         resumable: bool = True) -> dict | None:
    """The checkpoint to go on from (None for a new run), checked before
    anything is written. A new run refuses a folder holding an earlier run's
    checkpoint (its state.json) unless `overwrite`; `resume` reads it."""
    state_file = os.path.join(out, "state.json")
    if resume and overwrite:
        raise RunError("--resume goes on from --out's state.json and --overwrite replaces it: give one")
    if resume and not resumable:
        raise RunError("this search keeps no checkpoint: --resume is not supported")
    if not resume and not overwrite and os.path.exists(state_file):
        how = "--resume goes on from it, " if resumable else ""
        raise RunError(f"--out {out} holds an earlier search (its state.json): "
                       f"{how}--overwrite starts afresh in its place")
    if not resume:
        return None
    from synth.search import ResumeError, load_state
    try:
        return load_state(state_file)
    except ResumeError as exc:
        raise RunError(str(exc)) from None


def open_recorder(out: str, *, resumed: bool = False, resumable: bool = True, quiet: bool = False) -> Recorder:
    """The recorder writing `out` (appending to a resumed run's history). A
    run that keeps no checkpoint (`resumable=False`) removes a stale one,
    which would not match its history."""
    from synth.record import Recorder
    try:
        stale = os.path.join(out, "state.json")
        if not resumable and os.path.exists(stale):
            os.remove(stale)
        return Recorder(out, quiet=quiet, append=resumed)
    except OSError as exc:
        raise RunError(f"--out {out}: cannot write: {exc.strerror or exc}") from None


def run_to_end(run):
    """`run.run()`; a worker pool that cannot go on is a RunError."""
    from synth.pool import PoolError
    try:
        return run.run()
    except PoolError as exc:
        raise RunError(str(exc)) from None


__all__ = ["RunError", "checkpoint_to_resume", "open_recorder", "run_to_end"]
