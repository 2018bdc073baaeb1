"""Control of a Simulation from Python (issue 17): run until a condition, wall
velocities, the walls' state."""

from __future__ import annotations

import numpy as np
import pytest

import pygranhet
from pygranhet import specimens
from pygranhet.analysis import RegionStress


def box_walls(box):
    (x0, y0), (x1, y1) = box
    return [((x0, 0.0), (1.0, 0.0)), ((x1, 0.0), (-1.0, 0.0)),
            ((0.0, y0), (0.0, 1.0)), ((0.0, y1), (0.0, -1.0))]  # fmt: skip


@pytest.fixture(scope="module")
def packing():
    return specimens.random(0.08, 0.08, seed=2)


def test_run_until_the_unbalanced_ratio_settles_the_packing(packing) -> None:
    sim = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    reason, steps = sim.run_until(unbalanced_ratio=1e-3, max_steps=200_000, check_every=50)
    assert reason == "unbalanced_ratio"
    assert sim.stats()["unbalanced_ratio"] <= 1e-3
    assert 0 < steps <= 200_000 and sim.step_count == steps
    # Checked every 50 steps: it stopped at a multiple of 50.
    assert steps % 50 == 0
    # Already settled: it stops at the first check.
    assert sim.run_until(unbalanced_ratio=1e-3, max_steps=1000, check_every=50) == (
        "unbalanced_ratio",
        0,
    )


def test_run_until_stops_at_the_cap_or_the_time(packing) -> None:
    sim = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    assert sim.run_until(unbalanced_ratio=0.0, max_steps=120, check_every=50) == ("max_steps", 120)
    t = sim.time + 30 * sim.dt
    reason, steps = sim.run_until(time=t, max_steps=10_000, check_every=1)
    assert reason == "time" and sim.time >= t and steps <= 31


def test_run_until_is_the_same_trajectory_as_run(packing) -> None:
    a = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    b = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    _, steps = a.run_until(unbalanced_ratio=1e-3, max_steps=50_000, check_every=7)
    b.run(steps)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_a_wall_moves_at_the_velocity_it_is_given(packing) -> None:
    sim = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    before = sim.walls()["point"][3].copy()
    sim.set_wall_velocity(3, (0.0, -0.01))
    sim.run(100)
    w = sim.walls()
    np.testing.assert_array_equal(w["velocity"][3], [0.0, -0.01])
    moved = w["point"][3] - before
    assert moved[1] == pytest.approx(-0.01 * sim.time, rel=1e-9) and moved[0] == 0.0
    # The top wall pushes down on the particles: they push it up.
    assert w["force"][3][1] > 0


def test_bad_control_arguments_say_what_to_pass(packing) -> None:
    sim = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    with pytest.raises(ValueError, match="at least one of"):
        sim.run_until(max_steps=10)
    with pytest.raises(ValueError, match="`unbalanced_ratio` must be a finite number"):
        sim.run_until(unbalanced_ratio=-1, max_steps=10)
    with pytest.raises(TypeError, match="`velocity` must be a pair"):
        sim.set_wall_velocity(0, 0.1)
    with pytest.raises(pygranhet.GranhetError, match="wall"):
        sim.set_wall_velocity(9, (0.0, 0.0))


def servoed(packing, stress=1e5, integral_steps=0.0):
    """The packing in its box, every wall under a stress servo over the span between
    the two walls that bound it."""
    sim = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    for wall, span in ((0, (2, 3)), (1, (2, 3)), (2, (0, 1)), (3, (0, 1))):
        sim.set_wall_servo(
            wall, stress=stress, between=span, max_speed=0.05, integral_steps=integral_steps
        )
    return sim


def test_servo_walls_hold_the_stress_and_the_interior_carries_it(packing) -> None:
    sim = servoed(packing)
    reason, _ = sim.run_until(unbalanced_ratio=1e-4, max_steps=400_000, check_every=100)
    assert reason == "unbalanced_ratio"
    w = sim.walls()
    (x0, x1), (y0, y1) = (w["point"][0, 0], w["point"][1, 0]), (w["point"][2, 1], w["point"][3, 1])
    for s in sim.wall_servos():
        # At rest the servo's speed, alpha (F - F_target) / (k dt), is nearly zero, so
        # F is at the target: within 1e-4 (measured 3e-6; the ratio check allows a
        # residual motion of 1e-4 of the forces).
        assert s["measured_force"] == pytest.approx(s["target_force"], rel=1e-4), s
        length = (y1 - y0) if s["wall"] < 2 else (x1 - x0)
        assert s["target_force"] == pytest.approx(1e5 * length, rel=1e-12)
    # Equilibrium: the Love-Weber stress of the whole box is the walls' (measured
    # 0.4 % above: the box area is taken between the wall lines; 1 % allowed).
    st = RegionStress().compute(sim.positions, sim.contacts(), area=(x1 - x0) * (y1 - y0))
    assert st.tensor[0, 0] == pytest.approx(1e5, rel=0.01), st.tensor
    assert st.tensor[1, 1] == pytest.approx(1e5, rel=0.01), st.tensor


