"""examples/python/plan_scan.py runs as docs/python.md says, and writes what it says: the tool path,
a RAPID module the command line would write for the same plan, and the picture."""

import os
import subprocess
import sys

import pytest

from conftest import SAMPLE, SOURCE, cli


def test_the_example_runs(tmp_path):
    pytest.importorskip("matplotlib", reason="the example draws with matplotlib (Debian: python3-matplotlib)")
    r = subprocess.run([sys.executable, SOURCE / "examples" / "python" / "plan_scan.py", SAMPLE, tmp_path / "out"],
                       capture_output=True, text=True, env=os.environ, check=False)
    assert r.returncode == 0, r.stderr
    assert "passes; film mean" in r.stdout
    out = tmp_path / "out"
    assert (out / "film.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cli("plan", SAMPLE, "--background", "auto", "--simulate", "-o", tmp_path / "cli.json", "-q", "--format", "rapid",
        "--program", tmp_path / "door.mod")
    assert (out / "door.mod").read_text() == (tmp_path / "door.mod").read_text()
