"""The speed-accuracy study: builds and runs the measurement program
(`examples/speed_accuracy.rs`), then writes `docs/speed-accuracy.md`, its plots
(`docs/speed-accuracy-*.png`) and the raw measurements (`docs/speed-accuracy.jsonl`).

    python benches/speed_accuracy.py --repeats 1  # fresh runs (29 minutes on 2 cores)
    python benches/speed_accuracy.py              # three runs per cost (minimum of 3)
    python benches/speed_accuracy.py --from docs/speed-accuracy.jsonl   # re-render only

A benchmark, not a test: the machine's load shows in the costs (each is the minimum of
N runs, whose results must agree bit for bit), never in the errors (the runs are
deterministic).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
DOC = DOCS / "speed-accuracy.md"
DATA = DOCS / "speed-accuracy.jsonl"
COMMAND = "python benches/speed_accuracy.py"
#: The default preset's inertial number (dem_core's `Accuracy::Default`).
DEFAULT_INERTIAL = 1e-4
# SPEC section 2, item 3 (a): platen and interior deviators within 3 %.
GAP_LIMIT = 0.03


# --------------------------------------------------------------------------------------
# Running


def head() -> str:
    return subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()


def run_measurements(repeats: int, sections: str | None, smoke: bool) -> list[dict]:
    """Builds the measurement program and runs it, echoing progress to stderr."""
    before = head()
    subprocess.run(
        ["cargo", "build", "--release", "--example", "speed_accuracy"], cwd=ROOT, check=True
    )
    if head() != before:
        raise SystemExit(f"HEAD moved from {before} to {head()} during the build: run again")
    args = ["cargo", "run", "--quiet", "--release", "--example", "speed_accuracy", "--"]
    args += ["--repeats", str(repeats)]
    if sections:
        args += ["--sections", sections]
    if smoke:
        args += ["--smoke"]
    records = []
    start = time.monotonic()
    load0 = os.getloadavg()[0]
    with subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, text=True) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            rec = json.loads(line)
            records.append(rec)
            brief = {k: v for k, v in rec.items() if not isinstance(v, list)}
            print(f"[{time.monotonic() - start:6.0f} s] {brief}", file=sys.stderr)
    if proc.returncode != 0:
        raise SystemExit(f"the measurement program failed with status {proc.returncode}")
    records.append(
        {
            "section": "wall_clock",
            "seconds": time.monotonic() - start,
            "load_start": load0,
            "load_end": os.getloadavg()[0],
        }
    )
    return records


def paths(porcelain: str) -> list[str]:
    return [line.split(maxsplit=1)[1] for line in porcelain.splitlines() if line.strip()]


def machine(note: str | None) -> dict:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def out(*cmd: str) -> str:
        try:
            return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True).stdout.strip()
        except OSError:
            return "?"

    # Whether the sources the measurements depend on differ from the commit.
    dirty = out(
        "git",
        "status",
        "--porcelain",
        "--",
        "examples/speed_accuracy.rs",
        "crates/dem-core",
        "crates/hetero-analysis",
    )
    return {
        "section": "machine",
        "cpu": model,
        "cores": os.cpu_count(),
        "system": f"{platform.system()} {platform.release()}",
        "rustc": out("rustc", "--version"),
        "commit": out("git", "rev-parse", "--short", "HEAD")
        + (f" with uncommitted changes to {', '.join(paths(dirty))}" if dirty else ""),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "note": note or "",
    }


# --------------------------------------------------------------------------------------
# Formatting


def sel(records: list[dict], section: str, **match) -> list[dict]:
    return [
        r
        for r in records
        if r["section"] == section and all(r.get(k) == v for k, v in match.items())
    ]


def one(records: list[dict], section: str, **match) -> dict:
    rs = sel(records, section, **match)
    return rs[0] if rs else {}


def fmt(x, spec: str = ".3g", none: str = "—") -> str:
    return none if x is None else format(x, spec)


def pct(x, digits: int = 1, none: str = "—") -> str:
    return none if x is None else f"{100 * x:+.{digits}f} %"


def mag(x, digits: int = 1, none: str = "—") -> str:
    return none if x is None else f"{100 * abs(x):.{digits}f} %"


def kpa(x, none: str = "—", digits: int = 1) -> str:
    return none if x is None else f"{x / 1e3:.{digits}f}"


def rel(x, ref):
    if x is None or ref is None:
        return None
    return x / ref - 1.0


def sci(x, none: str = "—") -> str:
    """1e-3 rather than 0.001 for inertial numbers."""
    if x is None:
        return none
    m, e = f"{x:.0e}".split("e")
    return f"{m}e{int(e)}"


def cost(r: dict) -> str:
    return fmt(r.get("seconds"), ".1f")


def yes(ok) -> str:
    return "—" if ok is None else ("yes" if ok else "**no**")


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def spread_ratio(rs: list[dict]) -> float:
    """Largest max/min ratio of the repeated timings: how noisy the machine was."""
    worst = 1.0
    for r in rs:
        ts = [t for t in r.get("times", []) if t]
        if len(ts) > 1:
            worst = max(worst, max(ts) / min(ts))
    return worst


def strain_rate(inertial: float) -> float:
    """Axial strain rate of an inertial number for the paper's material (d = 0.01 m,
    rho = 2650 kg/m^3, p = 300 kPa), 1/s."""
    return inertial / (0.01 * (2650.0 / 300e3) ** 0.5)


def close(a, b) -> bool:
    return a is not None and b is not None and abs(a - b) <= 1e-9 * max(abs(a), abs(b))


# --------------------------------------------------------------------------------------
# Comparisons of curves (every figure of sections 1-3 comes from these)


def threshold_rate(c: Curves, threshold, setup: dict) -> str:
    """The inertial number whose replicates' largest spread set the first-peak
    threshold, read back from the records (the one whose spread times the multiple is
    the threshold)."""
    k = setup.get("threshold_spread") or 1.0
    if threshold is None:
        return "—"
    for i in sorted({r["inertial_number"] for r in c.noise}):
        sp = c.spread(i)
        if sp and abs(k * sp["max"] - threshold) <= 1e-6 * threshold:
            return sci(i)
    return "—"


class Curves:
    """The paper-size shearing runs, the rounding replicates of each rate and the
    measures SPEC section 2, item 3 asks for."""

    def __init__(self, records: list[dict]):
        setup = one(records, "setup")
        self.fine = setup.get("coarse", 5e-4)
        self.start = setup.get("from_strain", 5e-3)
        final = setup.get("final_strain", 0.15)
        runs = [
            r
            for r in records
            if r.get("specimen") == "paper" and r.get("curve_q") and "error" not in r
        ]
        if runs:
            final = min(final, min(r["curve_strain"][-1] for r in runs))
        n = int(round((final - self.start) / self.fine))
        self.grid = self.start + self.fine * np.arange(n + 1)
        self.rate = {r["inertial_number"]: r for r in sel(records, "rate") if "error" not in r}
        self.noise = sel(records, "noise")

    def on_grid(self, r: dict) -> np.ndarray:
        return np.interp(self.grid, r["curve_strain"], r["curve_q"])

    def members(self, inertial: float) -> list[dict]:
        """The runs at `inertial` with the default knobs that differ only by rounding:
        the rate sweep's (replicate 0) and the noise section's."""
        base = [r for k, r in self.rate.items() if close(k, inertial)]
        return base + [
            r for r in self.noise if close(r["inertial_number"], inertial) and "error" not in r
        ]

    def spread(self, inertial: float) -> dict | None:
        """Max - min of the replicates' q at each grid strain: its median and max, Pa,
        and the median relative to their mean q."""
        ms = self.members(inertial)
        if len(ms) < 2:
            return None
        qs = np.array([self.on_grid(r) for r in ms])
        ptp = np.ptp(qs, axis=0)
        mean = qs.mean(axis=0)
        first = [r["first_peak"] for r in ms if r.get("first_peak") is not None]
        firsts = [r["first_strain"] for r in ms if r.get("first_strain") is not None]
        return {
            "n": len(ms),
            "median": float(np.median(ptp)),
            "max": float(ptp.max()),
            "relative": float(np.median(ptp / mean)),
            "mean_q": float(np.mean(mean)),
            "peaks": len(first),
            "peak_mean": float(np.mean(first)) if first else None,
            "peak_std": float(np.std(first, ddof=1)) if len(first) > 1 else None,
            "peak_strain_mean": float(np.mean(firsts)) if firsts else None,
            "peak_strain_std": float(np.std(firsts, ddof=1)) if len(firsts) > 1 else None,
        }

    def distance(self, r: dict, inertial: float) -> dict | None:
        """How far run `r` lies from the replicates' mean curve at `inertial`: the
        median and the max over the grid of |q - mean|, Pa, and the median relative."""
        ms = self.members(inertial)
        if not ms or not r.get("curve_q"):
            return None
        mean = np.mean([self.on_grid(m) for m in ms], axis=0)
        d = np.abs(self.on_grid(r) - mean)
        return {
            "median": float(np.median(d)),
            "max": float(d.max()),
            "relative": float(np.median(d / mean)),
            "n": len(ms),
        }


# --------------------------------------------------------------------------------------
# Plots


def plots(records: list[dict], c: Curves) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(DOCS / name, dpi=110)
        plt.close(fig)
        names.append(name)

    # Loading rate, paper-size specimen.
    rate = [r for r in sel(records, "rate") if "error" not in r]
    if rate:
        fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
        a = ax[0]
        for k, r in enumerate(rate):
            if r["inertial_number"] > 3.1e-3:
                continue
            col = f"C{k}"
            a.plot(
                [100 * e for e in r["curve_strain"]],
                [q / 1e3 for q in r["curve_q"]],
                color=col,
                lw=1,
                label=f"I = {sci(r['inertial_number'])}",
            )
            a.plot(
                [100 * e for e in r["curve_strain_interior"]],
                [q / 1e3 for q in r["curve_q_interior"]],
                color=col,
                lw=0.8,
                ls=":",
            )
            if r.get("first_peak") is not None:
                a.plot(100 * r["first_strain"], r["first_peak"] / 1e3, "kx")
        a.set_xlabel("axial strain, %")
        a.set_ylabel("q, kPa")
        a.set_title("platens (solid) and interior (dotted); x: first peak")
        a.legend(fontsize=7)
        a = ax[1]
        xs = [r["inertial_number"] for r in rate]
        a.semilogx(xs, [100 * r["gap_median"] for r in rate], "o-", label="median")
        a.semilogx(xs, [100 * r["gap_p90"] for r in rate], "s--", label="90th percentile of |gap|")
        a.axhspan(-100 * GAP_LIMIT, 100 * GAP_LIMIT, color="0.9", label="SPEC (a): 3 %")
        a.axhline(0, color="k", lw=0.5)
        a.set_xlabel("inertial number")
        a.set_ylabel("(q_wall - q_interior) / q_interior, %")
        a.set_title("platens against interior, past 0.5 % strain")
        a.legend(fontsize=7)
        a = ax[2]
        pts = []
        for r in rate:
            d = c.distance(r, r["inertial_number"] / 10)
            if d:
                pts.append((r["seconds"], d["median"], r["inertial_number"]))
        if pts:
            a.loglog(
                [p[0] for p in pts], [p[1] / 1e3 for p in pts], "o-", label="vs a tenth of the rate"
            )
            for sec, d, i in pts:
                a.annotate(sci(i), (sec, d / 1e3), fontsize=7)
        for i in sorted({r["inertial_number"] for r in c.noise}):
            s = c.spread(i)
            if s:
                a.axhline(s["median"] / 1e3, ls=":", lw=0.8, color="0.4")
                a.annotate(
                    f"replicates, I = {sci(i)}", (a.get_xlim()[0], s["median"] / 1e3), fontsize=6
                )
        a.set_xlabel("shearing wall clock, s")
        a.set_ylabel("median |q - q(I/10)|, kPa")
        a.set_title("rate convergence (dotted: replicate spreads)")
        a.legend(fontsize=7)
        save(fig, "speed-accuracy-rate.png")

    # Damping while shearing.
    damping = [r for r in sel(records, "damping") if "error" not in r]
    if damping:
        rates = sorted({r["inertial_number"] for r in damping})
        fig, ax = plt.subplots(1, len(rates) + 1, figsize=(6 * (len(rates) + 1), 4.6))
        for a, i in zip(ax[:-1], rates, strict=True):
            for k, r in enumerate(r for r in damping if r["inertial_number"] == i):
                a.plot(
                    [100 * e for e in r["curve_strain"]],
                    [q / 1e3 for q in r["curve_q"]],
                    lw=1,
                    color=f"C{k}",
                    label=label_of(r),
                )
            a.set_xlabel("axial strain, %")
            a.set_ylabel("q (platens), kPa")
            a.set_title(f"shearing damping at I = {sci(i)}")
            a.legend(fontsize=7)
        a = ax[-1]
        for j, i in enumerate(rates):
            rs = [r for r in damping if r["inertial_number"] == i]
            a.bar(
                [k + 0.4 * j for k in range(len(rs))],
                [100 * r["gap_median"] for r in rs],
                width=0.4,
                label=f"I = {sci(i)}",
            )
            if j == 0:
                a.set_xticks(
                    [k + 0.2 for k in range(len(rs))],
                    [label_of(r) for r in rs],
                    rotation=40,
                    ha="right",
                    fontsize=7,
                )
        a.axhspan(-100 * GAP_LIMIT, 100 * GAP_LIMIT, color="0.9")
        a.set_ylabel("median (q_wall - q_interior) / q_interior, %")
        a.set_title("platens against interior")
        a.legend(fontsize=7)
        save(fig, "speed-accuracy-damping.png")

    # Time-step factor (impact, energy, quarter-box biaxial).
    impact = sel(records, "impact")
    energy = [r for r in sel(records, "energy") if "energy_error" in r]
    factor = [r for r in sel(records, "factor") if "error" not in r]
    if impact or energy or factor:
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
        a = ax[0]
        steps = [r["steps_in_contact"] for r in impact]
        a.loglog(steps, [abs(r["time_error"]) for r in impact], "o-", label="contact time")
        a.loglog(steps, [abs(r["overlap_error"]) for r in impact], "s-", label="max overlap")
        for r in impact:
            a.annotate(
                f"{r['factor']:g}", (r["steps_in_contact"], abs(r["time_error"])), fontsize=7
            )
        a.set_xlabel("steps in contact (cost of one impact)")
        a.set_ylabel("|relative error| vs Hertz")
        a.set_title("normal impact (labels: time-step factor)")
        a.legend()
        a = ax[1]
        for packing, marker in [("persistent", "o-"), ("agitated", "s-")]:
            rs = [r for r in energy if r["packing"] == packing]
            a.loglog(
                [r["seconds"] for r in rs], [r["energy_error"] for r in rs], marker, label=packing
            )
            for r in rs:
                a.annotate(f"{r['factor']:g}", (r["seconds"], r["energy_error"]), fontsize=7)
        a.set_xlabel("wall clock, s")
        a.set_ylabel("max |E - E0| / E0")
        a.set_title("undamped periodic packing, 400 disks, same simulated time")
        a.legend()
        a = ax[2]
        f0 = factor[0] if factor else {}
        pts = [(r["seconds"], rel(r.get("mean_q"), f0.get("mean_q")), r["factor"]) for r in factor]
        a.semilogx([p[0] for p in pts], [100 * (p[1] or 0) for p in pts], "s-", label="mean q")
        pts = [(r["seconds"], 100 * r["gap_median"], r["factor"]) for r in factor]
        a.semilogx([p[0] for p in pts], [p[1] for p in pts], "o--", label="platen-interior gap")
        for sec, d, f in pts:
            a.annotate(f"{f:g}", (sec, d), fontsize=7)
        a.axhline(0, color="k", lw=0.5)
        a.legend(fontsize=8)
        a.set_xlabel("shearing wall clock, s")
        a.set_ylabel("%")
        a.set_title("quarter box at the default rate (labels: factor)")
        save(fig, "speed-accuracy-timestep.png")

    # Skin and threads (quarter box).
    skin = [r for r in sel(records, "skin") if "error" not in r]
    threads = [r for r in sel(records, "threads") if "error" not in r]
    if skin or threads:
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
        a = ax[0]
        a.semilogx([r["skin"] for r in skin], [r["seconds"] for r in skin], "o-")
        a.set_xticks([r["skin"] for r in skin], [f"{r['skin']:g}" for r in skin])
        a.minorticks_off()
        a.set_xlabel("Verlet skin, mean radii")
        a.set_ylabel("shearing wall clock, s")
        b = a.twinx()
        b.loglog([r["skin"] for r in skin], [r["rebuilds"] for r in skin], "s--", color="C1")
        b.set_ylabel("list rebuilds", color="C1")
        a.set_title("neighbour skin (quarter box)")
        a = ax[1]
        a.bar([str(r["threads"]) for r in threads], [r["seconds"] for r in threads])
        a.set_xlabel("threads")
        a.set_ylabel("shearing wall clock, s")
        a.set_title("thread count (quarter box)")
        save(fig, "speed-accuracy-knobs.png")

    # Presets: what each costs against the criteria.
    pfull = [r for r in sel(records, "preset_full") if "error" not in r]
    if pfull:
        fig, a = plt.subplots(figsize=(6.5, 4.5))
        for r in pfull:
            shear = one(records, "preset_shear", preset=r["preset"])
            d = c.distance(shear, shear.get("inertial_number", 0) / 10) if shear else None
            total = r["seconds"] + r.get("prepare_seconds", 0)
            a.plot(total, 100 * abs(r["gap_median"]), "o", ms=9, color="C0")
            a.annotate(
                r["preset"],
                (total, 100 * abs(r["gap_median"])),
                xytext=(6, 4),
                textcoords="offset points",
            )
            if d:
                a.plot(total, 100 * d["relative"], "s", ms=7, color="C1")
        a.plot([], [], "o", color="C0", label="|platen-interior gap|, median")
        a.plot([], [], "s", color="C1", label="median |q - q(I/10)| / q")
        a.axhline(100 * GAP_LIMIT, color="0.5", ls=":", label="SPEC (a): 3 %")
        a.set_xscale("log")
        a.set_xlabel("whole run wall clock (generation to 15 %), s")
        a.set_ylabel("%")
        a.set_title("presets on the paper-size specimen")
        a.legend(fontsize=7)
        save(fig, "speed-accuracy-presets.png")
    return names


def peak_cell(r: dict) -> str:
    """A run's first peak: q, kPa, at its axial strain, %."""
    e = r.get("first_strain")
    return f"{kpa(r.get('first_peak'), 'none')} at {fmt(e and 100 * e, '.2f')} %"


