"""The atheris target (tests/fuzz_atheris.py) for a bounded number of
inputs, where atheris is installed (the dev extra installs it on Linux);
marked slow."""
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("atheris")

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow           # about 40 s: the spec loader under instrumentation
def test_atheris_finds_nothing_in_2000_inputs(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "fuzz_atheris.py"), "-atheris_runs=2000",
                        "-max_len=512", "-seed=1", f"-artifact_prefix={tmp_path}/"],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Done 2000 " in r.stderr, r.stderr[-2000:]
