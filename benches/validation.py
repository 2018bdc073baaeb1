"""The quasi-static validation of the biaxial test (SPEC section 2, items 3-5): runs the
paper-size specimen under the default shearing and its variants with the `granhet`
command, then writes `docs/validation.md`, its plots (`docs/validation-*.png`) and
the measured figures (`docs/validation.json`).

    python benches/validation.py                   # every run missing from OUT, then the page
    python benches/validation.py --jobs 2          # two runs at once, one thread each (default)
    python benches/validation.py --render-only     # the page from the runs in OUT

Runs are cached in OUT (default `target/validation`) by name: delete a file to run it
again. A benchmark, not a test: the costs depend on the machine's load, the curves do
not (the runs are deterministic for any thread count).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
DOC = DOCS / "validation.md"
DATA = DOCS / "validation.json"
COMMAND = "python benches/validation.py"

# The default preset's inertial number and the quasi-static tolerances of SPEC
# section 2, item 3.
DEFAULT_I = 1e-4
GAP_LIMIT = 0.03
LATERAL_LIMIT = 0.01
# Shearing rows from this axial strain on enter the medians (SPEC: past 0.5 %).
FROM_STRAIN = 0.005
# Common strain grid of the curve comparisons.
GRID = np.linspace(0.005, 0.15, 291)
# Viscous normal damping of the viscous-only variant, 1/(m s): the largest round
# value the servo's loop gain allows (0.42 of the 0.5 limit; about 2 % of critical at
# the preset's overlaps). 5e6, 0.3 of critical, drives the servo unstable (gain 5.3).
VISCOUS = 4e5

# name -> (what it is, granhet arguments after `biaxial`). Every run is the paper-size
# specimen (7166 disks, 0.67 m x 1.0 m) of seed 1 unless its arguments say otherwise.
# The consolidation's servo cap comes from the preset's inertial number
# (`test.consolidation_inertial_number`), not from the shearing's rate, so every run at
# 1e-4 consolidation shears the very same specimen, bit for bit at the start of shearing,
# whatever its shearing rate; the `own_cons_*` runs consolidate at their shearing's rate,
# as every run did before that key existed, to measure what the specimen contributes.
D07 = ["--set", "test.shear_damping=0.7"]


def rep(k: int) -> list[str]:
    return ["--set", f"test.replicate={k}"]


def rate(i: str) -> list[str]:
    return ["--set", f"test.inertial_number={i}"]


def own_cons(i: str) -> list[str]:
    return rate(i) + ["--set", f"test.consolidation_inertial_number={i}"]


RUNS: dict[str, tuple[str, list[str]]] = {
    "default": ("the default preset (mean-flow damping 0.1, I = 1e-4)", []),
    "rep1": ("rounding replicate 1", rep(1)),
    "rep2": ("rounding replicate 2", rep(2)),
    "rep3": ("rounding replicate 3", rep(3)),
    "rate_third": ("a third of the rate (I = 3e-5)", rate("3e-5")),
    "rate_tenth": ("a tenth of the rate (I = 1e-5)", rate("1e-5")),
    "tenth_rep1": ("a tenth of the rate, rounding replicate 1", rate("1e-5") + rep(1)),
    "tenth_rep2": ("a tenth of the rate, rounding replicate 2", rate("1e-5") + rep(2)),
    "rate_3x": ("three times the rate (I = 3e-4)", rate("3e-4")),
    "rate_10x": ("ten times the rate (I = 1e-3, the fast preset's)", rate("1e-3")),
    "rate_10x_noramp": (
        "ten times the rate, no smooth start",
        rate("1e-3") + ["--set", "test.ramp_strain=0"],
    ),
    "damp_07": ("mean-flow local damping 0.7 (the previous default)", D07),
    "damp_03": ("mean-flow local damping 0.3", ["--set", "test.shear_damping=0.3"]),
    "damp_07_rep1": ("mean-flow damping 0.7, rounding replicate 1", D07 + rep(1)),
    "damp_07_rep2": ("mean-flow damping 0.7, rounding replicate 2", D07 + rep(2)),
    "damp_07_rep3": ("mean-flow damping 0.7, rounding replicate 3", D07 + rep(3)),
    "damp_07_tenth": ("mean-flow damping 0.7 at a tenth of the rate", D07 + rate("1e-5")),
    "damp_none": ("no damping while shearing", ["--set", "test.shear_damping=0"]),
    "damp_visc": (
        f"viscous normal damping {VISCOUS:g} only",
        ["--set", "test.shear_damping=0", "--set", f"test.shear_viscous_damping={VISCOUS:g}"],
    ),
    "damp_visc_tenth": (
        f"viscous normal damping {VISCOUS:g} only, at a tenth of the rate",
        ["--set", "test.shear_damping=0", "--set", f"test.shear_viscous_damping={VISCOUS:g}"]
        + rate("1e-5"),
    ),
    "damp_abs": (
        "absolute-velocity local damping 0.7 (Cundall)",
        D07 + ["--set", "test.shear_damping_frame=absolute"],
    ),
    "own_cons_tenth": (
        "a tenth of the rate, consolidated at that rate too",
        own_cons("1e-5"),
    ),
    "own_cons_07_tenth": (
        "damping 0.7 at a tenth of the rate, consolidated at that rate too",
        D07 + own_cons("1e-5"),
    ),
    "own_cons_07_tenth_rep1": (
        "damping 0.7 at a tenth of the rate, consolidated at that rate, replicate 1",
        D07 + own_cons("1e-5") + rep(1),
    ),
    "own_cons_07_tenth_rep2": (
        "damping 0.7 at a tenth of the rate, consolidated at that rate, replicate 2",
        D07 + own_cons("1e-5") + rep(2),
    ),
    "own_cons_none_tenth": (
        "no shearing damping at a tenth of the rate, consolidated at that rate",
        ["--set", "test.shear_damping=0"] + own_cons("1e-5"),
    ),
    "ramp_none": ("no smooth start", ["--set", "test.ramp_strain=0"]),
    "thick_d": ("thickness d (0.01 m): the rigid limit", ["--set", "material.thickness=0.01"]),
    # The rigid limit "validated the same way" (issue 12): its own rounding replicates
    # and a tenth of its rate (about 7.4 million shearing steps; resumable from its
    # checkpoints with `granhet resume`).
    "thick_d_rep1": (
        "thickness d, rounding replicate 1",
        ["--set", "material.thickness=0.01"] + rep(1),
    ),
    "thick_d_rep2": (
        "thickness d, rounding replicate 2",
        ["--set", "material.thickness=0.01"] + rep(2),
    ),
    "thick_d_tenth": (
        "thickness d at a tenth of the rate (I = 1e-5)",
        ["--set", "material.thickness=0.01"] + rate("1e-5"),
    ),
    "thick_d_d07": (
        "thickness d, mean-flow damping 0.7",
        ["--set", "material.thickness=0.01"] + D07,
    ),
    "thick_d_none": (
        "thickness d, no shearing damping",
        ["--set", "material.thickness=0.01", "--set", "test.shear_damping=0"],
    ),
    "thick_d_3x": (
        "thickness d at three times the rate",
        ["--set", "material.thickness=0.01"] + rate("3e-4"),
    ),
    **{
        f"spec_{x}": (f"specimen {x.upper()} (seed {k}), the default preset", ["--seed", str(k)])
        for k, x in ((2, "b"), (3, "c"), (4, "d"))
    },
    **{
        f"thick_d_{x}": (
            f"specimen {x.upper()} (seed {k}) at thickness d",
            ["--seed", str(k), "--set", "material.thickness=0.01"],
        )
        for k, x in ((2, "b"), (3, "c"), (4, "d"))
    },
    "old_default": (
        "the previous default (I = 1e-3, absolute damping, no ramp, servo cap 1)",
        D07
        + own_cons("1e-3")
        + [
            "--set",
            "test.shear_damping_frame=absolute",
            "--set",
            "test.ramp_strain=0",
            "--set",
            "test.shear_servo_cap=1",
            "--set",
            "test.interior_margin=0.1",
        ],
    ),
}
REPLICATES = ["default", "rep1", "rep2", "rep3"]
# Ensembles of rounding replicates, compared replicate against replicate: a
# difference between two ensembles larger than the scatter inside each is a
# systematic effect of what differs between them, not chaos.
ENSEMBLES: dict[str, tuple[str, list[str]]] = {
    "default": ("the default preset: mean-flow damping 0.1, I = 1e-4", REPLICATES),
    "tenth": (
        "a tenth of the rate: damping 0.1, I = 1e-5",
        ["rate_tenth", "tenth_rep1", "tenth_rep2"],
    ),
    "d07": (
        "mean-flow damping 0.7, I = 1e-4",
        ["damp_07", "damp_07_rep1", "damp_07_rep2", "damp_07_rep3"],
    ),
    "d07_tenth": ("mean-flow damping 0.7, I = 1e-5", ["damp_07_tenth"]),
    "own_cons_tenth": ("damping 0.1, I = 1e-5, consolidated at 1e-5", ["own_cons_tenth"]),
    "own_cons_07_tenth": (
        "damping 0.7, I = 1e-5, consolidated at 1e-5",
        ["own_cons_07_tenth", "own_cons_07_tenth_rep1", "own_cons_07_tenth_rep2"],
    ),
    "none": ("no shearing damping, I = 1e-4", ["damp_none"]),
    "visc": (f"viscous normal damping {VISCOUS:g} only, I = 1e-4", ["damp_visc"]),
    "visc_tenth": (f"viscous normal damping {VISCOUS:g} only, I = 1e-5", ["damp_visc_tenth"]),
    "own_cons_none_tenth": (
        "no shearing damping, I = 1e-5, consolidated at 1e-5",
        ["own_cons_none_tenth"],
    ),
}
# Specimens B-D of the paper at both thicknesses (A is `default` and `thick_d`).
SPECIMENS_BD = ["spec_b", "spec_c", "spec_d"]
THICK_BD = ["thick_d_b", "thick_d_c", "thick_d_d"]
# The shearing damping variants of criterion (c), the default's own first.
DAMPING_VARIANTS = ["default", "damp_07", "damp_03", "damp_none", "damp_visc", "damp_abs"]
# ensemble -> the ensemble it differs from in one thing only (rate, damping or the
# consolidation's rate).
PAIRS = {
    "tenth": "default",
    "d07": "default",
    "d07_tenth": "d07",
    "own_cons_tenth": "tenth",
    "own_cons_07_tenth": "d07_tenth",
    "own_cons_none_tenth": "none",
    "visc_tenth": "visc",
}
# Strains at which ensembles are compared point by point.
ENSEMBLE_STRAINS = (0.02, 0.05, 0.10)


# --------------------------------------------------------------------------------------
# Running


def run_one(binary: Path, out: Path, name: str, threads: int) -> None:
    h5 = out / f"{name}.h5"
    if h5.exists():
        return
    args = [str(binary), "--threads", str(threads), "biaxial", "-o", str(h5), "--force"]
    args += RUNS[name][1]
    log = out / f"{name}.log"
    t0 = time.monotonic()
    with open(log, "w") as f:
        r = subprocess.run(args, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise SystemExit(f"{name} failed ({r.returncode}); see {log}")
    print(f"{name}: {time.monotonic() - t0:.0f} s", file=sys.stderr)


def frozen_binary(granhet: Path, out: Path) -> Path:
    """`out/granhet`: a copy of the binary made once, so a rebuild during the runs
    cannot mix two binaries in one cache."""
    if not granhet.exists():
        raise SystemExit(f"{granhet} not found: cargo build --release --bin granhet")
    out.mkdir(parents=True, exist_ok=True)
    frozen = out / "granhet"
    if not frozen.exists():
        shutil.copy2(granhet, frozen)
    return frozen


def run_all(binary: Path, out: Path, jobs: int, names: list[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    threads = max(1, (os.cpu_count() or 2) // jobs)
    # Longest first, so the pool ends together.
    order = sorted(names, key=lambda n: ("tenth" not in n, "thick" not in n, n))
    with ThreadPoolExecutor(jobs) as pool:
        list(pool.map(lambda n: run_one(binary, out, n, threads), order))


# --------------------------------------------------------------------------------------
# Reading


def series(out: Path, name: str) -> dict:
    with h5py.File(out / f"{name}.h5", "r") as f:
        ts = {k: f["timeseries"][k][:] for k in f["timeseries"]}
        scene = f.attrs["scene"]
        scene = scene.decode() if isinstance(scene, bytes) else str(scene)
    shear = ts["phase"] >= 4
    s = {k: v[shear] for k, v in ts.items()}
    log = (out / f"{name}.log").read_text()
    m = re.search(r"wall clock\s+([0-9.]+) s", log)
    s["seconds"] = float(m.group(1)) if m else float("nan")
    s["steps"] = int(ts["step"][-1])
    s["shear_steps"] = int(s["step"][-1] - s["step"][0])
    s["scene"] = scene
    return s


def on_grid(s: dict, key: str = "q") -> np.ndarray:
    e, v = s["axial_strain"], s[key]
    order = np.argsort(e, kind="stable")
    return np.interp(GRID, e[order], v[order])


def mean_q(curve: np.ndarray) -> float:
    """The level of a curve on GRID: its mean over 0.5-15 % axial strain."""
    return float(np.trapezoid(curve, GRID) / (GRID[-1] - GRID[0]))


def figures(s: dict) -> dict:
    e = s["axial_strain"]
    past = e > FROM_STRAIN
    q, qi = s["q"][past], s["q_interior"][past]
    rel = (q - qi) / qi
    lat = np.abs(s["sigma_lateral"][e > 0.002] / 300e3 - 1.0)
    # The series hold the shearing's rows: the first is the start of shearing.
    first = 0
    return {
        "gap_median": float(np.median(rel)),
        "gap_abs_median": float(np.median(np.abs(rel))),
        "gap_early": float(
            np.median(((s["q"] - s["q_interior"]) / s["q_interior"])[(e > 0.001) & (e < 0.01)])
        ),
        "lateral_median": float(np.median(lat)),
        "lateral_p95": float(np.percentile(lat, 95)),
        "lateral_max": float(lat.max()),
        "peak_q": float(s["q"].max()),
        "peak_strain": float(e[s["q"].argmax()]),
        "q_at": {f"{x:g}": float(np.interp(x, e, s["q"])) for x in (0.002, 0.01, 0.05, 0.1, 0.15)},
        "qi_at": {
            f"{x:g}": float(np.interp(x, e, s["q_interior"]))
            for x in (0.002, 0.01, 0.05, 0.1, 0.15)
        },
        "ev_final": float(s["volumetric_strain"][-1]),
        "ev_max": float(s["volumetric_strain"].max()),
        "overlap_mean": float(s["overlap_mean"][first]),
        "overlap_max": float(s["overlap_max"][first]),
        "porosity": float(s["porosity"][first]),
        "mech_coordination": float(s["mechanical_coordination"][first]),
        "seconds": s["seconds"],
        "steps": s["steps"],
        "shear_steps": s["shear_steps"],
        "rows": int(len(e)),
    }


def heterogeneity(out: Path, name: str) -> dict:
    """Mean degrees at the start of shearing (the snapshot at axial strain 0)."""
    import pygranhet
    from pygranhet.analysis import Heterogeneity

    run = pygranhet.open(str(out / f"{name}.h5"))
    snaps = run.shear_snapshots()
    s = snaps[0]
    h = Heterogeneity().compute(s.positions, s.radii, box=run.box(s))
    return {"mean_h_r": float(h.mean_h_r), "mean_h_t": float(h.mean_h_t)}


def first_peak(s: dict, min_prominence: float) -> dict:
    """SPEC section 5's first peak on the rows by strain (0.02 %) of the shearing."""
    from pygranhet.analysis import FirstPeak

    p = FirstPeak(min_prominence=min_prominence, strain_step=2e-4).compute(
        s["axial_strain"], s["q"], volumetric=s["volumetric_strain"], sliding=s["sliding_fraction"]
    )

    def mk(m):
        return None if m is None else {"strain": float(m["strain"]), "value": float(m["value"])}

    first = p.first
    return {
        "first": None
        if first is None
        else {
            "strain": float(first["strain"]),
            "stress": float(first["stress"]),
            "drop": float(first["drop"]),
        },
        "global": {"strain": float(p.global_strain), "stress": float(p.global_stress)},
        "threshold": float(p.threshold),
        "dilatancy_onset": mk(p.dilatancy_onset),
        "max_dilatancy_rate": mk(p.max_dilatancy_rate),
        "sliding_jump": mk(p.sliding_jump),
    }


