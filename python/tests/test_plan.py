"""A plan from Python is the command line's plan: the same spraypath.toolpath/1 document (all but
the stage times) on a synthetic part with realistic outliers and on real files of ../shared/data
(a point scan and a mesh), options as keywords checked as a configuration file checks them, and
every robot program the same bytes as `spraypath plan --format F --program P` writes."""

import json

import numpy as np
import pytest

import spraypath

from conftest import ROBOT, SAMPLE, SHARED, cli, without_times


def cli_plan(tmp_path, scan, *flags):
    out = tmp_path / "cli.json"
    cli("plan", scan, "-o", out, "-q", *flags)
    return out.read_text()


@pytest.mark.parametrize("options", [{}, {"standoff_mm": 125, "edge_offset_mm": 40, "simulate": True}])
def test_the_synthetic_door_gives_the_command_lines_document(tmp_path, synthetic_door, options):
    (tmp_path / "config.json").write_text(json.dumps(options))
    expected = cli_plan(tmp_path, synthetic_door, "--config", tmp_path / "config.json")
    p = spraypath.plan(spraypath.read(synthetic_door), **options)
    assert without_times(p.to_json()) == without_times(expected)
    assert p.verdict == "ok" and p.safe
    assert (p.coating is not None) == bool(options.get("simulate"))


@pytest.mark.parametrize("name, units", [("snp_curved_panel_scan_unwelded.ply", "m"),
                                         ("rosi_kinect_table_with_boxes.pcd", "m")])
def test_real_files_give_the_command_lines_document(tmp_path, name, units):
    scan = SHARED / name
    expected = cli_plan(tmp_path, scan, "--input-units", units)
    p = spraypath.plan(spraypath.read(scan, units=units))
    assert without_times(p.to_json()) == without_times(expected)


def test_the_plan_as_arrays_against_the_part(synthetic_door):
    """The passes' arrays hold what the document holds, and lie over the door (600 x 500 mm)."""
    p = spraypath.plan(spraypath.read(synthetic_door))
    doc = p.document
    assert len(p.passes) == len(doc["passes"]) > 4
    for got, want in zip(p.passes, doc["passes"]):
        m = len(want["waypoints"])
        assert got.kind == want["kind"] and got.part == want["part"]
        assert got.positions.shape == (m, 3) and got.orientations.shape == (m, 4)
        assert got.spray.dtype == bool and got.speeds.shape == (m,)
        np.testing.assert_array_equal(got.positions, [w["position"] for w in want["waypoints"]])
        np.testing.assert_array_equal(got.orientations, [w["orientation"] for w in want["waypoints"]])
        np.testing.assert_allclose(np.linalg.norm(got.orientations, axis=1), 1, atol=1e-9)
        # the gun 110 mm from the surface point along its spray axis (the quaternion's z axis)
        w, x, y, z = got.orientations.T
        axis = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
        np.testing.assert_allclose(got.surface_points, got.positions + 110 * axis, atol=0.5)
    # In the door's own frame (the ground truth's placement): the raster's surface points on its
    # top (z 20 mm) within the door grown by the pass margin (31.25 mm), covering it;
    # the edge passes' corners at the rim plus the edge offset (62.5 mm).
    truth = json.loads((synthetic_door.parent / "truth" / "part.json").read_text())
    to_base = np.array(truth["part_to_base"])
    local = {k: (np.concatenate([q.surface_points for q in p.passes if q.kind == k]) - to_base[:3, 3]) @ to_base[:3, :3]
             for k in ("surface", "edge")}
    half = np.array(truth["size_mm"]) / 2
    np.testing.assert_allclose(local["surface"][:, 2], truth["thickness_mm"], atol=0.5)
    assert (np.abs(local["surface"][:, :2]) <= half + 31.25 + 1).all()
    reach = np.abs(local["surface"][:, :2]).max(axis=0) - half  # past the rim: the margin along the passes
    assert sorted(reach)[1] > 31.25 - 1 and sorted(reach)[0] > -133.125  # across them: within an interval
    np.testing.assert_allclose(np.abs(local["edge"][:, :2]).max(axis=0), half + 62.5, atol=2)
    assert [s["name"] for s in p.stages][:2] == ["read", "k-d index"]
    assert all(isinstance(d, spraypath.Diagnostic) for d in p.diagnostics)