def test_save_and_load_continue_bit_for_bit_with_the_servos(packing, tmp_path) -> None:
    whole = servoed(packing, integral_steps=200.0)
    whole.run(3000)
    cut = servoed(packing, integral_steps=200.0)
    cut.run(1500)
    path = tmp_path / "state.h5"
    cut.save(path)
    back = pygranhet.Simulation.load(path)
    assert back.step_count == 1500 and len(back) == len(cut)
    assert [s["wall"] for s in back.wall_servos()] == [0, 1, 2, 3]
    back.run(1500)
    for name in ("positions", "velocities", "spins", "forces"):
        np.testing.assert_array_equal(getattr(back, name), getattr(whole, name), err_msg=name)
    for k, v in whole.walls().items():
        np.testing.assert_array_equal(back.walls()[k], v, err_msg=k)
    assert back.wall_servos() == whole.wall_servos()
    assert back.time == whole.time and back.dt == whole.dt
    # The file is kept unless told.
    with pytest.raises(pygranhet.FileError, match=r"exists; refusing .*\(pass force=True\)"):
        back.save(path)
    back.save(path, force=True)
    assert pygranhet.Simulation.load(path).step_count == 3000


def test_a_runs_last_state_loads_as_a_simulation(tmp_path) -> None:
    out = tmp_path / "run.h5"
    keys = {"specimen.width": 0.05, "specimen.height": 0.07, "test.final_strain": 0.002}
    s = pygranhet.biaxial(out, overrides=keys, progress=False)
    sim = pygranhet.Simulation.load(out)
    assert len(sim) == s["particles"] and sim.step_count == s["steps"]
    assert sim.walls()["point"].shape == (4, 2) and sim.wall_servos() == []
    sim.run(10)
    assert sim.step_count == s["steps"] + 10


def test_bad_servo_and_file_arguments_say_what_to_pass(packing, tmp_path) -> None:
    sim = pygranhet.Simulation(packing.positions, packing.radii, walls=box_walls(packing.box))
    with pytest.raises(ValueError, match="exactly one of `stress`"):
        sim.set_wall_servo(0, stress=1e5, force=10.0, max_speed=0.1)
    with pytest.raises(ValueError, match="exactly one of `length`"):
        sim.set_wall_servo(0, stress=1e5, max_speed=0.1)
    with pytest.raises(ValueError, match="needs neither"):
        sim.set_wall_servo(0, force=1.0, length=0.1, max_speed=0.1)
    with pytest.raises(pygranhet.SceneError, match="`between`.*face each other"):
        sim.set_wall_servo(0, stress=1e5, between=(1, 2), max_speed=0.1)
    with pytest.raises(pygranhet.SceneError, match="`alpha` = 0"):
        sim.set_wall_servo(0, force=1.0, alpha=0.0, max_speed=0.1)
    with pytest.raises(pygranhet.SceneError, match="`max_speed` = -1"):
        sim.set_wall_servo(0, force=1.0, max_speed=-1.0)
    with pytest.raises(pygranhet.SceneError, match="wall.*7"):
        sim.set_wall_servo(7, force=1.0, max_speed=0.1)
    with pytest.raises(TypeError, match="`between` must be two wall indices"):
        sim.set_wall_servo(0, stress=1e5, between=3, max_speed=0.1)
    with pytest.raises(ValueError, match="`force` must be a finite number"):
        sim.set_wall_servo(0, force=float("nan"), max_speed=0.1)
    sim.set_wall_servo(0, force=1.0, max_speed=0.1)
    with pytest.raises(ValueError, match=r"wall 0 is servo-controlled.*clear_wall_servo\(0\)"):
        sim.set_wall_velocity(0, (0.1, 0.0))
    sim.clear_wall_servo(0)
    sim.set_wall_velocity(0, (0.1, 0.0))
    with pytest.raises(ValueError, match=r"wall 0 has no servo"):
        sim.clear_wall_servo(0)
    with pytest.raises(pygranhet.FileError, match="does not exist"):
        pygranhet.Simulation.load(tmp_path / "none.h5")
    other = tmp_path / "other.h5"
    import h5py

    with h5py.File(other, "w") as f:
        f.attrs["format"] = "something-else"
    with pytest.raises(pygranhet.FileError, match="`something-else` file, not a saved simulation"):
        pygranhet.Simulation.load(other)
