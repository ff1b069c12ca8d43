"""synth.runs: the output folder's checkpoint rules, shared by every kind of search."""
import json

import pytest

from synth.runs import RunError, checkpoint_to_resume, open_recorder
from synth.search import STATE_VERSION


def test_a_new_run_refuses_an_earlier_checkpoint_unless_overwriting(tmp_path):
    out = tmp_path / "run"
    assert checkpoint_to_resume(str(out)) is None           # nothing there: a new run
    out.mkdir()
    (out / "state.json").write_text(json.dumps({"version": STATE_VERSION, "x": 1}))
    with pytest.raises(RunError, match=r"holds an earlier search \(its state.json\): --resume goes on from it, "
                                       r"--overwrite starts afresh"):
        checkpoint_to_resume(str(out))
    assert checkpoint_to_resume(str(out), overwrite=True) is None
    assert checkpoint_to_resume(str(out), resume=True)["x"] == 1
    with pytest.raises(RunError, match="give one"):
        checkpoint_to_resume(str(out), resume=True, overwrite=True)


def test_a_run_without_checkpoints_drops_a_stale_one_and_cannot_resume(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "state.json").write_text("{}")
    with pytest.raises(RunError, match=r"\(its state.json\): --overwrite starts afresh"):
        checkpoint_to_resume(str(out), resumable=False)
    with pytest.raises(RunError, match="keeps no checkpoint"):
        checkpoint_to_resume(str(out), resume=True, resumable=False)
    rec = open_recorder(str(out), resumable=False, quiet=True)
    assert not (out / "state.json").exists() and (out / "history.jsonl").exists()
    rec.history.close()


def test_an_unreadable_checkpoint_or_folder_is_one_line(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "state.json").write_text("{not json")
    with pytest.raises(RunError, match="unreadable checkpoint"):
        checkpoint_to_resume(str(out), resume=True)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(RunError, match=r"^--out .*: cannot write: "):
        open_recorder(str(blocker / "run"))