def analyse(out: Path) -> dict:
    data = {n: series(out, n) for n in RUNS if (out / f"{n}.h5").exists()}
    res: dict = {"runs": {}, "descriptions": {n: RUNS[n][0] for n in data}}
    for n, s in data.items():
        res["runs"][n] = figures(s)
    reps = [on_grid(data[n]) for n in REPLICATES if n in data]
    spread = np.ptp(np.array(reps), axis=0)
    ref = np.mean(reps, axis=0)
    levels = [mean_q(c) for c in reps]
    res["replicate_spread"] = {
        "n": len(reps),
        "max": float(np.max(spread)),
        "median": float(np.median(spread)),
        "relative_median": float(np.median(spread / ref)),
        "mean_q": float(np.mean(levels)),
        "mean_q_range": float(np.ptp(levels)),
    }
    # Each run against the replicates' mean: the median and largest difference on the
    # grid, the fraction of the grid where it lies inside the replicates' own range
    # (widened to the run's side), and the shift of the curve's level (mean q).
    lo, hi = np.min(reps, axis=0), np.max(reps, axis=0)
    for n, s in data.items():
        c = on_grid(s)
        d = np.abs(c - ref)
        x = res["runs"][n]
        x["dev_max"] = float(d.max())
        x["dev_median"] = float(np.median(d))
        x["dev_relative_median"] = float(np.median(d / ref))
        x["inside_spread"] = float(np.mean((c >= lo) & (c <= hi)))
        x["mean_q"] = mean_q(c)
        x["mean_q_shift"] = x["mean_q"] / res["replicate_spread"]["mean_q"] - 1.0
    # SPEC section 5: above the spread of the replicates; the largest difference
    # between two replicates at one strain is the largest drop chaos alone makes.
    threshold = res["replicate_spread"]["max"]
    res["peak_threshold"] = threshold
    for n, s in data.items():
        res["runs"][n]["peak"] = first_peak(s, threshold)
    # The global maximum of the replicates, with its scatter (SPEC section 5: peaks
    # reported with an uncertainty from replicates).
    g = np.array(
        [
            [r["peak"]["global"]["strain"], r["peak"]["global"]["stress"]]
            for n, r in res["runs"].items()
            if n in REPLICATES
        ]
    )
    res["replicate_global_peak"] = {
        "n": int(len(g)),
        "strain_mean": float(g[:, 0].mean()),
        "strain_std": float(g[:, 0].std(ddof=1)),
        "stress_mean": float(g[:, 1].mean()),
        "stress_std": float(g[:, 1].std(ddof=1)),
    }
    res["ensembles"] = ensembles(data)
    for n in ["default", "thick_d", "old_default", *SPECIMENS_BD, *THICK_BD]:
        if n in data:
            try:
                res["runs"][n]["heterogeneity"] = heterogeneity(out, n)
            except Exception as e:  # noqa: BLE001 - reported on the page
                res["runs"][n]["heterogeneity"] = {"error": str(e)}
    res["curves"] = {
        n: {
            "strain": data[n]["axial_strain"][
                :: max(1, len(data[n]["axial_strain"]) // 400)
            ].tolist(),
            "q": data[n]["q"][:: max(1, len(data[n]["q"]) // 400)].tolist(),
            "q_interior": data[n]["q_interior"][:: max(1, len(data[n]["q"]) // 400)].tolist(),
            "ev": data[n]["volumetric_strain"][:: max(1, len(data[n]["q"]) // 400)].tolist(),
        }
        for n in data
    }
    return res


# --------------------------------------------------------------------------------------
# The page


def fmt3(x):
    return "—" if x is None or not np.isfinite(x) else f"{x:.3f}"


def pct(x, d=1):
    return "—" if x is None or not np.isfinite(x) else f"{100 * x:.{d}f} %"


def kpa(x):
    return "—" if x is None or not np.isfinite(x) else f"{x / 1e3:.0f}"


def plots(res: dict) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = res["curves"]
    files = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(DOCS / name, dpi=100)
        plt.close(fig)
        files.append(name)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, n, title in [
        (axes[0], "old_default", "previous default"),
        (axes[1], "default", "default"),
    ]:
        if n in c:
            ax.plot(100 * np.array(c[n]["strain"]), np.array(c[n]["q"]) / 1e3, label="platens")
            ax.plot(
                100 * np.array(c[n]["strain"]), np.array(c[n]["q_interior"]) / 1e3, label="interior"
            )
        ax.set_title(title)
        ax.set_xlabel("axial strain (%)")
        ax.legend()
    axes[0].set_ylabel("q (kPa)")
    save(fig, "validation-wall-interior.png")

    def family(names, title, fname):
        fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
        for n in names:
            if n in c:
                e = 100 * np.array(c[n]["strain"])
                a.plot(e, np.array(c[n]["q"]) / 1e3, label=res["descriptions"][n], lw=1)
                b.plot(e, 100 * np.array(c[n]["ev"]), lw=1)
        a.set_xlabel("axial strain (%)")
        a.set_ylabel("q (kPa)")
        b.set_xlabel("axial strain (%)")
        b.set_ylabel("volumetric strain (%, compression +)")
        a.set_title(title)
        a.legend(fontsize=7)
        save(fig, fname)

    family(
        REPLICATES + ["rate_third", "rate_tenth", "rate_3x", "rate_10x"],
        "rate",
        "validation-rate.png",
    )
    family(
        DAMPING_VARIANTS,
        "shearing damping",
        "validation-damping.png",
    )
    family(["default", "ramp_none"], "smooth start", "validation-ramp.png")
    family(["default", "thick_d", "thick_d_3x"], "thickness", "validation-thickness.png")
    return files


def machine() -> str:
    cpu = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    today = datetime.date.today()
    return f"{os.cpu_count()} cores ({cpu}), {platform.system()}, commit {commit}, {today}"


def ensembles(data: dict) -> dict:
    """Each ensemble's mean curve, its members' range at each strain, their mean q
    and the specimen at the start of shearing; then each ensemble against the
    default's: the difference of the mean curves at ENSEMBLE_STRAINS, against the
    larger of the two ensembles' ranges there, and in mean q."""
    out: dict = {}
    for key, (what, names) in ENSEMBLES.items():
        names = [n for n in names if n in data]
        if not names:
            continue
        curves = np.array([on_grid(data[n]) for n in names])
        levels = [mean_q(c) for c in curves]
        out[key] = {
            "what": what,
            "members": names,
            "mean_q": float(np.mean(levels)),
            "mean_q_range": float(np.ptp(levels)),
            "at": {
                f"{e:g}": {
                    "q": float(np.interp(e, GRID, curves.mean(axis=0))),
                    "range": float(np.interp(e, GRID, np.ptp(curves, axis=0))),
                }
                for e in ENSEMBLE_STRAINS
            },
            # The series hold the shearing's rows: the first is its start.
            "porosity": float(data[names[0]]["porosity"][0]),
            "mech_coordination": float(data[names[0]]["mechanical_coordination"][0]),
        }

    def against(x: dict, base: dict) -> dict:
        """`x`'s mean curve less `base`'s, against the larger of their ranges."""
        return {
            "mean_q": x["mean_q"] - base["mean_q"],
            "mean_q_range": max(x["mean_q_range"], base["mean_q_range"]),
            "at": {
                e: {
                    "dq": x["at"][e]["q"] - base["at"][e]["q"],
                    "range": max(x["at"][e]["range"], base["at"][e]["range"]),
                }
                for e in x["at"]
            },
        }

    base = out.get("default")
    for key, x in out.items():
        if base is not None and key != "default":
            x["against_default"] = against(x, base)
    # Each ensemble against the one it differs from in a single thing.
    for key, base_key in PAIRS.items():
        if key in out and base_key in out:
            out[key]["against"] = {"base": base_key, **against(out[key], out[base_key])}
    return out


def ensemble_lines(res: dict) -> list[str]:
    """The page's section on replicate ensembles."""
    ens = res.get("ensembles", {})
    if "default" not in ens or "tenth" not in ens:
        return []
    out: list[str] = []
    w = out.append
    w("## Replicate against replicate: rate and damping as ensembles")
    w("")
    w(
        "One curve at another rate set against the default's replicates mixes a change "
        "of rate with a change of realisation. Here each setting is an ensemble of "
        "rounding replicates (`test.replicate`), and two ensembles are compared by "
        "their mean curves against the scatter inside each: a difference larger than "
        "both ensembles' ranges is a systematic effect, not chaos."
    )
    w("")

    def k1(v: float) -> str:
        return f"{v / 1e3:.1f}"

    rows = []
    for x in ens.values():
        one = len(x["members"]) == 1
        rows.append(
            [
                x["what"],
                str(len(x["members"])),
                k1(x["mean_q"]) + ("" if one else f" ± {k1(x['mean_q_range'] / 2)}"),
                *[
                    k1(x["at"][f"{e:g}"]["q"])
                    + ("" if one else f" (range {k1(x['at'][f'{e:g}']['range'])})")
                    for e in ENSEMBLE_STRAINS
                ],
                f"{x['porosity']:.4f}",
                f"{x['mech_coordination']:.3f}",
            ]
        )
    out += table(
        [
            "ensemble",
            "runs",
            "mean q, kPa (± half range)",
            *[f"q at {100 * e:g} %, kPa" for e in ENSEMBLE_STRAINS],
            "porosity at shear start",
            "mech. coordination",
        ],
        rows,
    )
    w("")

    def against(x: dict, label: str) -> str:
        parts = [f"mean q {x['mean_q'] / 1e3:+.1f} kPa (larger range {k1(x['mean_q_range'])})"]
        for e, d in x["at"].items():
            parts.append(
                f"at {100 * float(e):g} %: {d['dq'] / 1e3:+.1f} kPa (range {k1(d['range'])})"
            )
        return f"- {label}: " + "; ".join(parts) + "."

    labels = {
        "tenth": "(b) A tenth of the rate against the default (damping 0.1)",
        "d07": "(c) Mean-flow damping 0.7 against 0.1, both at I = 1e-4",
        "d07_tenth": "At damping 0.7, a tenth of the rate against I = 1e-4",
        "own_cons_tenth": "At damping 0.1 and I = 1e-5, consolidated at 1e-5 against at 1e-4",
        "own_cons_07_tenth": "At damping 0.7 and I = 1e-5, consolidated at 1e-5 against at 1e-4",
        "own_cons_none_tenth": "Without shearing damping, I = 1e-5 (consolidated there) "
        "against I = 1e-4",
    }
    for key, label in labels.items():
        if key in ens and "against" in ens[key]:
            w(against(ens[key]["against"], label))
    w("")

    def within(key: str) -> bool | None:
        if key not in ens or "against" not in ens[key]:
            return None
        a = ens[key]["against"]
        return abs(a["mean_q"]) <= a["mean_q_range"]

    def dq(key: str, e: str = "0.05") -> str:
        return f"{ens[key]['against']['at'][e]['dq'] / 1e3:+.1f} kPa"

    def dl(key: str) -> str:
        a = ens[key]["against"]
        return f"{a['mean_q'] / 1e3:+.1f} kPa (range {k1(a['mean_q_range'])})"

    reading = []
    b = within("tenth")
    if b is not None:
        reading.append(
            f"At the default damping 0.1 a tenth of the rate moves the level by {dl('tenth')}: "
            + ("within" if b else "outside")
            + f" the replicates' scatter, and q at 5 % by {dq('tenth')}; criterion (b) is "
            + ("met on the level." if b else "missed.")
        )
    c = within("d07")
    if c is not None:
        reading.append(
            f"Seven times the damping (0.7) moves the level by {dl('d07')}, "
            + ("within" if c else "outside")
            + f" the scatter (q at 5 % {dq('d07')}): the mean-flow damping leaves the "
            "level " + ("alone." if c else "changed.")
        )
    c7 = within("d07_tenth")
    if c7 is not None:
        reading.append(
            f"At 0.7 a tenth of the rate moves the level by {dl('d07_tenth')} and q at 5 % "
            f"by {dq('d07_tenth')}: "
            + (
                "converged in rate too."
                if c7
                else "not converged in rate, so a strong damping of the fluctuations still "
                "stiffens the hardening branch at I = 1e-4; that is why the default is 0.1, "
                "not the 0.7 of the generation."
            )
        )
    if within("own_cons_tenth") is not None or within("own_cons_07_tenth") is not None:
        parts = []
        for key, damp in (("own_cons_tenth", "0.1"), ("own_cons_07_tenth", "0.7")):
            if key in ens and "against" in ens[key]:
                parts.append(f"{dl(key)} in level and {dq(key)} at 5 % at damping {damp}")
        reading.append(
            "The consolidation is now the same at every shearing rate "
            "(`test.consolidation_inertial_number`, the preset's). Consolidated at the "
            "shearing's own rate, as before that key, a tenth of the rate starts from "
            f"porosity {ens['own_cons_tenth']['porosity']:.4f} against "
            f"{ens['default']['porosity']:.4f} and the specimen alone moves the curve by "
            + "; ".join(parts)
            + ": that part of the earlier rate effect was the specimen, not the shearing."
            if "own_cons_tenth" in ens
            else ""
        )
    if "none" in ens and "own_cons_none_tenth" in ens:
        n1, n10 = ens["none"], ens["own_cons_none_tenth"]
        reading.append(
            f"Without any shearing damping the curve does not converge with the rate: mean q "
            f"is {k1(n1['mean_q'])} kPa at I = 1e-4 and {k1(n10['mean_q'])} kPa at 1e-5 (q at "
            f"5 % {k1(n1['at']['0.05']['q'])} and {k1(n10['at']['0.05']['q'])}), against "
            f"{k1(ens['tenth']['at']['0.05']['q'])} for the damped ensemble at 1e-5"
            + (
                ", far beyond the "
                f"{abs(ens['own_cons_tenth']['against']['at']['0.05']['dq']) / 1e3:.1f} kPa "
                "the specimen accounts for"
                if "against" in ens.get("own_cons_tenth", {})
                else ""
            )
            + ". Undamped Hertz contacts are "
            "elastic: the energy a slip releases stays as vibration of the normal contacts, "
            "which friction does not take out, and it keeps rearranging the packing. A "
            "damping-free (or nearly free) shearing is therefore not quasi-static at these "
            "rates, and cannot be the reference that (c) compares against."
        )
    w("Reading: " + " ".join(x for x in reading if x))
    w("")
    return out


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def verdicts(res: dict) -> dict:
    """SPEC's three criteria and the lateral stress on the default preset."""
    r, sp = res["runs"], res["replicate_spread"]
    d = r["default"]
    v = {"a": abs(d["gap_median"]) <= GAP_LIMIT, "lateral": d["lateral_median"] <= LATERAL_LIMIT}
    ens = res.get("ensembles", {})

    def level(key: str) -> bool:
        a = ens[key]["against"]
        return abs(a["mean_q"]) <= a["mean_q_range"]

    # (b) and (c) on the level (mean q over 0.5-15 %): ensemble against ensemble where
    # both are ensembles, else one run against the replicates' range of levels.
    if "against" in ens.get("tenth", {}):
        v["b"] = level("tenth")
    elif "rate_tenth" in r:
        v["b"] = abs(r["rate_tenth"]["mean_q"] - sp["mean_q"]) <= sp["mean_q_range"]
    if "against" in ens.get("d07", {}):
        v["c_damp_07"] = level("d07")
    for n in DAMPING_VARIANTS[1:]:
        if n in r and f"c_{n}" not in v:
            v[f"c_{n}"] = abs(r[n]["mean_q"] - sp["mean_q"]) <= sp["mean_q_range"]
    return v


def render(res: dict, images: list[str], meta: dict) -> str:
    r = res["runs"]
    lines: list[str] = []
    w = lines.append
    w("# Validation: is the biaxial test quasi-static?")
    w("")
    w(
        f"Regenerated by `{COMMAND}` ({meta['machine']}; {meta['jobs']} runs at a time, "
        f"{meta['threads']} thread each, so the seconds below are one-thread costs on a "
        "shared machine). Every number is read from the runs' own HDF5 files by that "
        "script; the figures behind the page are in `docs/validation.json`."
    )
    w("")
    w(
        "SPEC section 2, item 3 calls a shearing quasi-static when, on the specimen "
        "itself (here the paper-size specimen A: 7166 disks, 0.67 m x 1.0 m, seed 1), "
        "(a) the platens' deviator equals the interior Love–Weber deviator within 3 % "
        "(median over the shearing past 0.5 % axial strain); (b) a tenth of the rate "
        "gives the same curve within the spread of replicates that differ only by "
        "rounding; (c) changing the shearing damping does not move it beyond that "
        "spread. The interior deviator (`q_interior`) is `sigma_yy` of the full-width "
        "slice between the platens less 3 mean diameters at each, minus `sigma_xx` of "
        "the full-height slice between the lateral walls less 3 diameters at each: in "
        "equilibrium every full-width cross-section carries the platen force, so only "
        "body force (damping, inertia) can separate the two."
    )
    w("")
    lines += meta.get("findings", "").splitlines()
    w("")
    lines += ensemble_lines(res)
    w("## Every run")
    w("")
    rows = []
    for n in RUNS:
        if n not in r:
            continue
        x = r[n]
        fp = x["peak"]["first"]
        rows.append(
            [
                f"`{n}`",
                res["descriptions"][n],
                pct(x["gap_median"]),
                pct(x["lateral_median"], 2),
                pct(x["lateral_p95"], 2),
                kpa(x["mean_q"]),
                pct(x["mean_q_shift"]),
                kpa(x["dev_median"]),
                f"{100 * x['inside_spread']:.0f} %",
                kpa(x["peak_q"]),
                pct(x["peak_strain"], 1),
                "none" if fp is None else f"{kpa(fp['stress'])} at {pct(fp['strain'], 2)}",
                pct(x["ev_final"], 2),
                pct(x["overlap_mean"], 2),
                pct(x["overlap_max"], 2),
                f"{x['steps']:,}",
                f"{x['seconds']:.0f}",
            ]
        )
    lines += table(
        [
            "run",
            "what",
            "(a) gap",
            "lateral error, median",
            "lateral, 95th pct",
            "mean q (kPa)",
            "against replicates",
            "median \\|dq\\| (kPa)",
            "inside replicate range",
            "peak q (kPa)",
            "at",
            "first peak",
            "eps_v at 15 %",
            "overlap / d, mean",
            "max",
            "steps",
            "s",
        ],
        rows,
    )
    w("")
    w(
        "Columns: (a) gap is the median of `(q - q_interior) / q_interior` past 0.5 % "
        "strain; the lateral error is `|sigma_lateral / 300 kPa - 1|` past 0.2 %; mean q "
        "is the curve's mean over 0.5-15 % strain, and its shift is against the mean of "
        "the four replicates (`default`, `rep1`-`rep3`); median |dq| is the median over "
        "that range of the distance to the replicates' mean curve, and the next column "
        "the fraction of the range where the curve lies between the lowest and highest "
        "replicate; the first peak is SPEC section 5's (below); eps_v is compression "
        "positive; overlaps are at the start of shearing; steps count the whole run, "
        "generation included."
    )
    w("")
    for img in images:
        w(f"![{img}]({img})")
        w("")
    return "\n".join(lines) + "\n"


def findings(res: dict) -> str:
    """The page's reading of the figures: every number from `res`."""
    r, sp = res["runs"], res["replicate_spread"]
    d = r["default"]
    v = verdicts(res)
    ok = {True: "**met**", False: "**missed**"}
    out: list[str] = []
    w = out.append

    def shift(n):
        x = r[n]
        return f"{pct(x['mean_q_shift'])} ({kpa(x['mean_q'])} kPa)"

    w("## Verdict on the default preset")
    w("")
    w(
        f"- (a) wall against interior: median gap {pct(d['gap_median'])} past 0.5 % strain "
        f"(limit 3 %): {ok[v['a']]}. The previous default (`old_default`: inertial number "
        f"1e-3, absolute-velocity damping, sudden start) measures "
        f"{pct(r['old_default']['gap_median'])}"
        if "old_default" in r
        else f"- (a) wall against interior: median gap {pct(d['gap_median'])}: {ok[v['a']]}."
    )
    if "old_default" in r:
        o = r["old_default"]
        out[-1] += (
            f", its q {kpa(o['q_at']['0.002'])} kPa on the platens against "
            f"{kpa(o['qi_at']['0.002'])} kPa inside at 0.2 % strain; the default "
            f"{kpa(d['q_at']['0.002'])} against {kpa(d['qi_at']['0.002'])}."
        )
    w(
        f"- Replicates: the four curves that differ only by a 1e-12 d move of every disk "
        f"at the start of shearing span {kpa(sp['median'])} kPa on the median over "
        f"0.5-15 % strain and {kpa(sp['max'])} kPa at most; their mean q is "
        f"{kpa(sp['mean_q'])} kPa within a range of {sp['mean_q_range'] / 1e3:.1f} kPa "
        f"({pct(sp['mean_q_range'] / sp['mean_q'], 2)}). A rounding-size difference "
        "needs most of the shearing to grow into a different trajectory, so the spread "
        "is small early and largest late."
    )
    if "b" in v:
        ens = res.get("ensembles", {})
        if "against" in ens.get("tenth", {}):
            e = ens["tenth"]
            a = e["against"]
            w(
                f"- (b) a tenth of the rate (inertial number 1e-5), an ensemble of "
                f"{len(e['members'])} rounding replicates against the default's "
                f"{len(ens['default']['members'])}: mean q {a['mean_q'] / 1e3:+.1f} kPa "
                f"({pct(a['mean_q'] / ens['default']['mean_q'], 1)}) against the larger "
                f"ensemble range of mean q, {a['mean_q_range'] / 1e3:.1f} kPa: {ok[v['b']]} "
                "on the level. Point by point (below) the two ensembles differ by "
                + ", ".join(
                    f"{x['dq'] / 1e3:+.1f} kPa at {100 * float(k):g} % (range "
                    f"{x['range'] / 1e3:.1f})"
                    for k, x in a["at"].items()
                )
                + ": replicates that differ by rounding share their early trajectory, so "
                "their range is near zero early, and the hardening branch still moves by "
                "a few kPa with the rate."
            )
        else:
            w(f"- (b) a tenth of the rate: mean q {shift('rate_tenth')}: {ok[v['b']]}.")
    rates = [n for n in ("rate_10x", "rate_3x", "default", "rate_third", "rate_tenth") if n in r]
    slow = [abs(r[n]["mean_q_shift"]) for n in ("rate_third", "rate_tenth") if n in r]
    reach = sp["mean_q_range"] / sp["mean_q"]
    w(
        "- The rate series, mean q against the default's replicates: "
        + "; ".join(f"`{n}` {shift(n)}" for n in rates if n != "default")
        + ". The faster rates carry inertia and damping force on top of the contact stress"
        + (
            f"; below the default the level moves by at most {pct(max(slow), 1)}, "
            + ("within" if max(slow) <= reach else "beyond")
            + f" the replicates' own range ({pct(reach, 1)})."
            if slow
            else "."
        )
    )
    damp = [n for n in DAMPING_VARIANTS[1:] if n in r]
    w(
        "- (c) the shearing damping, mean q against the replicates': "
        + "; ".join(f"`{n}` ({res['descriptions'][n]}) {shift(n)}" for n in damp)
        + ". Within the replicates' range of mean q (ensemble against ensemble for 0.7): "
        + "; ".join(f"`{k[2:]}` {ok[v[k]]}" for k in v if k.startswith("c_"))
        + (
            "; the absolute-velocity damping moves the curve by "
            f"{pct(r['damp_abs']['mean_q_shift'])} and its gap is "
            f"{pct(r['damp_abs']['gap_median'])}: it is not a shearing "
            "damping for a quasi-static test."
            if "damp_abs" in r
            else "."
        )
    )
    # The variants that move the level: are they themselves converged in rate?
    ens = res.get("ensembles", {})
    conv, unconverged = [], []
    for key, base, what in (
        ("own_cons_none_tenth", "none", "without damping"),
        ("visc_tenth", "visc", "with viscous damping only"),
    ):
        if "against" in ens.get(key, {}):
            a = ens[key]["against"]
            off = ens[key]["mean_q"] - sp["mean_q"]
            conv.append(
                f"{what} mean q goes from {ens[base]['mean_q'] / 1e3:.1f} to "
                f"{ens[key]['mean_q'] / 1e3:.1f} kPa at a tenth of the rate "
                f"({a['mean_q'] / 1e3:+.1f} kPa, against the replicates' "
                f"{sp['mean_q_range'] / 1e3:.1f}), which is {off / 1e3:+.1f} kPa from the "
                "default's level, "
                + ("within" if abs(off) <= sp["mean_q_range"] else "beyond")
                + " their range"
            )
            unconverged.append(abs(a["mean_q"]) > sp["mean_q_range"])
    local = [v[k] for k in ("c_damp_07", "c_damp_03") if k in v]
    if conv:
        w(
            "  The local dampings of the mean flow (0.1-0.7) "
            + ("agree" if all(local) else "do not all agree")
            + " within the replicates' scatter. The weakly dissipative shearings (none, "
            "viscous only at about 2 % of critical), at the rate: "
            + "; ".join(conv)
            + (
                ". Neither is converged in rate, so neither is a quasi-static curve to "
                "compare with; among the shearings that meet (a) and (b), (c) "
                + ("holds." if all(local) else "is missed.")
                if all(unconverged)
                else ". At least one of them is converged in rate and still differs from "
                "the default beyond the scatter: (c) is missed for it."
            )
        )
    if "preset_time" in res:
        pt = res["preset_time"]
        w(
            f"- Cost: `granhet biaxial` (the default preset, start to finish, alone on "
            f"{pt['cores']} cores) took {pt['seconds']:.0f} s, best of 2 "
            f"({COMMAND} --time-preset), against the 45 s the issue asks: "
            + ("**met**." if pt["seconds"] <= 45 else "**missed**")
            + (
                ""
                if pt["seconds"] <= 45
                else f". Quasi-static costs steps: the shearing takes {d['shear_steps']:,} "
                f"of the run's {d['steps']:,} steps at inertial number 1e-4. The `fast` "
                "preset (inertial number 1e-3, factor 0.4) is the rate of `rate_10x` "
                f"above: {shift('rate_10x') if 'rate_10x' in r else '—'} in mean q and a "
                f"gap of {pct(r['rate_10x']['gap_median']) if 'rate_10x' in r else '—'} "
                "(at factor 0.2): "
                + (
                    "it keeps (a) but gives up (b), its level well above the "
                    "slower curves', for a tenth of the shearing steps."
                    if "rate_10x" in r and abs(r["rate_10x"]["gap_median"]) <= GAP_LIMIT
                    else "it gives up (a) and (b) for a tenth of the shearing steps."
                )
            )
        )
    w(
        f"- Lateral stress: within {pct(d['lateral_median'], 2)} of 300 kPa on the median "
        f"past 0.2 % strain ({pct(d['lateral_p95'], 2)} at the 95th percentile, "
        f"{pct(d['lateral_max'], 2)} at most): {ok[v['lateral']]} on the median."
    )
    w("")
    if "ramp_none" in r:
        n0 = r["ramp_none"]

        def at(n, key="q_at"):
            return kpa(r[n][key]["0.002"]) if n in r else "—"

        w("## The smooth start")
        w("")
        w(
            "q at 0.2 % axial strain on the platens against the interior (kPa): default "
            f"{at('default')} / {at('default', 'qi_at')}; no smooth start "
            f"{at('ramp_none')} / {at('ramp_none', 'qi_at')}; ten times the rate with the "
            f"start {at('rate_10x')} / {at('rate_10x', 'qi_at')} and without it "
            f"{at('rate_10x_noramp')} / {at('rate_10x_noramp', 'qi_at')}. At the default "
            "rate the platens move so slowly that the start does not show past 0.2 % "
            f"(gap {pct(d['gap_median'])} with it, {pct(n0['gap_median'])} without); at "
            "ten times the rate the platens load the specimen faster than a stress wave "
            "crosses it (about 17 ms over the 1 m column, estimated from the contact "
            "stiffness at 300 kPa: 1.8 % of strain at that rate, 0.18 % at the default), "
            "and the platens lead the interior whatever the start. The default ramp stays "
            "at 0.1 %: it removes the jump in platen speed and costs nothing measurable."
        )
        w("")

    def span_bd() -> str:
        """Mean h_r, peak and dilatancy of A-D at both thicknesses, where all ran."""
        soft, hard = ["default", *SPECIMENS_BD], ["thick_d", *THICK_BD]
        if not all(n in r and "mean_h_r" in r[n].get("heterogeneity", {}) for n in soft + hard):
            return ""

        def rng(names, f):
            v = [f(r[n]) for n in names]
            return min(v), max(v)

        def h(x):
            return x["heterogeneity"]["mean_h_r"]

        hs, hh = rng(soft, h), rng(hard, h)
        ps, ph = rng(soft, lambda x: x["peak_q"]), rng(hard, lambda x: x["peak_q"])
        es, eh = rng(soft, lambda x: x["ev_final"]), rng(hard, lambda x: x["ev_final"])
        return (
            f"; over specimens A-D, mean h_r is {hs[0]:.3f}-{hs[1]:.3f} at 1 m and "
            f"{hh[0]:.3f}-{hh[1]:.3f} at d, the peak q {kpa(ps[0])}-{kpa(ps[1])} and "
            f"{kpa(ph[0])}-{kpa(ph[1])} kPa, the volumetric strain at 15 % "
            f"{pct(es[0], 2)} to {pct(es[1], 2)} and {pct(eh[0], 2)} to {pct(eh[1], 2)}"
        )

    if "thick_d" in r:
        t = r["thick_d"]
        ht = d.get("heterogeneity", {})
        hd = t.get("heterogeneity", {})
        w("## Thickness: the soft paper regime and the rigid limit")
        w("")
        rows = []
        for n in ("default", *SPECIMENS_BD, "thick_d", *THICK_BD, "thick_d_3x"):
            if n not in r:
                continue
            x = r[n]
            h = x.get("heterogeneity", {})
            rows.append(
                [
                    f"`{n}`",
                    res["descriptions"][n],
                    pct(x["overlap_mean"], 2),
                    pct(x["overlap_max"], 2),
                    fmt3(h.get("mean_h_r")),
                    fmt3(h.get("mean_h_t")),
                    f"{x['porosity']:.4f}",
                    f"{x['mech_coordination']:.2f}",
                    pct(x["ev_max"], 2),
                    pct(x["ev_final"], 2),
                    f"{kpa(x['peak_q'])} at {pct(x['peak_strain'], 1)}",
                    pct(x["gap_median"]),
                    f"{x['steps']:,}",
                    f"{x['seconds']:.0f}",
                ]
            )
        out.extend(
            table(
                [
                    "run",
                    "what",
                    "overlap / d, mean",
                    "max",
                    "mean h_r",
                    "mean h_t",
                    "porosity",
                    "mech. coordination",
                    "largest contraction",
                    "eps_v at 15 %",
                    "peak q (kPa)",
                    "(a) gap",
                    "steps",
                    "s",
                ],
                rows,
            )
        )
        w("")
        w(
            f"With thickness 1 m (stress is force per metre, the LAMMPS and PFC 2D "
            f"convention) the paper's kn gives overlaps of {pct(d['overlap_mean'], 2)} of "
            f"d on the mean and {pct(d['overlap_max'], 2)} at most, and the dense specimen "
            f"contracts ({pct(d['ev_final'], 2)} volumetric strain at 15 %). With thickness "
            f"d the overlaps are {pct(t['overlap_mean'], 2)} and {pct(t['overlap_max'], 2)}, "
            f"the rigid limit the field expects; the specimen ends at {pct(t['ev_final'], 2)} "
            f"and peaks at {kpa(t['peak_q'])} kPa at {pct(t['peak_strain'], 1)} strain, for "
            f"{t['steps'] / d['steps']:.1f} times the steps. The paper's Table 1 (mean h_r "
            f"0.225-0.266) points to the soft regime: specimen A's mean h_r is "
            f"{ht.get('mean_h_r', float('nan')):.3f} at thickness 1 m and "
            f"{hd.get('mean_h_r', float('nan')):.3f} at d"
            + span_bd()
            + ". **Decision:** the paper preset "
            "keeps thickness 1 m, named the paper's soft regime, and reports its overlaps "
            "in every run (`overlap_mean`, `overlap_max`); the rigid limit is the named "
            "choice `examples/rigid_limit.toml` (`material.thickness = 0.01`), whose gap "
            f"here is {pct(t['gap_median'])}"
            + (
                f" at the default rate and {pct(r['thick_d_3x']['gap_median'])} at three "
                f"times it, their mean q {kpa(t['mean_q'])} and "
                f"{kpa(r['thick_d_3x']['mean_q'])} kPa"
                if "thick_d_3x" in r
                else ""
            )
            + ". The rigid limit is validated as the preset is, with its own rounding "
            "replicates, a tenth and three times its rate and two shearing dampings, in "
            "[validation-rigid.md](validation-rigid.md) (`benches/validation_rigid.py`): "
            "it meets (a) but, at the default rate, neither (b) nor (c); its curves are "
            "quoted with their rate and damping."
        )
        w("")
    w("## The first peak")
    w("")
    fp = d["peak"]
    w(
        f"The detector of SPEC section 5 reads each curve on the 0.02 % strain rows with a "
        f"threshold of {kpa(res['peak_threshold'])} kPa, the largest difference between "
        "two replicates at one strain (a drop of q smaller than that is within what "
        "rounding alone makes of the trajectory): a first peak is a local maximum with "
        "at least 10 rows before it after "
        "which q falls by the threshold before it rises past the peak again. "
        + (
            "The default's curve has **no first peak distinct from its global maximum**: "
            "the soft specimen hardens, with stick-slip drops smaller than the threshold, "
            "to its global maximum"
            if fp["first"] is None
            else (
                f"The default's first peak is {kpa(fp['first']['stress'])} kPa at "
                f"{pct(fp['first']['strain'], 2)} strain (drop {kpa(fp['first']['drop'])} kPa)"
            )
        )
        + f"; its global maximum is {kpa(fp['global']['stress'])} kPa at "
        f"{pct(fp['global']['strain'], 2)}."
    )
    if "replicate_global_peak" in res:
        gp = res["replicate_global_peak"]
        w(
            f"Over the {gp['n']} replicates the global maximum is "
            f"{kpa(gp['stress_mean'])} ± {kpa(gp['stress_std'])} kPa (mean ± sample "
            f"standard deviation) at {pct(gp['strain_mean'], 1)} ± "
            f"{pct(gp['strain_std'], 1)} strain: where q peaks on a plateau of stick-slip "
            "is a matter of chance, its level much less so."
        )
    m = [
        (k, fp[k])
        for k in ("dilatancy_onset", "max_dilatancy_rate", "sliding_jump")
        if fp.get(k) is not None
    ]
    if m:
        w(
            "Markers beside it: "
            + "; ".join(f"{k.replace('_', ' ')} at {pct(x['strain'], 2)}" for k, x in m)
            + "."
        )
    w("")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "target" / "validation")
    ap.add_argument("--granhet", type=Path, default=ROOT / "target" / "release" / "granhet")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--render-only", action="store_true")
    ap.add_argument("--only", help="comma-separated run names")
    ap.add_argument(
        "--time-preset",
        action="store_true",
        help="also time `granhet biaxial` alone on every core (best of 2)",
    )
    a = ap.parse_args()
    names = a.only.split(",") if a.only else list(RUNS)
    if not a.render_only:
        run_all(frozen_binary(a.granhet, a.out), a.out, a.jobs, names)
    res = analyse(a.out)
    timing = DOCS / "validation-preset-time.json"
    if a.time_preset:
        best = float("inf")
        for k in range(2):
            h5 = a.out / f"time{k}.h5"
            t0 = time.monotonic()
            subprocess.run(
                [str(a.out / "granhet"), "biaxial", "-o", str(h5), "--force"],
                check=True,
                capture_output=True,
            )
            best = min(best, time.monotonic() - t0)
        timing.write_text(json.dumps({"seconds": best, "cores": os.cpu_count()}) + "\n")
    if timing.exists():
        res["preset_time"] = json.loads(timing.read_text())
    threads = max(1, (os.cpu_count() or 2) // a.jobs)
    meta = {"machine": machine(), "jobs": a.jobs, "threads": threads}
    meta["findings"] = findings(res)
    DATA.write_text(json.dumps({k: v for k, v in res.items() if k != "curves"}, indent=1) + "\n")
    images = plots(res)
    DOC.write_text(render(res, images, meta))
    print(f"wrote {DOC}", file=sys.stderr)


if __name__ == "__main__":
    main()
