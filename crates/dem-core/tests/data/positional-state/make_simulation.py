"""Writes simulation.h5, a saved Simulation (frictional Hertz disks settling under
gravity in a box, with viscous damping and energy tracking), and simulation-values.toml,
the values granhet reported for it when it saved and the positions it reached 200 steps
later: the fixture of the reader of the positional layout of the state's scalars
(simulation format version 1, granhet 0.1.0). Run from this directory."""

import numpy as np

import pygranhet

rng = np.random.default_rng(3)
xs, ys = np.meshgrid(np.arange(8), np.arange(8))
positions = np.column_stack([0.0105 * xs.ravel() + 0.006, 0.0105 * ys.ravel() + 0.006])
positions += rng.uniform(-5e-4, 5e-4, positions.shape)
walls = [
    ((0.0, 0.0), (0.0, 1.0)),
    ((0.0, 0.09), (0.0, -1.0)),
    ((0.0, 0.0), (1.0, 0.0)),
    ((0.09, 0.0), (-1.0, 0.0)),
]
sim = pygranhet.Simulation(
    positions,
    np.full(len(positions), 0.005),
    velocities=rng.uniform(-0.2, 0.2, positions.shape),
    walls=walls,
    gravity=(0.0, -9.81),
    track_energy=True,
    local_damping=0.2,
    viscous_damping=1e3,
)
sim.run(3000)
sim.save("simulation.h5")
values = {"step": sim.step_count, "time": sim.time, "dt": sim.dt}
values.update({f"energy.{k}": v for k, v in sim.energy().items()})
values.update({f"stats.{k}": v for k, v in sim.stats().items()})
sim.run(200)
after = ", ".join(repr(float(x)) for x in sim.positions.ravel())
with open("simulation-values.toml", "w") as f:
    f.write("# What granhet 0.1.0 reported for simulation.h5 when it saved it.\n")
    for k, v in values.items():
        f.write(f'"{k}" = {v!r}\n')
    f.write(f'"positions_after_200" = [{after}]\n')
