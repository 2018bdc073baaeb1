"""Simulations in Python threads: several stepping at once give the bits of the same
runs one after another (the engine holds no global state and releases the GIL), and
Ctrl-C stops a run in a worker thread too, not only in the main one."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import pygranhet

R = 0.005


def packing(seed: int, n: int = 14):
    rng = np.random.default_rng(seed)
    spacing = 0.0099
    row = spacing * np.sqrt(3) / 2
    pos = np.array(
        [
            [(i + 0.25 + 0.5 * (j % 2)) * spacing, (j + 0.5) * row]
            for j in range(n)
            for i in range(n)
        ]
    )
    pos += rng.uniform(-5e-5, 5e-5, pos.shape)
    vel = rng.uniform(-0.05, 0.05, pos.shape)
    box = (n * spacing, n * row)
    return pos, vel, box


def make(seed: int) -> pygranhet.Simulation:
    pos, vel, box = packing(seed)
    return pygranhet.Simulation(
        pos,
        np.full(len(pos), R),
        velocities=vel,
        friction=0.3,
        periodic_x=(0.0, box[0]),
        periodic_y=(0.0, box[1]),
        seed=seed,
    )


def test_simulations_in_threads_give_the_bits_of_sequential_runs():
    steps = 3000
    sequential = []
    for seed in (1, 2, 3):
        sim = make(seed)
        sim.run(steps)
        sequential.append((sim.positions.tobytes(), sim.velocities.tobytes()))
    sims = [make(seed) for seed in (1, 2, 3)]
    threads = [threading.Thread(target=s.run, args=(steps,)) for s in sims]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k, s in enumerate(sims):
        assert s.step_count == steps
        assert (s.positions.tobytes(), s.velocities.tobytes()) == sequential[k], k


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to the own process")
def test_ctrl_c_stops_a_run_in_a_worker_thread():
    sim = make(4)
    outcome = {}

    def work():
        try:
            sim.run(50_000_000)  # hours: only an interrupt ends it
            outcome["ended"] = "finished"
        except KeyboardInterrupt as e:
            outcome["ended"] = f"interrupted: {e}"

    t = threading.Thread(target=work)
    t.start()
    time.sleep(0.5)
    with pytest.raises(KeyboardInterrupt):
        # What Ctrl-C does: SIGINT to the process; Python raises it in the main thread.
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)
    t.join(timeout=30)
    assert not t.is_alive(), "the worker did not stop"
    assert outcome["ended"].startswith("interrupted"), outcome
    # The steps done so far are kept, at a batch boundary.
    assert 0 < sim.step_count < 50_000_000 and sim.step_count % 500 == 0
