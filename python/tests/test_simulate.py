"""simulate() is `spraypath simulate`: the film a tool path lays on its scan, with the figures of
`plan --simulate` for the same scan, from a plan made here or a tool-path file; the film goes as
one over the gun's speed; its options are checked."""

import json

import numpy as np
import pytest

import spraypath

from conftest import cli


def test_the_film_is_the_command_lines_and_the_plans(tmp_path, synthetic_door):
    cli("plan", synthetic_door, "--simulate", "-o", tmp_path / "p.json", "-q")
    cli("simulate", synthetic_door, tmp_path / "p.json", "--json", tmp_path / "film.json", "-q")
    expected = json.loads((tmp_path / "film.json").read_text())
    cloud = spraypath.read(synthetic_door)
    planned = spraypath.plan(cloud, simulate=True)
    assert planned.coating == expected
    for plan in (planned, spraypath.load_plan(tmp_path / "p.json")):
        film = spraypath.simulate(cloud, plan)
        assert film.figures == expected
        assert film.points.shape == (len(film.thickness_um), 3) and film.thickness_um.dtype == np.float32
    np.testing.assert_array_equal(film.thickness_um, planned.thickness_um)
    assert np.isclose(float(np.mean(film.thickness_um[film.thickness_um > 0])), expected["surface"]["mean_um"], rtol=0.05)


def test_twice_the_speed_lays_half_the_film(synthetic_door):
    cloud = spraypath.read(synthetic_door)
    plan = spraypath.plan(cloud)
    speed = plan.document["parameters"]["gun_speed_mm_s"]
    slow, fast = spraypath.simulate(cloud, plan), spraypath.simulate(cloud, plan, gun_speed_mm_s=2 * speed)
    np.testing.assert_allclose(fast.thickness_um, slow.thickness_um / 2, rtol=1e-4, atol=1e-3)
    assert len(spraypath.simulate(cloud, plan, as_planned=False).thickness_um) == len(cloud)


def test_simulate_options_are_checked(synthetic_door):
    cloud = spraypath.read(synthetic_door)
    plan = spraypath.plan(cloud)
    with pytest.raises(spraypath.UsageError, match="takes no option 'speed'"):
        spraypath.simulate(cloud, plan, speed=3)
    with pytest.raises(spraypath.UsageError, match="spray_"):
        spraypath.simulate(cloud, plan, spray_nosuch=3)
    with pytest.raises(spraypath.UsageError, match="gun speed must be > 0"):
        spraypath.simulate(cloud, plan, gun_speed_mm_s=0)