def label_of(r: dict) -> str:
    if r.get("viscous"):
        return f"viscous only ({r['viscous']:.0e})"
    if not r.get("shear_damping"):
        return "none"
    frame = "mean flow" if r["frame"] == "mean_flow" else "absolute"
    return f"{frame} {r['shear_damping']:g}"


# --------------------------------------------------------------------------------------
# The document


def render(records: list[dict], images: list[str]) -> str:
    c = Curves(records)
    m = one(records, "machine")
    setup = one(records, "setup")
    wall = one(records, "wall_clock")
    n = setup.get("repeats", 1)
    paper = one(records, "specimen", specimen="paper")
    quarter = one(records, "specimen", specimen="quarter")
    impact = {r["factor"]: r for r in sel(records, "impact")}
    energy = {(r["packing"], r["factor"]): r for r in sel(records, "energy") if "energy_error" in r}
    factor = sel(records, "factor")
    rate = sel(records, "rate")
    damping = sel(records, "damping")
    skin = sel(records, "skin")
    threads = {r["threads"]: r for r in sel(records, "threads")}
    pshear = {r["preset"]: r for r in sel(records, "preset_shear")}
    pfull = {r["preset"]: r for r in sel(records, "preset_full")}
    timed = factor + rate + damping + skin + list(threads.values()) + list(pshear.values())
    timed += list(energy.values()) + list(pfull.values())
    ratio = spread_ratio(timed)
    default_i = setup.get("default_inertial")
    threshold = next((r["peak_threshold"] for r in rate if r.get("peak_threshold")), None)

    # (a), (b) per rate of the sweep.
    crit = {}
    for r in rate:
        i = r["inertial_number"]
        if "error" in r:
            continue
        s = c.spread(i)
        d = c.distance(r, i / 10)
        gap = r.get("gap_median")
        crit[i] = {
            "a": None if gap is None else abs(gap) <= GAP_LIMIT,
            "d": d,
            "s": s,
            "b": None if (d is None or s is None) else d["median"] <= s["median"],
        }
    # (c) per damping rate: every variant against the default damping's replicates.
    dcrit = {}
    for r in damping:
        if "error" in r:
            continue
        i = r["inertial_number"]
        d = c.distance(r, i)
        s = c.spread(i)
        is_default = (
            r["shear_damping"] == setup.get("default_damping")
            and r["frame"] == setup.get("default_frame")
            and not r.get("viscous")
        )
        dcrit[(i, label_of(r))] = {
            "d": d,
            "s": s,
            "default": is_default,
            "c": None if (d is None or s is None) else d["median"] <= s["median"],
        }

    def c_at(i):
        """Whether every shearing damping SPEC section 2, item 4 admits (mean-flow local
        damping, none, viscous only; the absolute frame is the form it replaces) at `i`
        keeps the curve within the spread, and the largest move (distance)."""
        rows = [
            (k, v)
            for k, v in dcrit.items()
            if close(k[0], i) and not v["default"] and not k[1].startswith("absolute")
        ]
        if not rows:
            return None, None, []
        worst = max(rows, key=lambda kv: kv[1]["d"]["median"] if kv[1]["d"] else 0)
        fails = [k[1] for k, v in rows if v["c"] is False]
        return not fails, worst, fails

    out = []
    w = out.append
    w("# Speed against accuracy, measured\n")
    w(
        "Every numerical knob of a biaxial run — loading rate, damping while shearing, "
        "time-step factor, neighbour skin, thread count — against the error it causes and "
        "the wall-clock time it costs, and the three accuracy presets chosen from these "
        f"measurements. Regenerated from fresh runs by `{COMMAND}` (it builds and runs "
        "`examples/speed_accuracy.rs`, then writes this page, its plots and the raw "
        "measurements `docs/speed-accuracy.jsonl`); every figure on the page is computed "
        "from those records.\n"
    )
    total = wall.get("seconds")
    load = ""
    if wall.get("load_start") is not None:
        load = (
            f" Load average (1 min) {wall['load_start']:.2f} at the start, "
            f"{wall['load_end']:.2f} at the end."
        )
    w(
        f"- **Machine**: {m.get('cpu')}, {m.get('cores')} cores, {m.get('system')}; "
        f"{m.get('rustc')}.\n"
        f"- **Date**: {m.get('date')}, commit {m.get('commit')}.\n"
        f"- **Run time** of the whole study: {fmt(total and total / 60, '.1f')} min "
        f"({setup.get('threads')} threads unless stated).{load}"
        + (f" {m['note']}" if m.get("note") else "")
        + "\n"
        f"- **Costs** are wall-clock seconds, the **minimum of {n} run{'s' if n > 1 else ''}** "
        "of each measurement"
        + (
            f" (the repeats must give bit-identical results, and do; the largest max/min "
            f"ratio among them was {ratio:.2f})"
            if n > 1
            else " (one run each: a single timing, as loaded as the machine was)"
        )
        + "; rounding replicates run once. The study's own sampling of the interior "
        "stress is timed apart and left out. The errors do not depend on the load: the "
        "runs are deterministic, the same on every repeat and for any thread count.\n"
    )
    if setup.get("smoke"):
        w(
            "**Smoke run** (`--smoke`): every specimen a tenth of its size and sheared "
            "to 2 % — a check of the program, not a measurement.\n"
        )

    # ---------------------------------------------------------------- presets
    w("## The presets\n")
    w(
        '`accuracy = "fast" | "default" | "accurate"` at the top of a biaxial scene '
        "(TOML), or `--accuracy NAME` on `granhet biaxial` and `granhet run`, sets the "
        "time-step factor and the inertial number of the loading rate where the scene does "
        "not give them (explicit `material.time_step_factor`, `test.inertial_number`, "
        "`test.strain_rate` or `--rate` win). Every row is the paper-size specimen "
        f"({paper.get('particles', '—')} disks) with the default shearing damping "
        f"(`test.shear_damping` {fmt(setup.get('default_damping'), 'g')}, frame "
        f"`{setup.get('default_frame')}`). SPEC section 2, item 3: (a) median platen–interior "
        "gap within 3 %; (b) a tenth of the rate within the replicate spread; (c) other "
        "shearing damping within that spread (measures below).\n"
    )
    rows = []
    for name in ["fast", "default", "accurate"]:
        s = pshear.get(name, {})
        f = pfull.get(name, {})
        i = s.get("inertial_number")
        cr = next((v for k, v in crit.items() if close(k, i)), {})
        d_tenth = c.distance(s, i / 10) if s and i else None
        sp = c.spread(i) if i else None
        ok_c, worst, _ = c_at(i) if i else (None, None, [])
        fac = s.get("factor")
        imp = next((r for k, r in impact.items() if close(k, fac)), {})
        whole = None
        if f.get("seconds") is not None:
            whole = f["seconds"] + f.get("prepare_seconds", 0)
        rows.append(
            [
                f"`{name}`",
                fmt(fac, "g"),
                sci(i),
                pct(s.get("gap_median"), 1),
                yes(None if s.get("gap_median") is None else abs(s["gap_median"]) <= GAP_LIMIT),
                (
                    f"{kpa(d_tenth['median'])} / {kpa(sp['median']) if sp else '—'}"
                    if d_tenth
                    else "not measured"
                ),
                yes(None if not (d_tenth and sp) else d_tenth["median"] <= sp["median"]),
                (
                    f"{kpa(worst[1]['d']['median'])} ({worst[0][1]})"
                    if worst and worst[1]["d"]
                    else "not measured"
                ),
                yes(ok_c),
                pct(imp.get("time_error"), 2),
                peak_cell(s),
                f"{fmt(s.get('steps'), 'd')} / {cost(s)}",
                f"{fmt(f.get('prepare_steps'), 'd')} + {fmt(f.get('steps'), 'd')} "
                f"/ {fmt(whole, '.1f')}",
            ]
        )
    if rows:
        w(
            table(
                [
                    "preset",
                    "time-step factor",
                    "inertial number",
                    "(a) gap",
                    "(a) ≤ 3 %",
                    "(b) distance from I/10 / replicate spread, kPa",
                    "(b)",
                    "(c) largest damping move, kPa",
                    "(c)",
                    "impact contact-time error",
                    "first peak, kPa",
                    "shearing: steps / s",
                    "whole run: preparation + shearing steps / s",
                ],
                rows,
            )
        )
        w("")
    w("PRESET_RATIONALE\n")

    # ---------------------------------------------------------------- specimens
    w("## The specimens and the measures\n")

    def spec_text(sp: dict, what: str) -> str:
        if not sp:
            return ""
        return (
            f"- **{what}**: {sp['width']:g} m x {sp['height']:g} m, {sp['particles']} disks of "
            "radius 0.005 m, the paper's material (`kn` 5e9, `ks` 5e8, friction 0.3, "
            "density 2650, thickness 1 m) at 300 kPa, made once with the defaults "
            f"(generation, consolidation, re-equilibration: {sp['prepare_steps']} steps, "
            f"{sp['seconds']:.1f} s); at the start of shearing mean overlap "
            f"{100 * sp['overlap_mean']:.2f} % of d (max {100 * sp['overlap_max']:.1f} %), "
            f"porosity {sp['porosity']:.4f}.\n"
        )

    w(
        spec_text(paper, "Paper-size specimen (sections 1–3, presets)")
        + spec_text(quarter, "Quarter box (sections 4–6)")
    )
    w(
        "Every shearing run resumes its specimen from the step before the shearing starts "
        "(so `start_shear` applies the run's own damping, rate and replicate perturbation) "
        f"and shears to {100 * setup.get('final_strain', 0.15):.0f} % axial strain. The "
        "rate and damping rows are on the paper-size specimen because the error of the "
        "platen stress grows with the height of the column; the time step, skin and thread "
        "rows are on the quarter box, where they cost a quarter.\n"
    )
    w(
        "- **Gap** (criterion a): `(q_wall - q_interior) / q_interior`, `q_interior` the "
        "row's interior deviator (`Biaxial::interior_deviator`: `sigma_yy` of the "
        "full-width slice between the platens less "
        f"{fmt(setup.get('interior_margin_diameters'), 'g')} mean diameters at each, minus "
        "`sigma_xx` of the full-height slice between the lateral walls less as much; in "
        "equilibrium both are the wall stresses exactly, so the gap measures body force), "
        f"sampled every {100 * setup.get('coarse', 5e-4):.2f} % of axial strain; the median "
        f"(and the 90th percentile of its magnitude) over the samples past "
        f"{100 * setup.get('from_strain', 5e-3):.1f} %.\n"
        "- **Replicates**: `test.replicate = k` displaces every disk by a seeded random "
        "vector of components up to 1e-12 d at the start of shearing; k = 0 (none) and "
        "k = 1, 2, ... at one rate differ only by that. **Spread** at a rate: max - min of "
        "their platen q at each strain of the grid "
        f"{100 * c.start:.1f} %–{100 * c.grid[-1] if len(c.grid) else 0:.1f} % "
        f"(every {100 * c.fine:.2f} %), its median over the grid.\n"
        "- **Distance** of a run from a rate: the median over the same grid of |q - mean "
        "of that rate's replicates|. Criteria (b) and (c) hold when the distance is at most "
        "the spread at the run's rate (both medians).\n"
        "- **First peak**: SPEC section 5's detector (`hetero_analysis::find_peaks`, its "
        f"defaults: every sample, at least {setup.get('min_rows_before')} samples before "
        f"it, prominence fraction {fmt(setup.get('prominence_fraction'), 'g')}) on the platen q "
        f"sampled every {100 * setup.get('fine', 2e-4):.2f} % of strain, with the absolute "
        f"threshold {fmt(setup.get('threshold_spread'), 'g')} x the largest replicate spread "
        f"at I = {threshold_rate(c, threshold, setup)} (the rule of "
        "`benches/validation.py`): "
        f"{kpa(threshold)} kPa in this study.\n"
    )

    # ---------------------------------------------------------------- noise
    w("## 1. Rounding replicates: what a comparison of curves can resolve\n")
    rows = []
    for i in sorted({r["inertial_number"] for r in c.noise}):
        s = c.spread(i)
        if not s:
            continue
        rows.append(
            [
                sci(i),
                str(s["n"]),
                kpa(s["median"]),
                mag(s["relative"], 2),
                kpa(s["max"]),
                (
                    f"{kpa(s['peak_mean'])} ± {kpa(s['peak_std'])} at "
                    f"{fmt(s['peak_strain_mean'] and 100 * s['peak_strain_mean'], '.2f')} ± "
                    f"{fmt(s['peak_strain_std'] and 100 * s['peak_strain_std'], '.2f')} %"
                    f" ({s['peaks']} of {s['n']} with a first peak)"
                    if s["peak_mean"] is not None
                    else f"none of {s['n']}"
                ),
            ]
        )
    if rows:
        w(
            table(
                [
                    "inertial number",
                    "replicates",
                    "spread, median, kPa",
                    "relative",
                    "spread, max, kPa",
                    "first peak q, kPa (mean ± std)",
                ],
                rows,
            )
        )
        w("")
    w("NOISE_FINDINGS\n")

    # ---------------------------------------------------------------- rate
    w("## 2. Loading rate (paper-size specimen)\n")
    w(
        "Inertial number `I = rate d sqrt(rho/p)` at the default factor and shearing "
        "damping. Distance: from the replicates at a tenth of the rate (criterion b), read "
        "against the spread of this rate's replicates.\n"
    )
    rows = []
    for r in rate:
        i = r["inertial_number"]
        if "error" in r:
            rows.append(
                [sci(i), fmt(strain_rate(i), ".3g")] + [f"stopped: {r['error']}"] + ["—"] * 9
            )
            continue
        cr = crit.get(i, {})
        d, s = cr.get("d"), cr.get("s")
        rows.append(
            [
                sci(i),
                fmt(strain_rate(i), ".3g"),
                fmt(r.get("steps"), "d"),
                cost(r),
                pct(r.get("gap_median"), 1),
                mag(r.get("gap_p90"), 1),
                yes(cr.get("a")),
                peak_cell(r),
                kpa(r.get("mean_q")),
                f"{kpa(d['median'])} ({mag(d['relative'])})" if d else "—",
                f"{kpa(s['median'])} ({s['n']})" if s else "—",
                yes(cr.get("b")),
            ]
        )
    if rows:
        w(
            table(
                [
                    "I",
                    "strain rate, 1/s",
                    "steps",
                    "s",
                    "gap, median",
                    "\\|gap\\|, 90th pct",
                    "(a)",
                    "first peak q, kPa",
                    "mean q, kPa",
                    "distance from I/10, kPa",
                    "spread at I, kPa (replicates)",
                    "(b)",
                ],
                rows,
            )
        )
        w("")
    if "speed-accuracy-rate.png" in images:
        w("![loading rate](speed-accuracy-rate.png)\n")
    w("RATE_FINDINGS\n")

    # ---------------------------------------------------------------- damping
    w("## 3. Damping while shearing (paper-size specimen)\n")
    w(
        "`test.shear_damping` alpha in the frame `test.shear_damping_frame` (`mean_flow`: "
        "the velocity relative to the affine flow of the walls; `absolute`: Cundall's "
        "form), or none, or viscous normal damping only (`test.shear_viscous_damping` "
        f"{fmt(paper.get('viscous'), '.0e')} 1/(m s): "
        f"{fmt(paper.get('viscous_ratio'), '.2f')} of the critical damping of a disk pair at "
        "the specimen's mean overlap). Generation and consolidation keep "
        "`material.local_damping`, so the specimen and its preparation are the same in "
        "every row. Distance: from the default damping's replicates at the same rate. "
        "Criterion (c) is read over the dampings SPEC section 2, item 4 admits for the "
        "shearing (mean-flow local damping, none, viscous only); the absolute frame is the "
        "form it replaces, shown for comparison.\n"
    )
    rows = []
    for r in damping:
        if "error" in r:
            rows.append(
                [sci(r["inertial_number"]), label_of(r), f"stopped: {r['error']}"] + ["—"] * 6
            )
            continue
        dc = dcrit.get((r["inertial_number"], label_of(r)), {})
        d, s = dc.get("d"), dc.get("s")
        rows.append(
            [
                sci(r["inertial_number"]),
                label_of(r) + (" (default)" if dc.get("default") else ""),
                cost(r),
                pct(r.get("gap_median"), 1),
                yes(None if r.get("gap_median") is None else abs(r["gap_median"]) <= GAP_LIMIT),
                peak_cell(r),
                kpa(r.get("mean_q")),
                f"{kpa(d['median'])} ({mag(d['relative'])})" if d else "—",
                f"{kpa(s['median'])}" if s else "—",
                "reference"
                if dc.get("default")
                else "n/a (old form)"
                if r["frame"] == "absolute" and r.get("shear_damping")
                else yes(dc.get("c")),
            ]
        )
    if rows:
        w(
            table(
                [
                    "I",
                    "shearing damping",
                    "s",
                    "gap, median",
                    "(a)",
                    "first peak q, kPa",
                    "mean q, kPa",
                    "distance from default damping, kPa",
                    "spread, kPa",
                    "(c)",
                ],
                rows,
            )
        )
        w("")
    if "speed-accuracy-damping.png" in images:
        w("![damping while shearing](speed-accuracy-damping.png)\n")
    w("DAMPING_FINDINGS\n")

    # ---------------------------------------------------------------- factor
    w("## 4. Time-step factor\n")
    w(
        "The automatic step is `dt = factor * min sqrt(m/k)` (SPEC section 2). Normal "
        "impact: two disks of the paper's size at 1 m/s, `ks = 0`, no damping, against "
        "the Hertz solution (the setup of `crates/dem-core/tests/impact.rs`); its cost is "
        "the number of steps the contact lasts. Energy: the undamped frictionless periodic "
        "packings of `crates/dem-core/tests/energy.rs` (400 disks; *persistent*: contacts "
        "never open; *agitated*: contacts open and close), the maximum of |E - E0| / E0 "
        "over the same simulated time as 1e4 steps at factor 0.2.\n"
    )
    rows = []
    for f, r in impact.items():
        ep = energy.get(("persistent", f), {})
        ea = energy.get(("agitated", f), {})
        rows.append(
            [
                fmt(f, "g"),
                str(r["steps_in_contact"]),
                pct(r["time_error"], 2),
                pct(r["overlap_error"], 2),
                fmt(r["restitution"], ".4f"),
                fmt(ep.get("energy_error"), ".2e"),
                fmt(ep.get("seconds"), ".2f"),
                fmt(ea.get("energy_error"), ".2e"),
                fmt(ea.get("seconds"), ".2f"),
            ]
        )
    if rows:
        w(
            table(
                [
                    "factor",
                    "impact: steps in contact",
                    "contact time error",
                    "max overlap error",
                    "restitution",
                    "energy error, persistent",
                    "s",
                    "energy error, agitated",
                    "s",
                ],
                rows,
            )
        )
        w("")
    f0 = next((r for r in factor if "error" not in r), {})
    if factor:
        w(
            f"The biaxial test on the quarter box at the default rate (I = {sci(default_i)}) "
            "and shearing damping, each factor from the same state; deviations from factor "
            f"{fmt(f0.get('factor'), 'g')}:\n"
        )
        rows = []
        for r in factor:
            if "error" in r:
                rows.append([fmt(r["factor"], "g"), f"stopped: {r['error']}"] + ["—"] * 5)
                continue
            rows.append(
                [
                    fmt(r["factor"], "g"),
                    fmt(r.get("steps"), "d"),
                    cost(r),
                    pct(r.get("gap_median"), 1),
                    peak_cell(r),
                    pct(rel(r.get("mean_q"), f0.get("mean_q")), 2),
                    kpa(r.get("global_peak")),
                ]
            )
        w(
            table(
                [
                    "factor",
                    "steps",
                    "s",
                    "gap, median",
                    "first peak q, kPa",
                    "mean q vs first row",
                    "max q, kPa",
                ],
                rows,
            )
        )
        w("")
    if "speed-accuracy-timestep.png" in images:
        w("![time-step factor](speed-accuracy-timestep.png)\n")
    w("FACTOR_FINDINGS\n")

    # ---------------------------------------------------------------- skin, threads
    w("## 5. Neighbour skin (quarter box)\n")
    base_skin = next((r for r in skin if r["skin"] == 0.2 and "error" not in r), {})
    rows = []
    for r in skin:
        if "error" in r:
            continue
        rows.append(
            [
                fmt(r["skin"], "g"),
                fmt(r["skin"] * 0.005, ".4g"),
                fmt(r.get("rebuilds"), "d"),
                fmt(r.get("pairs") and r["pairs"] / r["particles"], ".2f"),
                cost(r),
                pct(rel(r.get("mean_q"), base_skin.get("mean_q")), 2),
            ]
        )
    if rows:
        w(
            "The Verlet skin (the protocol's 0.2 mean radii) at the default factor and rate; "
            "every row rebuilds the list at its start, which changes the pair order and so "
            "the bits:\n"
        )
        w(
            table(
                [
                    "skin, mean radii",
                    "skin, m",
                    "rebuilds",
                    "pairs per particle (max)",
                    "shearing s",
                    "mean q vs skin 0.2",
                ],
                rows,
            )
        )
        w("")
    w("SKIN_FINDINGS\n")
    w("## 6. Thread count (quarter box)\n")
    t1 = threads.get(1, {})
    rows = []
    for t, r in sorted(threads.items()):
        same = r.get("curve_q") == t1.get("curve_q") and r.get("steps") == t1.get("steps")
        speedup = t1["seconds"] / r["seconds"] if r.get("seconds") and t1.get("seconds") else None
        rows.append([str(t), cost(r), fmt(speedup, ".2f"), "yes" if same else "NO"])
    if rows:
        w(table(["threads", "shearing s", "speed-up", "curve bitwise equal to 1 thread"], rows))
        w("")
    w("THREAD_FINDINGS\n")
    if "speed-accuracy-knobs.png" in images:
        w("![skin, threads](speed-accuracy-knobs.png)\n")
    if "speed-accuracy-presets.png" in images:
        w("![presets](speed-accuracy-presets.png)\n")

    w("## Reproducing\n")
    w(
        f"`{COMMAND}` (options: `--repeats N`, default 3 — this page: {n}; `--from "
        "docs/speed-accuracy.jsonl` re-renders it from the stored measurements without "
        "running; `--smoke` checks the program on tiny specimens). It needs cargo and the "
        "project's `.venv` with numpy and matplotlib. It is a benchmark: nothing of it runs "
        "in the test suite; the presets' mapping is unit-tested in "
        "`crates/dem-core/src/protocol/config.rs`.\n"
    )
    text = "\n".join(out)
    return findings(text, records, c, crit, dcrit, c_at)


