"""Generated held-out tasks (issue 23): seeded random trajectories (core/generated.py) and
objects (plants/sim/generated.py) named gen:KIND:SEED wherever a trajectory or object is named."""

import numpy as np
import pytest
from oneline import one_line

from selfid_cli.config.resources import shipped_names
from selfid_cli.config.trajectory_file import load_trajectory
from selfid_cli.core.generated import BOX_MM, MAX_STEP_MM, GeneratedNameError, generated_trajectory
from selfid_cli.core.trajectory import first_outside
from selfid_cli.errors import UserError
from selfid_cli.plants.sim.generated import (
    DEPTH_MM,
    FRICTION,
    MASS_KG,
    TAG_HEIGHT_MM,
    TAG_OFFSET_MM,
    WIDTH_MM,
    generated_object,
)
from selfid_cli.plants.sim.objects import load_object

SEEDS = range(40)


@pytest.mark.parametrize("kind", ["polygon", "curve"])
def test_generated_trajectories_are_seeded_and_stay_in_every_shipped_objects_reach(kind):
    reaches = [0.7 * np.array(load_object(o).reach_mm) for o in shipped_names("objects")]
    shapes = set()
    for seed in SEEDS:
        t = load_trajectory(f"gen:{kind}:{seed}")
        assert t.name == f"gen:{kind}:{seed}" and t.relative and t.mode == "path"
        assert np.array_equal(t.keypoints, generated_trajectory(f"gen:{kind}:{seed}").keypoints)  # same name, same task
        assert np.all(np.abs(t.keypoints) <= np.array(BOX_MM) + 1e-9)
        assert t.max_segment() <= MAX_STEP_MM + 1e-9
        steps = np.linalg.norm(np.diff(np.vstack([[0, 0], t.keypoints]), axis=0), axis=1)
        assert steps.min() > 0.05  # no repeated keypoint
        assert np.linalg.norm(t.keypoints[:-1] - t.keypoints[-1], axis=1).min() < 1e-9  # closed: ends where the round began
        assert all(first_outside(t, r) is None for r in reaches)
        assert t.length() > 10.0  # a task, not a twitch: the shipped ones are 17-35 mm long
        shapes.add(t.keypoints.tobytes())
    assert len(shapes) == len(SEEDS)


def test_generated_objects_are_seeded_and_within_the_shipped_ranges():
    for seed in SEEDS:
        o = load_object(f"gen:convex:{seed}")
        assert o == generated_object(f"gen:convex:{seed}") and o.name == f"gen:convex:{seed}"
        assert WIDTH_MM[0] - 0.05 <= o.width_mm() <= WIDTH_MM[1] + 0.05
        assert DEPTH_MM[0] - 0.05 <= o.depth_mm() <= DEPTH_MM[1] + 0.05
        assert FRICTION[0] <= o.friction <= FRICTION[1] and MASS_KG[0] <= o.mass_kg <= MASS_KG[1]
        assert TAG_HEIGHT_MM[0] <= o.tag.height_mm <= TAG_HEIGHT_MM[1]
        assert np.all(np.abs(o.tag.offset_mm) <= np.array(TAG_OFFSET_MM))
    shipped = [load_object(n) for n in shipped_names("objects")]  # the ranges are the shipped objects'
    assert min(o.width_mm() for o in shipped) == pytest.approx(WIDTH_MM[0], abs=0.5)
    assert max(o.width_mm() for o in shipped) == pytest.approx(WIDTH_MM[1], abs=0.5)
    assert (min(o.friction for o in shipped), max(o.friction for o in shipped)) == FRICTION
    assert (min(o.mass_kg for o in shipped), max(o.mass_kg for o in shipped)) == MASS_KG


@pytest.mark.parametrize("name", ["gen:polygon", "gen:polygon:x", "gen:star:3", "gen:polygon:-1", "gen:polygon:1:2"])
def test_bad_generated_names(name):
    with pytest.raises(GeneratedNameError):
        generated_trajectory(name)
    with pytest.raises(UserError, match="generated trajectory"):
        load_trajectory(name)
    with pytest.raises(UserError, match="generated object"):
        load_object(name.replace("polygon", "convex"))


def test_bad_generated_names_on_the_command_line_and_in_experiment_files(tmp_path, cli):
    code, out, err = cli("trace", "gen:curve:x", "--session", tmp_path / "s", "--create", "-q")
    one_line(code, out, err, "generated trajectory 'gen:curve:x': seed 'x' is not an integer")
    exp = tmp_path / "e.yaml"
    exp.write_text(f"name: e\nout: {tmp_path / 'out'}\ngrid:\n  object: [gen:cube:1]\n  trajectory: [gen:curve:1]\n"
                   "  initial: [6]\n")
    code, out, err = cli("sweep", exp, "-q")
    one_line(code, out, err, "e.yaml:4: grid.object: generated object 'gen:cube:1': unknown kind 'cube'")
    assert not (tmp_path / "s").exists() and not (tmp_path / "out").exists()


def test_a_generated_task_runs_on_the_simulated_hand(tmp_path, cli):
    code, out, err = cli("trace", "gen:polygon:3", "--session", tmp_path / "s", "--create", "--object",
                         "gen:convex:3", "--initial", "8", "-q")
    assert code == 0, out + err
    assert "gen:convex:3" in out and "finished" in out


def test_a_generated_trajectory_is_checked_after_scale_as_a_file_is():
    far = float(np.abs(generated_trajectory("gen:polygon:3").keypoints).max())
    with pytest.raises(UserError, match=r"^gen:polygon:3: keypoints\[\d+\]: .* mm after --scale 400 is beyond any "
                                        r"in-hand motion \(at most 1000 mm\)$"):
        load_trajectory("gen:polygon:3", scale=400.0)  # far * 400 > 1000 mm
    assert far * 400 > 1000 and far * 200 < 1000
    assert np.abs(load_trajectory("gen:polygon:3", scale=200.0).keypoints).max() == pytest.approx(far * 200)
    with pytest.raises(UserError, match=r"^gen:curve:1: keypoints: after --scale 1e-05 no segment is longer"):
        load_trajectory("gen:curve:1", scale=1e-5)
    with pytest.raises(UserError, match=r"^gen:curve:1: keypoints\[\d+\]: \(.*\) mm from the start after --scale 3 "
                                        r"is outside the reachable box 4 x 4 mm"):
        load_trajectory("gen:curve:1", scale=3.0, mode="waypoints", box=(4.0, 4.0))


def test_a_generated_trajectory_scaled_beyond_any_hand_is_one_line_exit_2(tmp_path, cli):
    code, out, err = cli("trace", "gen:polygon:3", "--session", tmp_path / "s", "--create", "--scale", "400", "-q")
    one_line(code, out, err, "gen:polygon:3: keypoints[")
    assert "after --scale 400 is beyond any in-hand motion (at most 1000 mm)" in err
    assert not (tmp_path / "s").exists()
