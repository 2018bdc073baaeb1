"""Writes the LAMMPS golden data of crates/dem-core/tests/lammps_golden.rs, once.

Two small dense periodic packings (hexagonal lattice of 16 x 14 = 224 disks at
spacing 0.0099 m, radii 0.005 m +-2 %, centres jittered by up to 1e-4 m, so every disk
overlaps its neighbours; velocities uniform in [-1, 1] m/s per axis and spins in
[-200, 200] rad/s, so frictional contacts slide within the run) are written as LAMMPS
data files by `pygranhet.write_lammps_data` and run by LAMMPS (`lmp`) for 500 steps of
5e-6 s with `pair_style gran/hertz/history` (kn 5e9, kt 5e8, no damping; xmu 0 for
the frictionless case, 0.3 for the frictional one), `fix nve/sphere disc` and
`fix enforce2d`, dumping `id radius mass x y vx vy omegaz` at steps 0 and 500 with 17
significant digits (every double read back to its bits).

The masses and moments of inertia are granhet's: LAMMPS gives a sphere atom the mass
`4/3 pi r^3 rho` also in 2D, so the data files carry per atom the density
`rho = 3 rho_disk t / (4 r)` of a ball with the disk's mass (`rho_disk` 2650 kg/m^3,
thickness `t` 1 m; the dumps' `mass` column shows it, and the test checks it against
granhet's masses); `fix nve/sphere disc` integrates the spins with a disk's moment of
inertia `m r^2 / 2` instead of a ball's `2/5 m r^2`, granhet's. Nothing else differs:
no damping, no gravity, one fixed step.

Writes, in crates/dem-core/tests/data/lammps/: `NAME.data` (the LAMMPS input data),
`NAME.in` (the LAMMPS input script, headed by the LAMMPS version that ran it) and
`NAME.dump` (frames 0 and 500), for NAME in `frictionless`, `frictional`.

    python benches/lammps_golden.py            # needs `lmp` (Debian: apt-get install lammps)
    python benches/lammps_golden.py --out DIR  # somewhere else
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import pygranhet

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "crates" / "dem-core" / "tests" / "data" / "lammps"

NX, NY = 16, 14
SPACING = 0.0099
RADIUS = 0.005
RADIUS_SPREAD = 0.02
JITTER = 1e-4
SPEED = 1.0
SPIN = 200.0
DENSITY = 2650.0
THICKNESS = 1.0
KN, KT = 5e9, 5e8
DT = 5e-6
STEPS = 500
#: name -> (friction coefficient xmu, seed)
CASES = {"frictionless": (0.0, 1), "frictional": (0.3, 2)}


@dataclass(frozen=True)
class Packing:
    """Disks in a periodic box: centres (m), radii (m), velocities (m/s), spins
    (rad/s) and the box `((xlo, xhi), (ylo, yhi))` (m)."""

    positions: np.ndarray
    radii: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    box: tuple[tuple[float, float], tuple[float, float]]


def packing(seed: int) -> Packing:
    """The periodic packing of `seed`."""
    rng = np.random.default_rng(seed)
    dy = SPACING * np.sqrt(3.0) / 2.0
    i, j = np.meshgrid(np.arange(NX), np.arange(NY))
    x = (i + 0.5 * (j % 2)).ravel() * SPACING
    y = j.ravel() * dy
    lx, ly = NX * SPACING, NY * dy
    x = np.mod(x + rng.uniform(-JITTER, JITTER, x.size), lx)
    y = np.mod(y + rng.uniform(-JITTER, JITTER, y.size), ly)
    n = x.size
    return Packing(
        positions=np.column_stack([x, y]),
        radii=RADIUS * (1.0 + rng.uniform(-RADIUS_SPREAD, RADIUS_SPREAD, n)),
        velocities=rng.uniform(-SPEED, SPEED, (n, 2)),
        spins=rng.uniform(-SPIN, SPIN, n),
        box=((0.0, float(lx)), (0.0, float(ly))),
    )


def input_script(name: str, xmu: float, version: str) -> str:
    """The LAMMPS input of case `name`."""
    return f"""\
# {name}: written by benches/lammps_golden.py, run by {version}
# granhet's scene: density {DENSITY} kg/m^3, thickness {THICKNESS} m (see the script)
units si
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
read_data {name}.data
pair_style gran/hertz/history {KN:g} {KT:g} 0 0 {xmu:g} 0
pair_coeff * *
neighbor 0.001 bin
neigh_modify delay 0 every 1 check yes
fix 1 all nve/sphere disc
fix 2 all enforce2d
timestep {DT:g}
dump 1 all custom {STEPS} {name}.dump id radius mass x y vx vy omegaz
dump_modify 1 format float %.17g sort id
thermo_style custom step ke
thermo {STEPS}
run {STEPS}
"""


def lammps_version(lmp: str) -> str:
    """The banner line of `lmp`, e.g. `LAMMPS (29 Sep 2021 - Update 2)`."""
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            [lmp, "-log", "none"], input="", text=True, capture_output=True, cwd=d, check=True
        ).stdout
    m = re.search(r"^LAMMPS \(.*\)$", out, re.MULTILINE)
    if m is None:
        raise RuntimeError(f"no version banner in the output of {lmp}: {out[:200]!r}")
    return m.group(0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=OUT, help="output folder (%(default)s)")
    ap.add_argument("--lmp", default="lmp", help="the LAMMPS executable (%(default)s)")
    args = ap.parse_args()
    lmp = shutil.which(args.lmp)
    if lmp is None:
        raise SystemExit(f"`{args.lmp}` not found; on Debian: apt-get install lammps")
    version = lammps_version(lmp)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, (xmu, seed) in CASES.items():
        p = packing(seed)
        with tempfile.TemporaryDirectory() as d:
            work = Path(d)
            pygranhet.write_lammps_data(
                work / f"{name}.data",
                p.positions,
                p.radii,
                p.box,
                density=3.0 * DENSITY * THICKNESS / (4.0 * p.radii),
                velocities=p.velocities,
                spins=p.spins,
                title=f"granhet golden packing `{name}` (benches/lammps_golden.py, seed {seed})",
            )
            (work / f"{name}.in").write_text(input_script(name, xmu, version))
            subprocess.run(
                [lmp, "-in", f"{name}.in", "-log", "log.lammps", "-screen", "none"],
                cwd=work,
                check=True,
            )
            frames = pygranhet.read_lammps_dump(work / f"{name}.dump")
            steps = [f["timestep"] for f in frames]
            if steps != [0, STEPS]:
                raise RuntimeError(f"{name}: dump frames at steps {steps}, expected [0, {STEPS}]")
            for suffix in ("data", "in", "dump"):
                shutil.copy(work / f"{name}.{suffix}", args.out / f"{name}.{suffix}")
        moved = np.abs(frames[1]["positions"] - frames[0]["positions"])
        box = np.array([hi - lo for lo, hi in p.box])
        moved = np.minimum(moved, box - moved)
        print(
            f"{name}: {len(p.radii)} disks, largest displacement over the run "
            f"{moved.max():.3e} m, written to {args.out}"
        )
    print(version)


if __name__ == "__main__":
    main()
