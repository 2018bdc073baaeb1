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


def test_the_linear_model_bounces_as_its_damping_ratio_says():
    """Two disks under the linear spring–dashpot meet head on: they leave at
    exp(-pi beta / sqrt(1 - beta^2)) of their approach speed. The Rust tests hold it
    to 1e-2 at a step factor of 0.02 (tests/contact_models.rs); the same here."""
    beta = 0.3

    def bounce(**kw):
        sim = pygranhet.Simulation(
            [[-R - 1e-4, 0.0], [R + 1e-4, 0.0]],
            [R, R],
            velocities=[[0.5, 0.0], [-0.5, 0.0]],
            kn=1e6,
            ks=0.0,
            friction=0.0,
            local_damping=0.0,
            dt_factor=0.02,
            contact_model="linear",
            **kw,
        )
        sim.run(3000)
        v = sim.velocities
        return v[1, 0] - v[0, 0]

    expected = np.exp(-np.pi * beta / np.sqrt(1 - beta**2))
    assert bounce(normal_damping_ratio=beta) == pytest.approx(expected, rel=1e-2)
    # Undamped, the scheme returns the approach speed to 4e-4 (the Rust bound).
    assert bounce() == pytest.approx(1.0, rel=4e-4)
    with pytest.raises(ValueError, match="contact_model"):
        pygranhet.Simulation([[0.0, 0.0]], [R], contact_model="hooke")
    # Hertz's damping does not apply to the linear model: refused by its argument name.
    with pytest.raises(pygranhet.SceneError, match="`viscous_damping`"):
        pygranhet.Simulation([[0.0, 0.0]], [R], contact_model="linear", viscous_damping=1.0)
    with pytest.raises(pygranhet.SceneError, match="`normal_damping_ratio`"):
        pygranhet.Simulation([[0.0, 0.0]], [R], normal_damping_ratio=0.2)


def test_rolling_resistance_is_selectable_and_checked():
    """A disk rolling on a frictional floor stops under rolling resistance and rolls on
    without it; the rolling terms enter the energy balance; bad mappings and a
    frictionless scene are refused by name."""

    def roll(rolling):
        g, v0 = 9.81, 0.1
        sim = pygranhet.Simulation(
            [[0.0, R - 3.2e-6]],
            [R],
            velocities=[[v0, 0.0]],
            wall_friction=0.5,
            local_damping=0.0,
            gravity=(0.0, -g),
            walls=[((0.0, 0.0), (0.0, 1.0))],
            rolling=rolling,
            track_energy=True,
        )
        # Started sliding without spin: friction sets it rolling within a few ms.
        sim.run(4000)
        return sim

    resisted = roll({"stiffness": 1e5, "friction": 0.1, "damping": 50.0})
    free = roll(None)
    assert abs(resisted.velocities[0, 0]) < 1e-3 < free.velocities[0, 0]
    e = resisted.energy()
    assert e["dissipated_rolling"] > 0 and free.energy()["dissipated_rolling"] == 0
    with pytest.raises(ValueError, match="unknown"):
        pygranhet.Simulation([[0.0, 0.0]], [R], rolling={"stiffness": 1.0, "mu": 0.1})
    with pytest.raises(TypeError, match="rolling"):
        pygranhet.Simulation([[0.0, 0.0]], [R], rolling=(1.0, 0.0, 0.1))
    with pytest.raises(pygranhet.SceneError, match="`rolling`"):
        pygranhet.Simulation(
            [[0.0, 0.0]], [R], friction=0.0, rolling={"stiffness": 1e5, "friction": 0.1}
        )
