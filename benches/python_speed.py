"""Python at the engine's speed (issue 15): `pygranhet.biaxial` against `granhet run`,
and `pygranhet.Simulation.run` against the engine stepping the same packing from Rust
(`examples/step_dump.rs`), over specimen sizes and on 1 and 2 threads.

    python benches/python_speed.py                  # writes docs/python-speed.json
    python benches/python_speed.py --repeats 5 --sizes 300,1000,3000

Every pair is timed in alternated runs, best of `--repeats`, each in a fresh process
with `RAYON_NUM_THREADS` (Python) or `--threads` (the command) set:

- biaxial: the whole test (generation, consolidation, shearing to 0.3 % strain) of a
  scene of the paper's material in a box sized for about N disks; the command's own
  clock of the run (from creating the file to the summary) against the clock of the
  `pygranhet.biaxial` call with its tqdm bar on (to a pipe: stderr is not a terminal
  here), which takes the GIL back every 1000 steps for the bar and for Ctrl-C. The
  one-time import of tqdm is timed apart. Both files must hold the same time series.
- stepping: a random packing of N disks in its box (the specimen builders), written
  as a LAMMPS dump; `Simulation.run(steps)` against `step_dump DUMP STEPS DT`, timed
  around the steps alone; both must end on the same positions, bit for bit.

The machine is a VM whose speed drifts by 10-25 % between minutes: the alternation
and the best of several runs are what make a 5 % comparison meaningful.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release"
OUT = ROOT / "docs" / "python-speed.json"
R = 0.005
DT = 2e-6  # below the critical step of the paper's kn for these disks


def box_for(n: int) -> tuple[float, float]:
    """A width x 1.5 width box that holds about `n` disks of radius R at porosity 0.16."""
    w = math.sqrt(n * math.pi * R * R / (0.84 * 1.5))
    return round(w, 4), round(1.5 * w, 4)


def scene_text(n: int) -> str:
    w, h = box_for(n)
    return (
        f"seed = 1\n[specimen]\nwidth = {w}\nheight = {h}\n"
        "[test]\nfinal_strain = 0.003\n[output]\ncheckpoint_interval = 100000\n"
    )


PY_BIAXIAL = """
import sys, time, pygranhet
t = time.perf_counter()
import tqdm.auto  # once per process: timed apart, not part of a run
print("tqdm_import", time.perf_counter() - t)
t = time.perf_counter()
s = pygranhet.biaxial(sys.argv[1], scene=sys.argv[2], force=True, progress=True)
print("seconds", time.perf_counter() - t, "steps", s["steps"], "particles", s["particles"])
"""

PY_STEP = """
import sys, time, numpy as np, pygranhet
frame = pygranhet.read_lammps_dump(sys.argv[1])[-1]
(x0, x1), (y0, y1) = frame["box"][0], frame["box"][1]
walls = [((x0, 0.0), (1.0, 0.0)), ((x1, 0.0), (-1.0, 0.0)),
         ((0.0, y0), (0.0, 1.0)), ((0.0, y1), (0.0, -1.0))]
sim = pygranhet.Simulation(frame["positions"], frame["radii"], walls=walls, dt=float(sys.argv[3]))
t = time.perf_counter()
sim.run(int(sys.argv[2]))
secs = time.perf_counter() - t
h = 0xCBF29CE484222325
for b in np.ascontiguousarray(sim.positions).astype("<f8").tobytes():
    h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
