import numpy as np
import pytest

from selfid_cli.config.resources import shipped_names
from selfid_cli.config.trajectory_file import load_trajectory
from selfid_cli.core.trajectory import Trajectory, manipulation_error, nearest_waypoint, segment_waypoints
from selfid_cli.errors import ConfigError, UserError

SIZES = {"triangle": (8.0, 8 * np.sqrt(3) / 2), "square": (6.0, 6.0), "pi": (8.0, 6.0), "spiral": (6.0, 6.0)}


def test_the_four_shapes_are_shipped():
    assert set(shipped_names("trajectories")) >= set(SIZES)


@pytest.mark.parametrize("name", sorted(SIZES))
def test_shipped_trajectories_are_centred_sized_and_finely_spaced(name):
    traj = load_trajectory(name)
    assert traj.relative
    lo, hi = traj.extent()
    w, h = SIZES[name]
    if name == "spiral":  # two turns out to radius 3 mm, centred on the start
        r = np.linalg.norm(traj.keypoints, axis=1)
        assert r.max() == pytest.approx(3.0, abs=1e-3)
        assert np.all(np.diff(np.unwrap(np.arctan2(traj.keypoints[:, 1], traj.keypoints[:, 0]))) > 0)
        assert np.unwrap(np.arctan2(traj.keypoints[:, 1], traj.keypoints[:, 0]))[-1] == pytest.approx(4 * np.pi, abs=0.01)
    else:
        assert hi - lo == pytest.approx([w, h], abs=1e-3)
        assert (hi + lo) / 2 == pytest.approx([0.0, 0.0], abs=1e-3)  # bounding box centred on the start
    assert traj.max_segment() <= 3.0 + 1e-9


def test_the_length_of_a_path_counts_from_the_start_when_relative():
    assert load_trajectory("square").length() == pytest.approx(3.0 + 4 * 6.0)
    kp = np.array([[3.0, 4.0], [3.0, 0.0]])
    assert Trajectory("r", kp).length() == pytest.approx(5.0 + 4.0)
    assert Trajectory("a", kp, relative=False).length() == pytest.approx(4.0)


def test_waypoints_interpolate_the_segment():
    W = segment_waypoints(np.array([0.0, 0.0]), np.array([3.0, 4.0]), 0.5)
    assert len(W) == 11
    assert W[0] == pytest.approx([0, 0]) and W[-1] == pytest.approx([3, 4])
    assert np.allclose(np.linalg.norm(np.diff(W, axis=0), axis=1), 0.5)
    assert len(segment_waypoints(np.zeros(2), np.zeros(2), 0.5)) == 2


def test_nearest_waypoint_and_error():
    W = segment_waypoints(np.array([0.0, 0.0]), np.array([4.0, 0.0]), 1.0)
    assert nearest_waypoint(np.array([2.2, 1.0, 50.0]), W) == 2
    assert manipulation_error(np.array([2.2, 1.0, 50.0]), W) == pytest.approx(np.hypot(0.2, 1.0))


def test_relative_keypoints_follow_the_start():
    t = Trajectory("t", np.array([[1.0, 2.0]]))
    assert np.allclose(t.absolute(np.array([10.0, 20.0, 5.0])), [[11.0, 22.0]])


@pytest.mark.parametrize("text, needle", [
    ("keypoints: []\n", "keypoints: expected a non-empty list"),
    ("keypoints:\n  - [1, 2]\n  - [1]\n", ":3: keypoints[1]: expected a pair"),
    ("keypoints:\n  - [1, .nan]\n", "expected finite numbers"),
    ("units: cm\nkeypoints: [[0, 1]]\n", ":1: units: only 'mm'"),
    ("frame: world\nkeypoints: [[0, 1]]\n", ":1: frame: expected 'relative' or 'absolute'"),
    ("name: x\n", "missing required field 'keypoints'"),
    ("colour: red\nkeypoints: [[0, 1]]\n", ":1: colour: unknown field"),
    ("- [0, 1]\n", "expected a mapping"),
])
def test_bad_trajectory_files_get_one_clear_line(tmp_path, text, needle):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_trajectory(str(f))
    assert str(f) in str(exc.value) and needle in str(exc.value)


def test_unknown_shipped_trajectory_lists_the_shipped_ones():
    with pytest.raises(UserError, match="unknown trajectory 'hexagon'.*square"):
        load_trajectory("hexagon")