def test_option_errors_say_what_a_configuration_file_would(tmp_path):
    cloud = spraypath.read(SAMPLE)
    with pytest.raises(spraypath.UsageError, match="'standoff_mm' must be > 0, got -1"):
        spraypath.plan(cloud, standoff_mm=-1)
    with pytest.raises(spraypath.UsageError, match="unknown option 'standof_mm'"):
        spraypath.plan(cloud, standof_mm=110)
    with pytest.raises(ValueError):  # a UsageError is a ValueError too
        spraypath.plan(cloud, edges="sideways")
    with pytest.raises(TypeError, match="a spraypath.PointCloud"):
        spraypath.plan(np.zeros((5, 3)))
    assert spraypath.plan(cloud, standoff_mm=np.float64(120)).document["parameters"]["standoff_mm"] == 120


def test_options_and_help_come_from_the_schema():
    schema = spraypath.options()
    names = [o["name"] for o in schema]
    assert "standoff_mm" in names and len(names) == len(set(names)) > 40
    standoff = next(o for o in schema if o["name"] == "standoff_mm")
    assert standoff["default"] == 110 and standoff["range"] == "> 0" and standoff["flag"] == "--standoff"
    for name in names:
        assert f"    {name} = " in spraypath.plan.__doc__


@pytest.mark.parametrize("fmt", ["rapid", "krl", "urscript", "fanuc-ls", "poses-yaml", "csv"])
def test_every_program_is_the_command_lines(tmp_path, fmt):
    program = tmp_path / "prog" / "main"
    program.parent.mkdir()
    cli("plan", SAMPLE, "-o", tmp_path / "a.json", "-q", "--format", fmt, "--program", program, "--name", "door")
    files = spraypath.export(spraypath.plan(spraypath.read(SAMPLE)), fmt, name="door")
    written = sorted(f.name for f in program.parent.iterdir())
    assert sorted(f if i else "main" for i, f in enumerate(files)) == written
    for i, (name, text) in enumerate(files.items()):
        assert text == (program if i == 0 else program.parent / name).read_text(), name
    loaded = spraypath.export(spraypath.load_plan(tmp_path / "a.json"), fmt, name="door")
    assert loaded == files


def test_with_the_robot_the_program_carries_the_joint_values_checked(tmp_path):
    cli("plan", SAMPLE, "--robot", ROBOT, "-o", tmp_path / "a.json", "-q", "--format", "csv", "--program",
        tmp_path / "a.csv")
    p = spraypath.plan(spraypath.read(SAMPLE), robot=ROBOT)
    assert p.robot["feasible"] and p.robot["program"]["fingerprint"] == p.robot["fingerprint"]
    assert p.robot["cycle_time"]["total_s"] > p.robot["cycle_time"]["gun_on_s"] > 0
    files = spraypath.export(p, "csv", robot=ROBOT, name="a")
    assert list(files.values())[0] == (tmp_path / "a.csv").read_text()
    assert spraypath.export(spraypath.load_plan(tmp_path / "a.json"), "csv", robot=ROBOT, name="a") == files
    with pytest.raises(spraypath.UsageError, match="work_frame"):
        spraypath.export(p, "rapid", robot=ROBOT, work_frame=[0, 0, 0, 0, 0, 0])


def test_a_plan_that_may_not_be_run_gets_no_program(tmp_path):
    far = json.loads(ROBOT.read_text())
    far["base"]["position_mm"] = [-950, 3400, 0]
    (tmp_path / "far.json").write_text(json.dumps(far))
    p = spraypath.plan(spraypath.read(SAMPLE), robot=tmp_path / "far.json")
    assert p.verdict == "unreachable" and p.verdict_message
    with pytest.raises(spraypath.UnsafeError, match="may not be run"):
        spraypath.export(p, "rapid")
    with pytest.raises(spraypath.UsageError, match="takes no option 'home'"):
        spraypath.export(spraypath.plan(spraypath.read(SAMPLE)), "rapid", home=[0, 0, 500, 0, 180, 0])
    with pytest.raises(spraypath.UsageError, match="format must be"):
        spraypath.export(spraypath.plan(spraypath.read(SAMPLE)), "gcode")


def test_save_and_load_round_trip(tmp_path):
    p = spraypath.plan(spraypath.read(SAMPLE))
    p.save(tmp_path / "p.json")
    q = spraypath.load_plan(tmp_path / "p.json")
    assert q.to_json() == p.to_json()
    assert len(q.passes) == len(p.passes)
    np.testing.assert_array_equal(q.passes[3].positions, p.passes[3].positions)
    with pytest.raises(spraypath.InputError, match="not a spraypath.toolpath/1 file"):
        (tmp_path / "x.json").write_text("{}")
        spraypath.load_plan(tmp_path / "x.json")
