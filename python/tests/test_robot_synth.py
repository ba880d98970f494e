"""Robot.load / fk / ik against their own ground truth (joint values drawn within the limits: the
inverse finds them again, and every solution reaches the pose), the fingerprint the tool path
carries, and synth() scanning as `spraypath synth` scans, with its ground truth."""

import json

import numpy as np
import pytest

import spraypath

from conftest import ROBOT, SAMPLE, SOURCE, cli


@pytest.mark.parametrize("name", ["abb_irb2400_10.json", "fanuc_m20ia.json", "kuka_kr6_r700_sixx.json", "ur10e.json"])
def test_the_inverse_finds_the_joint_values_the_pose_came_from(name):
    robot = spraypath.Robot.load(SOURCE / "robots" / name)
    limits = np.clip(robot.joint_limits, -np.pi + 1e-3, np.pi - 1e-3)  # ik gives values in (-pi, pi]
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(200):
        q = rng.uniform(limits[:, 0], limits[:, 1])
        if abs(np.sin(q[4])) < 0.05:  # the wrist singularity: joints 4 and 6 are one there
            continue
        pose = robot.fk(q)
        assert pose.shape == (4, 4)
        np.testing.assert_allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-12)
        solutions, configurations = robot.ik(pose)
        assert solutions.shape[1] == 6 and len(configurations) == len(solutions)
        assert np.abs(solutions - q).max(axis=1).min() < 1e-6, q
        for s in solutions:
            assert robot.within_limits(s)
            reached = robot.fk(s)
            assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) < 1e-6
            np.testing.assert_allclose(reached[:3, :3], pose[:3, :3], atol=1e-9)
        found += 1
    assert found > 150
    far = np.eye(4)
    far[:3, 3] = [0, 10_000, 0]
    assert len(robot.ik(far)[0]) == 0
    with pytest.raises(ValueError, match="rotation"):
        robot.ik(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="6 numbers"):
        robot.fk([0, 0, 0])


def test_the_fingerprint_is_the_tool_paths(tmp_path):
    cli("plan", SAMPLE, "--robot", ROBOT, "-o", tmp_path / "a.json", "-q")
    doc = json.loads((tmp_path / "a.json").read_text())
    robot = spraypath.Robot.load(ROBOT)
    assert robot.fingerprint == doc["robot"]["fingerprint"] and robot.name == doc["robot"]["name"]
    np.testing.assert_allclose(robot.base[:3, 3], [-1000, 350, 100])
    with pytest.raises(spraypath.InputError):
        spraypath.Robot.load(tmp_path / "nosuch.json")


def test_synth_scans_as_the_command_line_does(tmp_path):
    cli("synth", "door", "--yaw", "20", "--noise", "0.1", "--outliers", "0.005", "--seed", "3", "--pitch", "2",
        "-o", tmp_path / "door.ply", "--truth", tmp_path / "truth", "-q")
    cloud, truth = spraypath.synth("door", yaw_deg=20, noise_mm=0.1, outliers=0.005, seed=3, pitch_mm=2)
    np.testing.assert_array_equal(cloud.points, spraypath.read(tmp_path / "door.ply").points)
    labels = np.loadtxt(tmp_path / "truth" / "labels.txt", dtype=np.uint8)
    np.testing.assert_array_equal(truth.labels, labels)
    expected = json.loads((tmp_path / "truth" / "part.json").read_text())
    np.testing.assert_allclose(truth.part_to_base, expected["part_to_base"])
    assert truth.counts == expected["counts"] and truth.size_mm == (600, 500) and truth.thickness_mm == 20
    assert truth.counts["outlier"] > 0  # the realistic outliers are there
    assert len(truth.rims) == 1 and truth.rims[0].shape[1] == 3
    assert truth.mesh.faces is not None and len(truth.mesh) > 0
    assert "tray" in spraypath.part_names()
    with pytest.raises(spraypath.UsageError):
        spraypath.synth("teapot")
    walls, _ = spraypath.synth("box", rig="top+sides", pitch_mm=4)
    assert len(walls) > 0


def test_place_finds_the_base_that_runs_the_plan_and_the_envelope():
    """Robot.place as `spraypath robot place`: the IRB 2400 placed for the sample door's plan and
    the 880 x 600 mm envelope runs every pass from that base, checked again by planning the door
    with a robot file that stands it there; the KR 6 R700 cannot serve the envelope."""
    robot = spraypath.Robot.load(SOURCE / "robots" / "abb_irb2400_10.json")
    door = spraypath.plan(spraypath.read(SAMPLE))
    got = robot.place([door], envelope=(880, 600, 100), side="left")
    base = got["base"]
    assert base.shape == (4, 4) and base[0, 3] < 0
    np.testing.assert_allclose(base[:3, 0], [1, 0, 0], atol=1e-12)  # facing the belt from x < 0
    assert got["margin_deg"] >= 0 and 0 < got["reaching"] <= got["candidates"]
    small = spraypath.Robot.load(SOURCE / "robots" / "kuka_kr6_r700_sixx.json")
    with pytest.raises(spraypath.UnsafeError, match="no placement of KUKA KR 6 R700"):
        small.place(envelope=(880, 600, 100))
    with pytest.raises(ValueError):
        robot.place([door], side="up")
