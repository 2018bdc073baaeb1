"""pygranhet.Simulation: the binding runs the engine, converts arrays, maps errors,
and rejects bad input by argument name."""

import numpy as np
import pytest

import pygranhet

R = 0.005


def hex_packing(n: int = 12, spacing: float = 0.0099, seed: int = 3):
    rng = np.random.default_rng(seed)
    row = spacing * np.sqrt(3) / 2
    pos = np.array(
        [
            [(i + 0.25 + 0.5 * (j % 2)) * spacing, (j + 0.5) * row]
            for j in range(n)
            for i in range(n)
        ]
    )
    pos += rng.uniform(-5e-5, 5e-5, pos.shape)
    box = (n * spacing, n * row)
    pos[:, 0] %= box[0]
    pos[:, 1] %= box[1]
    return pos, box


def test_floor_carries_the_weight_of_a_settled_disk():
    g = 9.81
    sim = pygranhet.Simulation(
        [[0.0, R]], [R], gravity=(0.0, -g), walls=[((0.0, 0.0), (0.0, 1.0))], local_damping=0.7
    )
    sim.run(20_000)
    mass = 2650.0 * np.pi * R**2
    # Local damping settles the disk to rest: the floor force is the weight to 1e-6.
    assert sim.wall_forces()[0, 1] == pytest.approx(-mass * g, rel=1e-6)
    assert sim.step_count == 20_000 and sim.time > 0


def test_undamped_packing_conserves_energy_and_arrays_come_back_by_id():
    pos, box = hex_packing()
    sim = pygranhet.Simulation(
        pos,
        np.full(len(pos), R),
        friction=0.0,
        local_damping=0.0,
        periodic_x=(0.0, box[0]),
        periodic_y=(0.0, box[1]),
        track_energy=True,
    )
    sim.run(1)
    e0 = sim.energy()["total"]
    sim.run(2000)
    # The Rust energy tests bound this packing's error by 1e-3 (energy.rs).
    assert abs(sim.energy()["total"] - e0) < 1e-3 * e0
    assert sim.positions.shape == (len(pos), 2) and sim.positions.dtype == np.float64
    np.testing.assert_array_equal(sim.radii, np.full(len(pos), R))
    assert 0 < sim.stats()["contacts"] <= 3 * len(pos)


def test_bad_shapes_and_types_name_the_argument():
    with pytest.raises(ValueError, match="`positions`"):
        pygranhet.Simulation(np.zeros((3, 3)), np.ones(3))
    with pytest.raises(ValueError, match="`radii`"):
        pygranhet.Simulation(np.zeros((3, 2)), np.ones(2))
    with pytest.raises(TypeError, match="`positions`"):
        pygranhet.Simulation([["a", "b"]], [1.0])
    with pytest.raises(ValueError, match="`velocities`"):
        pygranhet.Simulation([[0.0, 0.0]], [R], velocities=np.zeros((2, 2)))
    sim = pygranhet.Simulation([[0.0, 0.0]], [R])
    with pytest.raises(ValueError, match="`steps`"):
        sim.run(-1)


def test_engine_errors_map_to_granhet_errors():
    # Named by the Python argument, not the engine's scene key `material.kn`.
    with pytest.raises(pygranhet.SceneError, match="`kn` = -1"):
        pygranhet.Simulation([[0.0, 0.0]], [R], kn=-1.0)
    with pytest.raises(pygranhet.SceneError, match="particle 1: invalid `radius`"):
        pygranhet.Simulation([[0.0, 0.0], [1.0, 0.0]], [R, 0.0])
    assert issubclass(pygranhet.SimulationError, pygranhet.GranhetError)
    # Disks flying at each other with a fixed step that is fine while they are apart.
    sim = pygranhet.Simulation(
        [[0.0, 0.0], [2 * R + 4e-3, 0.0]],
        [R, R],
        velocities=[[50.0, 0.0], [-50.0, 0.0]],
        dt=1e-4,
        friction=0.0,
        local_damping=0.0,
    )
    with pytest.raises(pygranhet.SimulationError, match="overlap"):
        sim.run(100)


def test_the_lammps_contact_convention_is_selectable_and_differs_only_when_frictional():
    pos, box = hex_packing()
    rng = np.random.default_rng(5)
    vel = rng.uniform(-0.05, 0.05, pos.shape)

    def run(convention, friction):
        sim = pygranhet.Simulation(
            pos,
            np.full(len(pos), R),
            velocities=vel,
            friction=friction,
            local_damping=0.0,
            periodic_x=(0.0, box[0]),
            periodic_y=(0.0, box[1]),
            contact_convention=convention,
        )
        sim.run(300)
        return sim.positions

    # Without friction the lever arm does not enter: the same bits.
    np.testing.assert_array_equal(run("granhet", 0.0), run("lammps", 0.0))
    # With friction the two conventions part (the golden tests measure by how much).
    assert np.abs(run("granhet", 0.3) - run("lammps", 0.3)).max() > 0
    with pytest.raises(ValueError, match="contact_convention"):
        pygranhet.Simulation(pos, np.full(len(pos), R), contact_convention="pfc")


def test_simulation_defaults_are_the_engines():
    """`Simulation`'s defaults, in Python and in the binding, are the engine's own
    (`_native.simulation_defaults`, from `Material`, `Damping`, `TimeStep` and
    `Scene`): declared once, in Rust."""
    import inspect

    from pygranhet import _native, simulation

    py = inspect.signature(pygranhet.Simulation).parameters
    rs = inspect.signature(_native.Simulation).parameters
    assert simulation.DEFAULTS == _native.simulation_defaults()
    for name, value in simulation.DEFAULTS.items():
        assert py[name].default == value, name
        # pyo3's text signature shows a tuple default (gravity) as `...`.
        if rs[name].default is not Ellipsis:
            assert rs[name].default == value, name
    assert sum(rs[n].default is Ellipsis for n in simulation.DEFAULTS) == 1
    # SPEC's material and the paper's damping, as the documentation says.
    d = simulation.DEFAULTS
    assert (d["kn"], d["ks"], d["friction"], d["local_damping"]) == (5e9, 5e8, 0.3, 0.7)
