"""The reach guard and the grasp-margin stop on the simulated hand: a trajectory outside the
object's known reachable region is refused before anything moves; with --force, the run stops
while the object is still held, where without the floor the grasp would be lost."""

import numpy as np
import pytest

from selfid_cli.core.plant import GraspLost, GraspWeak
from selfid_cli.core.trajectory import Trajectory, first_outside, inside_polygon
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant
from selfid_cli.store.session import Session

SIDEWAYS_AT_9 = [[0, 3], [0, 6], [0, 9], [4, 9], [8, 9], [12, 9], [16, 9], [12, 9], [8, 9], [4, 9], [0, 9]]


def test_inside_polygon_and_the_first_point_outside():
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    assert inside_polygon(np.array([[0, 0], [0.9, -0.9], [1.1, 0], [0, -2]]), square).tolist() == [True, True,
                                                                                                 False, False]
    t = Trajectory("t", np.array([[0.5, 0.0], [0.5, 3.0]]))
    i, p = first_outside(t, square, spacing=0.1)
    assert i == 2 and p[0] == 0.5 and 1.0 <= p[1] <= 1.1
    assert first_outside(Trajectory("in", np.array([[0.5, 0.5]])), square) is None


def test_every_shipped_trajectory_fits_every_shipped_object():
    from selfid_cli.config.resources import shipped_names
    from selfid_cli.config.run import load_run_config
    from selfid_cli.config.trajectory_file import load_trajectory
    from selfid_cli.plants import registry
    from selfid_cli.runs.plan import check_trajectory
    cfg = load_run_config()
    for o in shipped_names("objects"):
        ref = registry.get("sim").check_object(cfg.plant, o)
        assert ref.reach is not None, o
        for t in shipped_names("trajectories"):
            check_trajectory(load_trajectory(t), cfg, ref, force=False)


@pytest.mark.parametrize("obj", ["mustard_bottle", "orange_cube"])
def test_the_margin_stop_comes_before_the_grasp_is_lost(obj):
    """Opening the fingers step by step: the plant stops (GraspWeak) with both fingers still on the
    object; without a floor the same steps lose it."""
    u = np.array([-0.5, -0.5])
    cfg = load_sim_config()
    plant = SimPlant(cfg, load_object(obj), seed=0)
    with pytest.raises(GraspWeak, match="still held"):
        for _ in range(300):
            plant.execute(u)
    st = plant.status()
    assert st.grasp_held and 0 < st.grasp_margin < cfg.grasp.margin_floor_N
    import dataclasses
    bare = dataclasses.replace(cfg, grasp=dataclasses.replace(cfg.grasp, margin_floor_N=0.0))
    plant = SimPlant(bare, load_object(obj), seed=0)
    with pytest.raises(GraspLost):
        for _ in range(300):
            plant.execute(u)


def test_a_forced_trace_stops_holding_the_object(tmp_path, cli):
    traj = tmp_path / "far.yaml"
    traj.write_text("keypoints:\n" + "".join(f"  - {k}\n" for k in SIDEWAYS_AT_9))
    s = tmp_path / "s"
    code, out, err = cli("explore", "--session", s, "--object", "mustard_bottle", "--initial", "8", "-q")
    assert code == 0, out + err
    before = {p: p.read_bytes() for p in s.rglob("*") if p.is_file()}
    code, out, err = cli("trace", traj, "--session", s, "-q")
    assert code == 2 and "leaves the reachable region of 'mustard_bottle'" in err
    assert before == {p: p.read_bytes() for p in s.rglob("*") if p.is_file()}  # refused before moving
    code, out, err = cli("trace", traj, "--session", s, "--force", "-q")
    assert code == 1, out + err
    run = Session.open(s).manifest["runs"][-1]
    assert run["status"] == "grasp_weak" and run["metrics"]["grasp_held"] is True
    assert "status    grasp_weak" in out and "still held" in out
