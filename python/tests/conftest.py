"""What the Python tests share: the command-line tool to compare with, the project's files, a
synthetic part written by `spraypath synth` (with its ground truth) and a JSON comparison that
leaves out the stage times (the only thing two runs of the same plan differ in)."""

import json
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("SPRAYPATH_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
CLI = os.environ.get("SPRAYPATH_CLI", str(SOURCE / "build" / "dev" / "spraypath"))
SHARED = SOURCE.parent / "shared" / "data"
SAMPLE = SOURCE / "samples" / "door_scan.ply"
ROBOT = SOURCE / "robots" / "abb_irb2400_10.json"


def cli(*args: str) -> subprocess.CompletedProcess:
    """Runs the command-line tool; fails the test with its stderr where it fails."""
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, check=False)
    assert r.returncode == 0, f"spraypath {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}"
    return r


def without_times(text: str) -> dict:
    """The document with every stage's `ms` left out."""
    doc = json.loads(text)
    for s in doc.get("stages", []):
        s.pop("ms", None)
    return doc


@pytest.fixture(scope="session")
def synthetic_door(tmp_path_factory) -> pathlib.Path:
    """A door scanned with noise, realistic outliers and yaw, by `spraypath synth`."""
    d = tmp_path_factory.mktemp("synth")
    cli("synth", "door", "--yaw", "20", "--noise", "0.1", "--outliers", "0.005", "--seed", "3", "--pitch", "2",
        "-o", d / "door.ply", "--truth", d / "truth", "-q")
    return d / "door.ply"
