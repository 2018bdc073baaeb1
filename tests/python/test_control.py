"""Control of a Simulation from Python (issue 17): run until a condition, wall
velocities, the walls' state."""

from __future__ import annotations

import numpy as np
import pytest

import pygranhet
from pygranhet import specimens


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