def findings(text, records, c: Curves, crit, dcrit, c_at) -> str:
    """The prose of the page, its figures taken from the measurements."""
    impact = {r["factor"]: r for r in sel(records, "impact")}
    energy = {(r["packing"], r["factor"]): r for r in sel(records, "energy") if "energy_error" in r}
    factor = [r for r in sel(records, "factor") if "error" not in r]
    rate = {r["inertial_number"]: r for r in sel(records, "rate") if "error" not in r}
    failed = [r["inertial_number"] for r in sel(records, "rate") if "error" in r]
    skin = [r for r in sel(records, "skin") if "error" not in r]
    threads = {r["threads"]: r for r in sel(records, "threads")}
    pshear = {r["preset"]: r for r in sel(records, "preset_shear")}
    pfull = {r["preset"]: r for r in sel(records, "preset_full")}

    # Replicates.
    spreads = {i: c.spread(i) for i in sorted({r["inertial_number"] for r in c.noise})}
    spreads = {i: s for i, s in spreads.items() if s}
    noise_text = ""
    if spreads:
        setup = next((r for r in records if r.get("section") == "setup"), {})
        threshold = next((r["peak_threshold"] for r in records if r.get("peak_threshold")), None)
        noise_text = (
            "**Findings.** Runs that differ only by a displacement of 1e-12 d part ways: "
            + "; ".join(
                f"at I = {sci(i)} the median spread of q is {kpa(s['median'])} kPa "
                f"({mag(s['relative'], 2)} of q), at most {kpa(s['max'])} kPa"
                for i, s in spreads.items()
            )
            + ". No comparison of curves on this specimen resolves less than that. The "
            "first-peak threshold is the largest spread at I = "
            f"{threshold_rate(c, threshold, setup)}"
            + (
                ""
                if threshold_rate(c, threshold, setup) == sci(DEFAULT_INERTIAL)
                else f", not at the default preset's I = {sci(DEFAULT_INERTIAL)}, whose "
                "replicates spread further (the runs predate the rule that takes the "
                "default's own; docs/validation.md reads the default's curves with its "
                "own threshold)"
            )
            + "."
        )

    # Rate.
    passing = [i for i, v in sorted(crit.items()) if v["a"] and v["b"]]
    gaps = ", ".join(f"{pct(r['gap_median'], 1)} at {sci(i)}" for i, r in sorted(rate.items()))
    a_ok = [i for i, v in sorted(crit.items()) if v["a"]]
    a_fail = [i for i, v in sorted(crit.items()) if v["a"] is False]
    b_rows = [(i, v) for i, v in sorted(crit.items()) if v["d"] and v["s"]]
    rate_text = "**Findings.** The platen–interior gap (median past 0.5 %) is " + gaps + ". "
    if a_ok or a_fail:
        rate_text += (
            "Criterion (a) holds at I = "
            + (", ".join(sci(i) for i in a_ok) or "none")
            + (" and fails at " + ", ".join(sci(i) for i in a_fail) if a_fail else "")
            + ". "
        )
    if b_rows:
        rate_text += (
            "Against a tenth of the rate: "
            + "; ".join(
                f"I = {sci(i)} lies {kpa(v['d']['median'])} kPa from I = {sci(i / 10)} "
                f"({'within' if v['b'] else 'beyond'} its replicate spread, "
                f"{kpa(v['s']['median'])} kPa)"
                for i, v in b_rows
            )
            + ". "
        )
    untested = [i for i, v in sorted(crit.items()) if v["d"] is None]
    if untested:
        rate_text += (
            "For I = "
            + ", ".join(sci(i) for i in untested)
            + " a tenth of the rate is not in the sweep (it would take about "
            + ", ".join(f"{10 * rate[i]['steps']:,}" for i in untested if i in rate)
            + " shearing steps), so (b) is not measured there. "
        )
    no_s = [i for i, v in sorted(crit.items()) if v["d"] is not None and v["s"] is None]
    if no_s:
        rate_text += (
            "At I = " + ", ".join(sci(i) for i in no_s) + " no replicates were run, so (b) is "
            "not decided there (the distance is in the table). "
        )
    if passing:
        rate_text += (
            f"The fastest rate meeting (a) and (b) is I = {sci(max(passing))}; "
            "the shearing's steps scale as 1/I (table) "
            f"({fmt(rate.get(max(passing), {}).get('steps'), ',')} steps, "
            f"{cost(rate.get(max(passing), {}))} s there). "
        )
    if failed:
        rate_text += f"At I = {', '.join(sci(i) for i in failed)} the run stopped (table). "

    # Damping.
    dm_text = "**Findings.** "
    parts = []
    for i in sorted({k[0] for k in dcrit}):
        rs = [
            r
            for r in sel(records, "damping")
            if close(r["inertial_number"], i) and "error" not in r
        ]
        ok_c, worst, fails = c_at(i)
        gaps_i = "; ".join(f"{label_of(r)} {pct(r['gap_median'], 1)}" for r in rs)
        s = c.spread(i)
        part = f"At I = {sci(i)} the gaps are: {gaps_i}. "
        if worst and worst[1]["d"] and s:
            part += (
                f"Against the default damping's replicates (spread {kpa(s['median'])} kPa) the "
                f"largest move is {kpa(worst[1]['d']['median'])} kPa ({worst[0][1]})"
                + (
                    "; every variant lies within the spread (c). "
                    if ok_c
                    else f"; beyond the spread: {', '.join(fails)}. "
                )
            )
        parts.append(part)
    dm_text += "".join(parts)
    dm_text += (
        "Absolute (Cundall) damping is a body force against the mean flow, so its gap grows "
        "with alpha and with the rate; mean-flow damping damps only the departures from the "
        "affine field and does not load the platens the same way."
    )

    # Factor.
    f0 = factor[0] if factor else {}
    fdev = max((abs(rel(r.get("mean_q"), f0.get("mean_q")) or 0) for r in factor), default=None)
    gmax = max((abs(r.get("gap_median") or 0) for r in factor), default=None)
    agit = None
    if energy.get(("agitated", 0.2)) and energy.get(("persistent", 0.2)):
        agit = (
            energy[("agitated", 0.2)]["energy_error"] / energy[("persistent", 0.2)]["energy_error"]
        )
    factor_text = (
        "**Findings.** The contact-time error of an impact is "
        f"{pct(impact.get(0.1, {}).get('time_error'), 2)} at factor 0.1, "
        f"{pct(impact.get(0.2, {}).get('time_error'), 2)} at 0.2, "
        f"{pct(impact.get(0.4, {}).get('time_error'), 2)} at 0.4 and "
        f"{pct(impact.get(0.5, {}).get('time_error'), 2)} at 0.5 (where a contact lasts "
        f"{impact.get(0.5, {}).get('steps_in_contact')} steps); the undamped energy error "
        f"{fmt(energy.get(('persistent', 0.1), {}).get('energy_error'), '.1e')} at 0.1, "
        f"{fmt(energy.get(('persistent', 0.2), {}).get('energy_error'), '.1e')} at 0.2, "
        f"{fmt(energy.get(('persistent', 0.4), {}).get('energy_error'), '.1e')} at 0.4, "
        f"{fmt(agit, '.0f')} times larger when contacts open and close. "
    )
    if factor:
        factor_text += (
            f"On the biaxial test across {fmt(factor[0]['factor'], 'g')}–"
            f"{fmt(factor[-1]['factor'], 'g')} the mean q of the quarter box moves by at most "
            f"{mag(fdev, 2)} and the gap stays within {mag(gmax, 1)}, while the shearing cost "
            "falls as 1/factor (these are single trajectories: the replicate spreads of "
            "section 1 bound what is resolved)."
        )

    # Skin, threads.
    skin0 = next((r for r in skin if r["skin"] == 0.2), {})
    best = min(skin, key=lambda r: r["seconds"]) if skin else {}
    worst_s = max(skin, key=lambda r: r["seconds"]) if skin else {}
    skin_dev = max(
        (abs(rel(r.get("mean_q"), skin0.get("mean_q")) or 0) for r in skin), default=None
    )
    skin_text = (
        f"**Findings.** The cost is lowest at {fmt(best.get('skin'), 'g')} mean radii "
        f"({cost(best)} s; the protocol's 0.2 takes {cost(skin0)} s), highest at "
        f"{fmt(worst_s.get('skin'), 'g')} ({cost(worst_s)} s). The mean q of every skin is "
        f"within {mag(skin_dev, 2)} of the 0.2 row (a rebuild reorders the pairs, a "
        "rounding-size change: read it against the replicate spreads of section 1)."
        if skin
        else ""
    )
    t1, t2 = threads.get(1, {}), threads.get(2, {})
    speed = t1["seconds"] / t2["seconds"] if t1.get("seconds") and t2.get("seconds") else None
    thread_text = (
        f"**Findings.** 1 thread {cost(t1)} s, 2 threads {cost(t2)} s (speed-up "
        f"{fmt(speed, '.2f')}) on the quarter box ({t1.get('particles', '—')} disks), with "
        f"{'bitwise equal' if t1.get('curve_q') == t2.get('curve_q') else 'DIFFERENT'} curves."
        if t1 and t2
        else ""
    )

    # Presets.
    fast, dflt, acc = (pshear.get(k, {}) for k in ("fast", "default", "accurate"))

    def whole(name):
        f = pfull.get(name, {})
        return f["seconds"] + f.get("prepare_seconds", 0) if f.get("seconds") is not None else None

    def ratio(a, b):
        return a / b if a and b else None

    lines = ["**What the data supports.**\n"]
    if passing:
        best_i = max(passing)
        ok_c, worst, fails = c_at(best_i)
        lines.append(
            f"- **`default`**: the fastest rate of the sweep meeting (a) and (b) on the "
            f"paper-size specimen is I = {sci(best_i)}"
            + (
                f" (gap {pct(rate[best_i]['gap_median'], 1)}, "
                f"{kpa(crit[best_i]['d']['median'])} kPa "
                f"from a tenth of the rate against a replicate spread of "
                f"{kpa(crit[best_i]['s']['median'])} kPa)"
            )
            + (
                ", and there (c) holds too: no shearing damping of the sweep moves the curve "
                "beyond the spread. "
                if ok_c
                else (
                    f"; (c) fails there for {', '.join(fails)} (the damping table). "
                    if ok_c is False
                    else "; (c) was not measured at that rate. "
                )
            )
            + (
                f"The `default` preset's I = {sci(dflt.get('inertial_number'))} "
                + (
                    "is that rate."
                    if close(dflt.get("inertial_number"), best_i)
                    else "is not: set `Accuracy::Default` to the rate above."
                )
            )
            + f" Its whole run (generation to 15 %) costs {fmt(whole('default'), '.0f')} s."
        )
    else:
        di = dflt.get("inertial_number")
        d3 = c.distance(dflt, di * 0.3) if di else None
        s3 = c.spread(di * 0.3) if di else None
        sd = c.spread(di) if di else None
        lines.append(
            "- **`default`**: no rate of the sweep met both (a) and (b): (a) holds at I = "
            + ", ".join(sci(i) for i, v in sorted(crit.items()) if v["a"])
            + ", (b) fails wherever a tenth of the rate was run"
            + (
                f"; the `default` preset's I = {sci(di)} has gap "
                f"{pct(dflt.get('gap_median'), 1)} and lies {kpa(d3['median'])} kPa "
                f"({mag(d3['relative'])}) from I = {sci(di * 0.3)} (replicate spread "
                f"{kpa(sd['median']) if sd else '—'} kPa at {sci(di)}, "
                f"{kpa(s3['median']) if s3 else '—'} kPa at {sci(di * 0.3)}), "
                "a third of its rate, not a tenth; (b) and (c) at that rate are not "
                "measured here"
                if d3
                else ""
            )
            + f". Its whole run (generation to 15 %) costs {fmt(whole('default'), '.0f')} s."
        )
    if fast:
        fi = fast.get("inertial_number")
        cr = next((v for k, v in crit.items() if close(k, fi)), {})
        lines.append(
            f"- **`fast`** (factor {fmt(fast.get('factor'), 'g')}, I = {sci(fi)}): gap "
            f"{pct(fast.get('gap_median'), 1)} "
            f"({'within' if abs(fast.get('gap_median') or 1) <= GAP_LIMIT else 'beyond'} 3 %)"
            + (
                f", {kpa(cr['d']['median'])} kPa from a tenth of the rate "
                f"({'within' if cr.get('b') else 'beyond'} the spread, "
                f"{kpa(cr['s']['median'])} kPa)"
                if cr.get("d") and cr.get("s")
                else ""
            )
            + f"; shearing {fmt(ratio(dflt.get('seconds'), fast.get('seconds')), '.1f')} times "
            "cheaper than `default`, whole run "
            f"{fmt(ratio(whole('default'), whole('fast')), '.1f')} "
            "times. A preset for trends and set-up, not for first-peak values."
        )
    if acc:
        ai = acc.get("inertial_number")
        d3 = c.distance(acc, ai / 10 * 3) if ai else None  # against the next slower rate
        s3 = c.spread(ai * 0.3) if ai else None
        lines.append(
            f"- **`accurate`** (factor {fmt(acc.get('factor'), 'g')}, I = {sci(ai)}): gap "
            f"{pct(acc.get('gap_median'), 1)}; "
            + (
                f"{kpa(d3['median'])} kPa from I = {sci(ai * 0.3)} (spread there "
                f"{kpa(s3['median']) if s3 else '—'} kPa); "
                if d3
                else ""
            )
            + "a tenth of its rate was not run (see section 2). "
            f"Shearing {fmt(ratio(acc.get('seconds'), dflt.get('seconds')), '.1f')} times the "
            f"`default` cost, whole run {fmt(ratio(whole('accurate'), whole('default')), '.1f')} "
            "times; factor "
            f"{fmt(acc.get('factor'), 'g')} buys collision accuracy (impact contact time "
            f"{pct(impact.get(acc.get('factor'), {}).get('time_error'), 2)}) a quasi-static test "
            "does not need."
        )
    rationale = "\n".join(lines)

    for key, value in [
        ("PRESET_RATIONALE", rationale),
        ("NOISE_FINDINGS", noise_text),
        ("RATE_FINDINGS", rate_text),
        ("DAMPING_FINDINGS", dm_text),
        ("FACTOR_FINDINGS", factor_text),
        ("SKIN_FINDINGS", skin_text),
        ("THREAD_FINDINGS", thread_text),
    ]:
        text = text.replace(key, value)
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per cost (minimum taken)")
    ap.add_argument("--sections", help="comma-separated subset (for development)")
    ap.add_argument("--smoke", action="store_true", help="tiny specimens: a check, not a study")
    ap.add_argument("--note", help="a sentence for the page's machine line (e.g. shared load)")
    ap.add_argument("--from", dest="source", type=Path, help="re-render stored measurements")
    ap.add_argument("--out", type=Path, default=DOC, help="the page to write")
    a = ap.parse_args()
    DOCS.mkdir(exist_ok=True)
    if a.source:
        records = [json.loads(line) for line in a.source.read_text().splitlines() if line]
        if a.note:
            for r in records:
                if r["section"] == "machine":
                    r["note"] = a.note
    else:
        records = [machine(a.note)] + run_measurements(a.repeats, a.sections, a.smoke)
        data = DATA if a.out == DOC else a.out.with_suffix(".jsonl")
        data.write_text("".join(json.dumps(r) + "\n" for r in records))
    c = Curves(records)
    images = plots(records, c)
    text = render(records, images)
    a.out.write_text(text)
    print(f"wrote {a.out} and {', '.join(images)}", file=sys.stderr)


if __name__ == "__main__":
    main()