print("seconds", secs)
print("hash", format(h, "016x"))
"""


def run(cmd: list[str], threads: int) -> str:
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
    return done.stdout


def field(out: str, name: str) -> str:
    for line in out.splitlines():
        parts = line.split()
        if name in parts:
            return parts[parts.index(name) + 1]
    raise SystemExit(f"no `{name}` in:\n{out}")


def write_dump(path: Path, n: int) -> None:
    from pygranhet import specimens

    w, h = box_for(n)
    p = specimens.random(w, h, seed=1)
    (x0, y0), (x1, y1) = p.box
    lines = ["ITEM: TIMESTEP", "0", "ITEM: NUMBER OF ATOMS", str(p.radii.size),
             "ITEM: BOX BOUNDS ff ff pp", f"{x0!r} {x1!r}", f"{y0!r} {y1!r}", "-0.5 0.5",
             "ITEM: ATOMS id x y radius"]  # fmt: skip
    for k, ((x, y), r) in enumerate(zip(p.positions.tolist(), p.radii.tolist(), strict=True)):
        lines.append(f"{k + 1} {x!r} {y!r} {r!r}")
    path.write_text("\n".join(lines) + "\n")


def biaxial_pair(n: int, threads: int, repeats: int, tmp: Path) -> dict:
    scene = tmp / f"scene-{n}.toml"
    scene.write_text(scene_text(n))
    cli_out, py_out = tmp / f"cli-{n}.h5", tmp / f"py-{n}.h5"
    cli, py = [], []
    steps = particles = None
    imports = []
    for _ in range(repeats):
        out = run([str(BIN / "granhet"), "--threads", str(threads), "run", str(scene), "-o",
                   str(cli_out), "--force"], threads)  # fmt: skip
        # The command's own clock, from its start of the run (file created) to the
        # summary, as the Python call's: steps x disks / (particle-steps/s), which
        # it prints to four digits.
        line = next(x for x in out.splitlines() if x.startswith("wall clock"))
        rate = float(line.split("(")[1].split()[0])
        total = next(x for x in out.splitlines() if x.startswith("steps "))
        n_steps, n_disks = int(total.split()[1]), int(total.split(",")[1].split()[0])
        cli.append(n_steps * n_disks / rate)
        out = run([sys.executable, "-c", PY_BIAXIAL, str(py_out), str(scene)], threads)
        py.append(float(field(out, "seconds")))
        imports.append(float(field(out, "tqdm_import")))
        steps, particles = int(field(out, "steps")), int(field(out, "particles"))
    import numpy as np

    import pygranhet

    a, b = pygranhet.open(cli_out).timeseries, pygranhet.open(py_out).timeseries
    same = all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    return {
        "what": "biaxial", "disks": particles, "threads": threads, "steps": steps,
        "cli_s": min(cli), "python_s": min(py), "ratio": min(py) / min(cli),
        "cli_all": cli, "python_all": py, "same_series": same,
        "tqdm_import_s": min(imports),
    }  # fmt: skip


def step_pair(n: int, threads: int, repeats: int, tmp: Path) -> dict:
    dump = tmp / f"packing-{n}.dump"
    if not dump.exists():
        write_dump(dump, n)
    steps = max(200, int(2e7 / n))
    rust, py, hashes = [], [], set()
    for _ in range(repeats):
        out = run([str(BIN / "examples" / "step_dump"), str(dump), str(steps), str(DT)], threads)
        rust.append(float(field(out, "seconds")))
        hashes.add(field(out, "hash"))
        out = run([sys.executable, "-c", PY_STEP, str(dump), str(steps), str(DT)], threads)
        py.append(float(field(out, "seconds")))
        hashes.add(field(out, "hash"))
    disks = sum(1 for _ in dump.read_text().splitlines()) - 9
    return {
        "what": "Simulation.run", "disks": disks, "threads": threads, "steps": steps,
        "rust_s": min(rust), "python_s": min(py), "ratio": min(py) / min(rust),
        "rust_all": rust, "python_all": py, "same_bits": len(hashes) == 1,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sizes", default="300,1000,3000")
    ap.add_argument("--step-sizes", default="300,1000,3000,10000,30000")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "--bin", "granhet", "--example",
                    "step_dump"], cwd=ROOT, check=True)  # fmt: skip
    records = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for threads in (1, 2):
            for n in [int(x) for x in a.sizes.split(",") if x]:
                records.append(biaxial_pair(n, threads, a.repeats, tmp))
                print(json.dumps({k: v for k, v in records[-1].items() if "_all" not in k}))
            for n in [int(x) for x in a.step_sizes.split(",") if x]:
                records.append(step_pair(n, threads, a.repeats, tmp))
                print(json.dumps({k: v for k, v in records[-1].items() if "_all" not in k}))
    a.out.write_text(json.dumps({"repeats": a.repeats, "records": records}, indent=1) + "\n")
    worst = max(r["ratio"] for r in records)
    print(f"worst Python / Rust ratio {worst:.3f}; wrote {a.out}")


if __name__ == "__main__":
    main()
