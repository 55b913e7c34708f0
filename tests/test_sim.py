import dataclasses

import numpy as np
import pytest

from selfid_cli.cli.plantcheck import required_box
from selfid_cli.core.plant import GraspLost, Plant
from selfid_cli.errors import ConfigError, UserError
from selfid_cli.experiments import plantcheck as pc
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]


@pytest.fixture(scope="module")
def cfg():
    return load_sim_config()


def test_shipped_objects_load_and_span_sizes():
    widths = [load_object(n).width_mm() for n in OBJECTS]
    assert max(widths) / min(widths) >= 1.6
    for n in OBJECTS:
        o = load_object(n)
        assert o.description.strip() and 0.3 < o.friction < 2.0


def test_sim_plant_implements_the_interface(cfg):
    with SimPlant(cfg, load_object("orange_cube"), seed=0) as p:
        assert isinstance(p, Plant)
        obs = p.observe()
        assert obs.z.shape == (3,) and obs.z_true.shape == (3,)
        st = p.status()
        assert st.grasp_held and st.load_units == "N" and np.all(st.loads > 0)
        lo, hi = p.bounds()
        assert np.all(lo <= st.targets) and np.all(st.targets <= hi)


def test_300_random_increments_keep_the_grasp(cfg):
    l = 2.0  # the default exploration range
    with SimPlant(cfg, load_object("pill_bottle"), seed=0) as p:
        walk = pc.random_walk(p, 300, l, np.random.default_rng(0))
    assert walk.held, walk.reason


def test_workspace_holds_every_trajectory_with_a_margin(cfg):
    need = required_box()
    assert need[0] >= 10.0 and need[1] >= 8.9
    with SimPlant(cfg, load_object("orange_cube"), seed=0) as p:
        start, rays = pc.scan_rays(p, n_rays=16, step=1.0, max_steps=100)
        w, h = pc.largest_box(np.array([r.end for r in rays]), start, need)
        assert w >= need[0] and h >= need[1], (w, h)
        # the box is really reachable: drive to two opposite corners in closed loop
        snap = p.snapshot()
        J0 = pc.estimate_jacobian(p)
        changes = []
        for corner in (np.array([w, h]) / 2, -np.array([w, h]) / 2):
            p.restore(snap)
            ok, _ = pc.drive_to(p, start + corner)
            assert ok
            changes.append(pc.jacobian_change(J0, pc.estimate_jacobian(p)))
    assert max(changes) >= 0.30  # not trivially linear


def test_same_seed_bit_identical_other_seed_other_noise(cfg):
    def run(seed):
        with SimPlant(cfg, load_object("toy_airplane"), seed=seed) as p:
            us = np.random.default_rng(99).uniform(-1, 1, size=(15, 2))
            obs = [p.observe()] + [p.execute(u) for u in us]
        return np.array([o.z for o in obs]), np.array([o.z_true for o in obs])
    z1, t1 = run(5)
    z2, t2 = run(5)
    z3, t3 = run(6)
    assert np.array_equal(z1, z2) and np.array_equal(t1, t2)
    assert np.array_equal(t1, t3)  # the physics does not depend on the noise seed
    assert not np.array_equal(z1, z3)
    noise = (z1 - t1).ravel()
    assert np.std(noise) == pytest.approx(cfg.noise.pom_std_mm, rel=0.35)


def test_noise_and_quantization_are_configurable(cfg):
    quiet = dataclasses.replace(cfg, noise=dataclasses.replace(cfg.noise, pom_std_mm=0.0))
    with SimPlant(quiet, load_object("orange_cube"), seed=0) as p:
        o = p.execute(np.array([0.03, 0.0]))
        assert np.array_equal(o.z, o.z_true)
        # 0.03 units is below one tick (360/4096 = 0.088): the servo target does not change
        assert np.array_equal(p.data.ctrl, SimPlant(quiet, load_object("orange_cube")).data.ctrl)
    fine = dataclasses.replace(quiet, actuator=dataclasses.replace(cfg.actuator, ticks_per_rev=0))
    with SimPlant(fine, load_object("orange_cube"), seed=0) as p:
        before = p.data.ctrl.copy()
        p.execute(np.array([0.03, 0.0]))
        assert p.data.ctrl[0] > before[0]


def test_targets_are_clipped_to_their_range(cfg):
    with SimPlant(cfg, load_object("orange_cube"), seed=0) as p:
        lo, hi = p.headroom()
        with pytest.raises(GraspLost):  # opening both fingers fully drops the object
            p.execute(lo - 10.0)
        assert np.all(p.status().targets == 0.0)


def test_grasp_lost_is_a_clear_error(cfg):
    import dataclasses
    cfg = dataclasses.replace(cfg, grasp=dataclasses.replace(cfg.grasp, margin_floor_N=0.0))  # no margin stop first
    with SimPlant(cfg, load_object("apple"), seed=0) as p:
        with pytest.raises(GraspLost, match="lost contact with 'apple'"):
            for _ in range(100):
                p.execute(np.array([-2.0, -2.0]))


@pytest.mark.parametrize("text, needle", [
    ("name: x\nshape: {type: circle}\n", ":2: shape.diameter_mm: required for a circle"),
    ("name: x\nshape: {type: star, diameter_mm: 3}\n", ":2: shape.type: 'star' is not one of"),
    ("name: x\nshape: {type: circle, diameter_mm: -3}\n", ":2: shape.diameter_mm: must be > 0"),
    ("name: x\nshape: {type: polygon, vertices_mm: [[0, 0], [1, 1], [0, 1], [1, 0]]}\n", "must be convex"),
    ("name: x\nshape: {type: circle, diameter_mm: 30}\nfriction: zero\n", ":3: friction: expected a number"),
    ("name: x\nshape: {type: circle, diameter_mm: 30}\ncolour: red\n", ":3: colour: unknown field"),
    ("name: x\n", "give exactly one of 'shape' or 'parts'"),
])
def test_bad_object_files_get_one_clear_line(tmp_path, text, needle):
    f = tmp_path / "obj.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_object(str(f))
    assert str(exc.value).startswith(str(f)) and needle in str(exc.value) and "\n" not in str(exc.value)


def test_a_user_object_file_works(tmp_path, cfg):
    f = tmp_path / "mug.yaml"
    f.write_text("name: mug\nshape: {type: circle, diameter_mm: 48}\nfriction: 1.0\n")
    with SimPlant(cfg, load_object(str(f))) as p:
        assert p.status().grasp_held


def test_unknown_object_name():
    with pytest.raises(UserError, match="unknown object 'teapot'"):
        load_object("teapot")
