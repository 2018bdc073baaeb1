"""The speed-accuracy study: builds and runs the measurement program
(`examples/speed_accuracy.rs`), then writes `docs/speed-accuracy.md`, its plots
(`docs/speed-accuracy-*.png`) and the raw measurements (`docs/speed-accuracy.jsonl`).

    python benches/speed_accuracy.py              # fresh runs (about 15 minutes on 2 cores)
    python benches/speed_accuracy.py --repeats 5  # more runs per cost (minimum of N)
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

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
DOC = DOCS / "speed-accuracy.md"
DATA = DOCS / "speed-accuracy.jsonl"
COMMAND = "python benches/speed_accuracy.py"
PAPER_PARTICLES = 7166  # the paper preset's specimen (README, "The paper preset")


# --------------------------------------------------------------------------------------
# Running


def head() -> str:
    return subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()


def run_measurements(repeats: int, sections: str | None) -> list[dict]:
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
    records = []
    start = time.monotonic()
    with subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, text=True) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            rec = json.loads(line)
            records.append(rec)
            brief = {k: v for k, v in rec.items() if not isinstance(v, list)}
            print(f"[{time.monotonic() - start:6.0f} s] {brief}", file=sys.stderr)
    if proc.returncode != 0:
        raise SystemExit(f"the measurement program failed with status {proc.returncode}")
    records.append({"section": "wall_clock", "seconds": time.monotonic() - start})
    return records


def paths(porcelain: str) -> list[str]:
    return [line[3:] for line in porcelain.splitlines() if line.strip()]


def machine() -> dict:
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
        "src",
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
    }


# --------------------------------------------------------------------------------------
# Formatting


def sel(records: list[dict], section: str) -> list[dict]:
    return [r for r in records if r["section"] == section]


def one(records: list[dict], section: str) -> dict:
    rs = sel(records, section)
    return rs[0] if rs else {}


def fmt(x, spec: str = ".3g", none: str = "—") -> str:
    return none if x is None else format(x, spec)


def pct(x, digits: int = 2, none: str = "—") -> str:
    return none if x is None else f"{100 * x:+.{digits}f} %"


def kpa(x, none: str = "no peak") -> str:
    return none if x is None else f"{x / 1e3:.1f}"


def rel(x, ref):
    if x is None or ref is None:
        return None
    return x / ref - 1.0


def peak_cells(r: dict, ref: dict) -> list[str]:
    """A biaxial run's first peak (kPa, strain %) and its first peak and mean q
    relative to the reference run `ref`: the columns every sweep table shares."""
    return [
        kpa(r.get("first_peak")),
        fmt(r.get("first_strain") and 100 * r["first_strain"], ".2f"),
        pct(rel(r.get("first_peak"), ref.get("first_peak")), 1),
        pct(rel(r.get("mean_q"), ref.get("mean_q")), 1),
    ]


def q_at(r: dict, strain: float):
    """q of a stored curve at an axial strain (linear interpolation), Pa."""
    es, qs = r.get("curve_strain") or [], r.get("curve_q") or []
    for k in range(1, len(es)):
        if es[k] >= strain:
            t = (strain - es[k - 1]) / (es[k] - es[k - 1])
            return qs[k - 1] + t * (qs[k] - qs[k - 1])
    return None


def strain_pct(r: dict):
    return None if r.get("first_strain") is None else 100 * r["first_strain"]


def sci(x, none: str = "—") -> str:
    """1e-3 rather than 0.001 for inertial numbers."""
    if x is None:
        return none
    m, e = f"{x:.0e}".split("e")
    return f"{m}e{int(e)}"


def mag(x, digits: int = 1) -> str:
    return "—" if x is None else f"{100 * abs(x):.{digits}f} %"


def apply_findings(text: str, records: list[dict]) -> str:
    """The prose of the page, its figures taken from the measurements."""
    impact = {r["factor"]: r for r in sel(records, "impact")}
    energy = {(r["packing"], r["factor"]): r for r in sel(records, "energy") if "energy_error" in r}
    factor = [r for r in sel(records, "factor") if "seconds" in r]
    rate = {r["inertial_number"]: r for r in sel(records, "rate")}
    damping = {r["local_damping"]: r for r in sel(records, "damping")}
    prep = {r["local_damping"]: r for r in sel(records, "damping_prepare")}
    skin = [r for r in sel(records, "skin") if "seconds" in r]
    threads = {r["threads"]: r for r in sel(records, "threads")}
    noise = sel(records, "noise")
    reference = one(records, "reference")
    pshear = {r["preset"]: r for r in sel(records, "preset_shear")}
    pfull = {r["preset"]: r for r in sel(records, "preset_full")}
    scatter = [r for r in sel(records, "scatter") if "mean_q" in r]
    slow = rate.get(1e-4, {})
    f0 = factor[0] if factor else {}
    default = next((r for r in factor if r["factor"] == 0.2), {})

    def dev(r, ref, key="mean_q"):
        return rel(r.get(key), ref.get(key))

    # Chaotic spread at the default rate: the unperturbed and the perturbed runs.
    base = [default] + [r for r in noise if r["inertial_number"] == 1e-3]
    means = [r["mean_q"] for r in base if r.get("mean_q")]
    peaks_ = [r["first_peak"] for r in base if r.get("first_peak")]
    noise_mean = (max(means) - min(means)) / min(means) if len(means) > 1 else None
    noise_peak = (max(peaks_) - min(peaks_)) / min(peaks_) if len(peaks_) > 1 else None
    fdev_peak = max((abs(dev(r, f0, "first_peak") or 0) for r in factor), default=None)
    fdev_mean = max((abs(dev(r, f0) or 0) for r in factor), default=None)
    fast = pshear.get("fast", {})
    acc = pshear.get("accurate", {})
    dflt = pshear.get("default", {})

    def ratio(a, b):
        return a.get("seconds") / b["seconds"] if a.get("seconds") and b.get("seconds") else None

    agit = None
    if energy.get(("agitated", 0.2)) and energy.get(("persistent", 0.2)):
        agit = (
            energy[("agitated", 0.2)]["energy_error"] / energy[("persistent", 0.2)]["energy_error"]
        )
    strains = ", ".join(sorted({f"{strain_pct(r):.1f} %" for r in factor if r.get("first_strain")}))
    beyond = [r["factor"] for r in factor if abs(dev(r, f0) or 0) > (noise_mean or 0)]
    if not beyond:
        biaxial_factor = (
            "The biaxial test does not see the factor: across 0.05–0.5 the mean q moves by "
            f"at most {mag(fdev_mean)} and the first peak by at most {mag(fdev_peak)}, "
            "within the spread of trajectories that differ only by rounding "
            f"({mag(noise_mean)} and {mag(noise_peak)}, section 2), while the shearing cost "
            "falls as 1/factor."
        )
    else:
        biaxial_factor = (
            "The biaxial test hardly sees the factor: the mean q moves by at most "
            f"{mag(fdev_mean)} and the first peak by at most {mag(fdev_peak)} across 0.05–0.5, "
            f"while the shearing cost falls as 1/factor; the mean q leaves the spread of "
            f"trajectories that differ only by rounding ({mag(noise_mean)}, section 2) at "
            f"factor {', '.join(f'{b:g}' for b in beyond)} — a percent or two, against the "
            "tens of percent the loading rate makes (section 3)."
        )
    biaxial_factor += (
        " The first peak can move more than the mean q because the detector may take either "
        "of two local maxima of nearly the same height "
        f"(first-peak strains seen here: {strains})."
    )
    factor_text = (
        f"**Findings.** The contact-time and overlap errors of an impact grow as the square "
        f"of the factor up to about 0.3 ({pct(impact.get(0.2, {}).get('time_error'))} at "
        f"0.2, {pct(impact.get(0.4, {}).get('time_error'))} at 0.4, "
        f"{pct(impact.get(0.5, {}).get('time_error'))} at 0.5); beyond, a contact lasts "
        f"only {impact.get(0.5, {}).get('steps_in_contact')} to "
        f"{impact.get(0.35, {}).get('steps_in_contact')} steps and the errors (and the "
        "restitution, up to "
        f"{fmt(max((r['restitution'] for r in impact.values()), default=None), '.4f')}) "
        "depend on where the steps fall. The undamped energy error is second order "
        f"throughout ({fmt(energy.get(('persistent', 0.1), {}).get('energy_error'), '.1e')} "
        f"at 0.1, {fmt(energy.get(('persistent', 0.2), {}).get('energy_error'), '.1e')} at 0.2, "
        f"{fmt(energy.get(('persistent', 0.4), {}).get('energy_error'), '.1e')} at 0.4), "
        f"{fmt(agit, '.0f')} times larger when contacts open and close. " + biaxial_factor
    )

    r2, r5, r10, r20 = (rate.get(k, {}) for k in (2e-4, 5e-4, 1e-3, 2e-3))
    early = [
        (k, r)
        for k, r in sorted(rate.items())
        if r.get("first_strain") is not None and r["first_strain"] < 0.02
    ]
    failed = [k for k, r in sorted(rate.items()) if "error" in r]
    slow_noise = [r for r in noise if r["inertial_number"] == 1e-4]
    sn = [abs(dev(r, slow) or 0) for r in slow_noise]
    slow_spread = max(sn, default=None)
    rate_text = (
        "**Findings.** The loading rate is what the biaxial result depends on. Against "
        f"I = 1e-4, the mean q is {pct(dev(r2, slow), 1)} at 2e-4, {pct(dev(r5, slow), 1)} at "
        f"5e-4, {pct(dev(r10, slow), 1)} at the default 1e-3 and {pct(dev(r20, slow), 1)} at "
        f"2e-3; the first peak {pct(dev(r10, slow, 'first_peak'), 1)} at 1e-3. At 1e-4 the "
        f"runs that differ only by rounding move the mean q by up to {mag(slow_spread)}"
        + (
            ", so 2e-4 agrees with 1e-4 within what is resolved; "
            if abs(dev(r2, slow) or 1) <= (slow_spread or 0)
            else ", so even 2e-4 is measurably faster than 1e-4; "
        )
        + "1e-4 is taken as the quasi-static value (the reference additionally uses factor "
        "0.05: "
        f"{pct(dev(reference, slow), 1)} from I = 1e-4 at 0.2). "
        + (
            "At I = "
            + ", ".join(f"{sci(k)} ({strain_pct(r):.1f} %)" for k, r in early)
            + " the first peak comes early in the strain, most likely the stress wave of "
            "the platens' sudden start rather than the material's peak; "
            if early
            else ""
        )
        + (
            f"at I >= {sci(failed[0])} the platens ({0.5 * strain_rate(failed[0]) * 0.5:.0f} m/s "
            "and more) push disks into each other beyond the engine's overlap limit and the "
            "run stops with the step and particles named. "
            if failed
            else ""
        )
        + "At 0.5 % axial strain q is already "
        f"{kpa(q_at(r10, 0.005), '—')} kPa at I = 1e-3 against {kpa(q_at(slow, 0.005), '—')} "
        "kPa at 1e-4: the faster loading makes an early shoulder in the curve, which a "
        "peak detector with a small prominence reports as a first peak (the first peaks at "
        '0.5–0.8 % strain of README "Reproducing the paper", run at I = 1e-3, may be this). '
        + "The cost is inversely proportional to I: the default rate costs a tenth of the "
        "quasi-static one. A note for the SPEC default: I = 1e-3 with local damping 0.7 is "
        "not quasi-static for this material — its mean q is "
        f"{pct(dev(r10, slow), 0)} from the slow limit (section 4 shows the damping's part "
        "in that)."
    )

    d1, d3, d7 = (damping.get(k, {}) for k in (0.1, 0.3, 0.7))
    p1, p7 = prep.get(0.1, {}), prep.get(0.7, {})
    steps_ratio = None
    if p1.get("prepare_steps") and p7.get("prepare_steps"):
        steps_ratio = p1["prepare_steps"] / p7["prepare_steps"]
    damping_text = (
        "**Findings.** Local damping opposes every particle's motion with a fraction of its "
        "unbalanced force, so at a finite rate it holds the packing back and raises the "
        "stresses: at I = 1e-3 the mean q is "
        f"{pct(dev(d7, slow), 1)} above the slow-rate value with alpha 0.7, "
        f"{pct(dev(d3, slow), 1)} with 0.3 and {pct(dev(d1, slow), 1)} with 0.1. Lower damping "
        "is thus a cheap way nearer the quasi-static result during shearing — but the "
        "preparation settles far more slowly with it ("
        f"{fmt(p1.get('prepare_steps'), 'd')} steps at 0.1 against "
        f"{fmt(p7.get('prepare_steps'), 'd')} at 0.7: "
        f"{fmt(steps_ratio, '.1f')} times the steps, {fmt(ratio(p1, p7), '.1f')} times the "
        "wall clock), and the scene has one damping coefficient for both. The presets therefore "
        "leave damping at 0.7 and reach the slow limit through the rate; a separate "
        "shearing damping would let a fast preset use this."
    )

    skin0 = next((r for r in skin if r["skin"] == 0.2), {})
    skin_dev = max((abs(dev(r, skin0) or 0) for r in skin), default=None)
    best = min(skin, key=lambda r: r["seconds"]) if skin else {}
    worst = max(skin, key=lambda r: r["seconds"]) if skin else {}
    skin_text = (
        f"**Findings.** The cost is lowest at {fmt(best.get('skin'), 'g')} mean radii "
        f"({cost(best)} s; the protocol's 0.2 takes "
        f"{cost(next((r for r in skin if r['skin'] == 0.2), {}))} s); the most expensive is "
        f"{fmt(worst.get('skin'), 'g')} ({cost(worst)} s). A small skin rebuilds the list "
        "every few steps, a large one carries pairs that never touch. The mean q of every "
        f"skin is within {mag(skin_dev)} of the 0.2 row"
        + (
            " — inside the chaotic spread — so the skin is a pure cost knob. "
            if skin_dev is not None and noise_mean is not None and skin_dev <= noise_mean
            else f" (chaotic spread {mag(noise_mean)}). "
        )
    )
    thread_text = (
        "**Findings.** 1 thread "
        f"{cost(threads.get(1, {}))} s, 2 threads {cost(threads.get(2, {}))} s "
        f"(speed-up {fmt(ratio(threads.get(1, {}), threads.get(2, {})), '.2f')}) with bitwise "
        "equal results, at about 1,800 disks on this machine (a VM whose timings vary "
        "between identical runs, two-thread ones more); the engine's scaling on large "
        "scenes is measured by the step bench (README, Performance)."
    )

    def scat():
        ms = [r["mean_q"] for r in scatter]
        if not ms:
            return ""
        return (
            f" Whole default runs of seeds 2–{1 + len(ms)} (other specimens of the same "
            f"box) give mean q {min(ms) / 1e3:.0f}–{max(ms) / 1e3:.0f} kPa, against "
            f"{kpa(pfull.get('default', {}).get('mean_q'))} kPa for seed 1: the specimen "
            "scatter. The whole runs of `fast` and `accurate` make their own specimen (the "
            "time step also drives the generation) and land at "
            f"{kpa(pfull.get('fast', {}).get('mean_q'))} and "
            f"{kpa(pfull.get('accurate', {}).get('mean_q'))} kPa — read them against that "
            "scatter, not against seed 1's value."
        )

    rationale = (
        "**What each preset costs and buys, and why these values.**\n\n"
        f"- `fast` (factor 0.4, I = 1e-3): {fmt(ratio(dflt, fast), '.1f')} times cheaper "
        "shearing than `default` (whole run "
        f"{fmt(ratio(pfull.get('default', {}), pfull.get('fast', {})), '.1f')} times) for a "
        + (
            "biaxial response the same within the chaotic spread "
            f"(mean q {pct(dev(fast, dflt), 1)}, first peak "
            f"{pct(dev(fast, dflt, 'first_peak'), 1)} from `default`; section 1). "
            if abs(dev(fast, dflt) or 1) <= (noise_mean or 0)
            else f"biaxial response {pct(dev(fast, dflt), 1)} (mean q) and "
            f"{pct(dev(fast, dflt, 'first_peak'), 1)} (first peak) from `default`'s — beyond "
            f"the chaotic spread ({mag(noise_mean)}) but small against the "
            f"{pct(dev(dflt, reference), 0)} both owe to the rate (section 1). "
        )
        + "It pays in collision accuracy: impact contact time "
        f"{pct(impact.get(0.4, {}).get('time_error'))}, undamped energy error "
        f"{fmt(energy.get(('persistent', 0.4), {}).get('energy_error'), '.1e')}. 0.4 rather "
        f"than 0.5: at 0.5 an impact lasts {impact.get(0.5, {}).get('steps_in_contact')} "
        f"steps and its contact-time error is {pct(impact.get(0.5, {}).get('time_error'))} "
        "with restitution "
        f"{fmt(impact.get(0.5, {}).get('restitution'), '.3f')}. A faster rate is not taken: "
        f"I = 2e-3 already moves the mean q by {pct(dev(r20, slow), 0)} (section 3).\n"
        "- `default` (factor 0.2, I = 1e-3): the SPEC defaults, what a scene without a preset "
        "runs. Its impact contact time is off by "
        f"{pct(impact.get(0.2, {}).get('time_error'))}; its biaxial stresses are "
        f"{pct(dev(dflt, reference), 0)} (mean q) above the quasi-static reference — the "
        "rate, not the time step.\n"
        f"- `accurate` (factor 0.1, I = 1e-4): the slowest rate measured, "
        f"{pct(dev(acc, reference), 1)} (mean q) and {pct(dev(acc, reference, 'first_peak'), 1)} "
        "(first peak) from the reference"
        + (
            ", inside the chaotic spread at that rate; "
            if abs(dev(acc, reference) or 1) <= (slow_spread or 0)
            else f" (chaotic spread at that rate {mag(slow_spread)}); "
        )
        + f"{fmt(ratio(acc, dflt), '.0f')} times the default shearing cost. I = 2e-4 would "
        "halve it but sits "
        f"{pct(dev(r2, slow), 1)} from 1e-4 (mean q); factor 0.1 doubles "
        "the cost for collision accuracy "
        f"({pct(impact.get(0.1, {}).get('time_error'))}) and energy "
        f"({fmt(energy.get(('persistent', 0.1), {}).get('energy_error'), '.0e')}) that a "
        "quasi-static test "
        "does not need but a user asking for accuracy may (generation, impacts)." + scat()
    )

    for key, value in [
        ("PRESET_RATIONALE", rationale),
        ("FACTOR_FINDINGS", factor_text),
        ("RATE_FINDINGS", rate_text),
        ("DAMPING_FINDINGS", damping_text),
        ("THREAD_FINDINGS", thread_text),
        ("SKIN_FINDINGS", skin_text),
    ]:
        text = text.replace(key, value)
    return text


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def cost(r: dict) -> str:
    return fmt(r.get("seconds"), ".2f")


def spread(rs: list[dict]) -> float:
    """Largest max/min ratio of the repeated timings: how noisy the machine was."""
    worst = 1.0
    for r in rs:
        ts = [t for t in r.get("times", []) if t]
        if len(ts) > 1:
            worst = max(worst, max(ts) / min(ts))
    return worst


# --------------------------------------------------------------------------------------
# Plots


def plots(records: list[dict]) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    impact = sel(records, "impact")
    energy = sel(records, "energy")
    factor = [r for r in sel(records, "factor") if "seconds" in r]
    rate = [r for r in sel(records, "rate") if "seconds" in r]
    noise = sel(records, "noise")

    # Time-step factor: every error against its cost.
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    a = ax[0]
    steps = [r["steps_in_contact"] for r in impact]
    a.loglog(steps, [abs(r["time_error"]) for r in impact], "o-", label="contact time")
    a.loglog(steps, [abs(r["overlap_error"]) for r in impact], "s-", label="max overlap")
    for r in impact:
        a.annotate(f"{r['factor']:g}", (r["steps_in_contact"], abs(r["time_error"])), fontsize=7)
    a.set_xlabel("steps in contact (cost of one impact)")
    a.set_ylabel("|relative error| vs Hertz")
    a.set_title("normal impact (labels: time-step factor)")
    a.legend()
    a = ax[1]
    for packing, marker in [("persistent", "o-"), ("agitated", "s-")]:
        rs = [r for r in energy if r["packing"] == packing]
        a.loglog([r["seconds"] for r in rs], [r["energy_error"] for r in rs], marker, label=packing)
        for r in rs:
            a.annotate(f"{r['factor']:g}", (r["seconds"], r["energy_error"]), fontsize=7)
    a.set_xlabel("wall clock, s (min of N)")
    a.set_ylabel("max |E - E0| / E0")
    a.set_title("undamped periodic packing, 400 disks, same simulated time")
    a.legend()
    a = ax[2]
    f0 = factor[0] if factor else {}
    for key, marker, label in [("first_peak", "o-", "first peak"), ("mean_q", "s-", "mean q")]:
        pts = [(r["seconds"], rel(r.get(key), f0.get(key)), r["factor"]) for r in factor]
        pts = [p for p in pts if p[1] is not None]
        a.semilogx([p[0] for p in pts], [100 * p[1] for p in pts], marker, label=label)
        for sec, d, f in pts:
            a.annotate(f"{f:g}", (sec, 100 * d), fontsize=7)
    default = next((r for r in factor if r["factor"] == 0.2), {})
    nd = [
        abs(rel(r.get("mean_q"), default.get("mean_q")) or 0)
        for r in noise
        if r["inertial_number"] == 1e-3
    ]
    if nd:
        a.axhspan(-100 * max(nd), 100 * max(nd), color="0.85", label="chaotic spread, mean q")
    a.legend(fontsize=8)
    a.axhline(0, color="k", lw=0.5)
    a.set_xlabel("shearing wall clock, s (min of N)")
    a.set_ylabel("% from factor 0.05")
    a.set_title("biaxial test, I = 1e-3 (labels: time-step factor)")
    fig.tight_layout()
    name = "speed-accuracy-timestep.png"
    fig.savefig(DOCS / name, dpi=110)
    plt.close(fig)
    names.append(name)

    # Loading rate.
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    a = ax[0]
    for r in rate:
        if r["inertial_number"] > 5e-3:
            continue
        a.plot(
            [100 * e for e in r["curve_strain"]],
            [q / 1e3 for q in r["curve_q"]],
            lw=1,
            label=f"I = {r['inertial_number']:g}",
        )
        if r.get("first_peak") is not None:
            a.plot(100 * r["first_strain"], r["first_peak"] / 1e3, "kx")
    a.set_xlabel("axial strain, %")
    a.set_ylabel("q, kPa")
    a.set_title("q against axial strain (x: first peak)")
    a.legend(fontsize=7)
    a = ax[1]
    base = rate[0] if rate else {}
    for key, marker, label in [("first_peak", "o-", "first peak"), ("mean_q", "s-", "mean q")]:
        pts = [(r["seconds"], rel(r.get(key), base.get(key)), r["inertial_number"]) for r in rate]
        pts = [p for p in pts[1:] if p[1] is not None]
        a.loglog([p[0] for p in pts], [100 * abs(p[1]) for p in pts], marker, label=label)
        for sec, d, i in pts:
            a.annotate(f"{i:g}", (sec, 100 * abs(d)), fontsize=7)
    sn = [abs(rel(r.get("mean_q"), base.get("mean_q")) or 0) for r in noise]
    sn = [x for r, x in zip(noise, sn, strict=True) if r["inertial_number"] == 1e-4]
    if sn:
        a.axhline(100 * max(sn), color="0.6", ls=":", label="chaotic spread at I = 1e-4")
    a.legend()
    a.set_xlabel("shearing wall clock, s (min of N)")
    a.set_ylabel("|deviation from I = 1e-4|, %")
    a.set_title("loading rate (labels: inertial number)")
    fig.tight_layout()
    name = "speed-accuracy-rate.png"
    fig.savefig(DOCS / name, dpi=110)
    plt.close(fig)
    names.append(name)

    # Damping, skin, threads.
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    damping = [r for r in sel(records, "damping") if "seconds" in r]
    prep = {r["local_damping"]: r for r in sel(records, "damping_prepare")}
    a = ax[0]
    a.plot(
        [r["local_damping"] for r in damping],
        [r["first_peak"] / 1e3 if r["first_peak"] else float("nan") for r in damping],
        "o-",
        label="first peak q",
    )
    a.plot(
        [r["local_damping"] for r in damping],
        [r["mean_q"] / 1e3 for r in damping],
        "^-",
        label="mean q",
    )
    a.legend(loc="upper center", fontsize=8)
    a.set_xlabel("local damping coefficient")
    a.set_ylabel("q, kPa (I = 1e-3)")
    b = a.twinx()
    xs = [k for k, v in prep.items() if "seconds" in v]
    b.plot(xs, [prep[k]["seconds"] for k in xs], "s--", color="C1", label="preparation cost")
    b.set_ylabel("preparation wall clock, s", color="C1")
    a.set_title("local damping")
    skin = [r for r in sel(records, "skin") if "seconds" in r]
    a = ax[1]
    a.semilogx([r["skin"] for r in skin], [r["seconds"] for r in skin], "o-")
    a.set_xticks([r["skin"] for r in skin], [f"{r['skin']:g}" for r in skin])
    a.minorticks_off()
    a.set_xlabel("Verlet skin, mean radii")
    a.set_ylabel("shearing wall clock, s (min of N)")
    b = a.twinx()
    b.loglog([r["skin"] for r in skin], [r["rebuilds"] for r in skin], "s--", color="C1")
    b.set_ylabel("list rebuilds", color="C1")
    a.set_title("neighbour skin")
    threads = [r for r in sel(records, "threads") if "seconds" in r]
    a = ax[2]
    a.bar([str(r["threads"]) for r in threads], [r["seconds"] for r in threads])
    a.set_xlabel("threads")
    a.set_ylabel("shearing wall clock, s (min of N)")
    a.set_title("thread count (results bitwise equal)")
    fig.tight_layout()
    name = "speed-accuracy-knobs.png"
    fig.savefig(DOCS / name, dpi=110)
    plt.close(fig)
    names.append(name)

    # Presets: error against cost.
    ps = [r for r in sel(records, "preset_shear") if "seconds" in r]
    refp = one(records, "reference").get("first_peak")
    if ps and refp:
        fig, a = plt.subplots(figsize=(6, 4.5))
        for r in ps:
            d = rel(r["first_peak"], refp)
            if d is None:
                continue
            a.plot(r["seconds"], 100 * abs(d), "o", ms=9)
            a.annotate(
                r["preset"], (r["seconds"], 100 * abs(d)), xytext=(6, 4), textcoords="offset points"
            )
        a.set_xscale("log")
        a.set_xlabel("shearing wall clock, s (min of N)")
        a.set_ylabel("|first peak - reference| / reference, %")
        a.set_title("presets on the study specimen")
        fig.tight_layout()
        name = "speed-accuracy-presets.png"
        fig.savefig(DOCS / name, dpi=110)
        plt.close(fig)
        names.append(name)
    return names


# --------------------------------------------------------------------------------------
# The document


def strain_rate(inertial: float) -> float:
    """Axial strain rate of an inertial number for the paper's material (d = 0.01 m,
    rho = 2650 kg/m^3, p = 300 kPa), 1/s."""
    return inertial / (0.01 * (2650.0 / 300e3) ** 0.5)


def render(records: list[dict], images: list[str]) -> str:
    m = one(records, "machine")
    setup = one(records, "setup")
    spec = one(records, "specimen")
    total = one(records, "wall_clock").get("seconds")
    n = setup.get("repeats", 1)
    impact = sel(records, "impact")
    energy = sel(records, "energy")
    factor = sel(records, "factor")
    rate = sel(records, "rate")
    noise = sel(records, "noise")
    damping = sel(records, "damping")
    prep = {r["local_damping"]: r for r in sel(records, "damping_prepare")}
    skin = sel(records, "skin")
    threads = sel(records, "threads")
    reference = one(records, "reference")
    pshear = {r["preset"]: r for r in sel(records, "preset_shear")}
    pfull = {r["preset"]: r for r in sel(records, "preset_full")}
    timed = factor + rate + damping + skin + threads + list(pshear.values())
    timed += energy + list(pfull.values())
    ratio = spread(timed)

    default = next((r for r in factor if r["factor"] == 0.2), {})
    slow = rate[0] if rate else {}
    ref_peak = reference.get("first_peak")
    ref_mean = reference.get("mean_q")
    particles = spec.get("particles", 0)

    def noise_spread(inertial: float) -> tuple[float | None, float | None]:
        base = default if inertial == 1e-3 else slow
        rs = [r for r in noise if r["inertial_number"] == inertial] + [base]
        peaks = [r.get("first_peak") for r in rs if r.get("first_peak") is not None]
        means = [r.get("mean_q") for r in rs if r.get("mean_q") is not None]
        if len(peaks) < 2:
            return None, None
        mid_p = sum(peaks) / len(peaks)
        mid_m = sum(means) / len(means)
        return (max(peaks) - min(peaks)) / mid_p, (max(means) - min(means)) / mid_m

    noise_fast = noise_spread(1e-3)
    noise_slow = noise_spread(1e-4)

    out = []
    w = out.append
    w("# Speed against accuracy, measured\n")
    w(
        "Every numerical knob of a run — time-step factor, loading rate, local damping, "
        "neighbour skin, thread count — against the error it causes and the wall-clock time "
        "it costs, and the three accuracy presets chosen from these measurements. "
        f"Regenerated from fresh runs by `{COMMAND}` (it builds and runs "
        "`examples/speed_accuracy.rs`, then writes this page, its plots and the raw "
        "measurements `docs/speed-accuracy.jsonl`).\n"
    )
    w(
        f"- **Machine**: {m.get('cpu')}, {m.get('cores')} cores, {m.get('system')}; "
        f"{m.get('rustc')}; a VM whose timings vary between identical runs.\n"
        f"- **Date**: {m.get('date')}, commit {m.get('commit')}.\n"
        f"- **Run time** of the whole study: {fmt(total and total / 60, '.1f')} min "
        f"({setup.get('threads')} threads unless stated).\n"
        f"- **Costs** are wall-clock seconds, the **minimum of {n} runs** of each "
        "measurement (the repeated runs must give bit-identical results, and do); the "
        f"largest max/min ratio among the repeats was {ratio:.2f}, which is how much the "
        "machine's load moved single timings. The errors do not depend on the load: the runs "
        "are deterministic, the same on every repeat and for any thread count.\n"
    )

    # Presets first: what a user chooses between.
    w("## The presets\n")
    w(
        '`accuracy = "fast" | "default" | "accurate"` at the top of a biaxial scene '
        "(TOML), or `--accuracy NAME` on `granhet biaxial` and `granhet run`, sets the "
        "time-step factor and the inertial number of the loading rate where the scene "
        "does not give them (explicit `material.time_step_factor`, `test.inertial_number`, "
        "`test.strain_rate` or `--rate` win). Without it the run is the `default` preset, "
        "the SPEC defaults.\n"
    )
    rows = []
    for name in ["fast", "default", "accurate"]:
        s = pshear.get(name, {})
        f = pfull.get(name, {})
        fac = s.get("factor")
        imp = next((r for r in impact if r["factor"] == fac), {})
        en = next((r for r in energy if r["factor"] == fac and r["packing"] == "persistent"), {})
        paper = None
        if s.get("seconds") and particles:
            paper = s["seconds"] * PAPER_PARTICLES / particles
        rows.append(
            [
                f"`{name}`",
                fmt(fac, "g"),
                sci(s.get("inertial_number")),
                pct(imp.get("time_error")),
                fmt(en.get("energy_error"), ".1e"),
                pct(rel(s.get("first_peak"), ref_peak), 1),
                pct(rel(s.get("mean_q"), ref_mean), 1),
                f"{fmt(s.get('steps'), 'd')} / {cost(s)}",
                f"{fmt(f.get('steps'), 'd')} / {cost(f)}",
                fmt(paper, ".0f"),
            ]
        )
    w(
        table(
            [
                "preset",
                "time-step factor",
                "inertial number",
                "impact contact-time error",
                "energy error (undamped packing)",
                "first peak vs reference",
                "mean q vs reference",
                "shearing: steps / s",
                "whole run: steps / s",
                "shearing, paper specimen (est. s)",
            ],
            rows,
        )
    )
    w("")
    w(
        f"Errors of the biaxial test are measured on one specimen ({particles} disks, "
        "below) against the **reference**: the same specimen sheared at the smallest "
        f"factor and the slowest rate of the sweeps (factor {fmt(reference.get('factor'), 'g')}, "
        f"I = {sci(reference.get('inertial_number'))}; first peak "
        f"{kpa(ref_peak)} kPa at {fmt(strain_pct(reference), '.2f')} % "
        f"strain, mean q {kpa(ref_mean)} kPa; {fmt(reference.get('steps'), 'd')} steps, "
        f"{cost(reference)} s). Trajectories that differ only by rounding spread the first "
        f"peak by {mag(noise_fast[0])} and the mean q by {mag(noise_fast[1])} (max - min) at "
        f"I = 1e-3 ({mag(noise_slow[0])} and {mag(noise_slow[1])} at I = 1e-4; section "
        "2): differences below that are not resolved. *Whole run* is generation, "
        "consolidation and shearing to 15 % of the same box with the preset from the start "
        "(its own specimen). The paper-specimen column scales the shearing cost to "
        f"{PAPER_PARTICLES} disks at the measured cost per particle-step (the steps do not "
        "depend on the specimen's size: the same disks, rate and strain).\n"
    )
    w("PRESET_RATIONALE\n")

    w("## The study specimen\n")
    w(
        f"A quarter of the paper's specimen: {setup.get('width')} m x {setup.get('height')} m "
        f"(half its width and height), {particles} disks of radius 0.005 m, the paper's "
        "material (`kn` 5e9, `ks` 5e8, friction 0.3, density 2650) and confining stress "
        "(300 kPa), made once with the defaults (placement, expansion, cycling, "
        f"consolidation and re-equilibration: {fmt(spec.get('prepare_steps'), 'd')} steps, "
        f"{fmt(spec.get('seconds'), '.1f')} s). Every shearing run restarts from that "
        "reference state with one knob changed and shears to "
        f"{100 * setup.get('final_strain', 0):.0f} % axial strain, so the specimen is the "
        "same in every row. It is small enough that the slowest rate (I = 1e-4, about "
        f"{fmt(slow.get('steps'), 'd')} steps) takes {cost(slow)} s here.\n"
    )
    w(
        "**First peak**: q is sampled every "
        f"{100 * setup.get('grid', 0.001):.1f} % of axial strain (the same resolution at "
        f"every rate), smoothed over {setup.get('smoothing')} samples, and the first local "
        "maximum with a prominence of at least "
        f"{100 * setup.get('prominence', 0.05):.0f} % of the largest q is taken "
        + (
            f"if at least {setup['min_rows_before']} samples precede it "
            if setup.get("min_rows_before")
            else ""
        )
        + "(`hetero_analysis::find_peaks`). With every sample and 2 % "
        "the wiggle of the platens' sudden start at 0.03–0.05 % strain counted as the first "
        "peak while this study was set up, and 2 % is within the chaotic spread of q. "
        "**Mean q** is q averaged over "
        "the axial strain of the whole test: the level of the curve, less sensitive to "
        "which local maximum a trajectory happens to make first.\n"
    )

    # 1. Time-step factor.
    w("## 1. Time-step factor\n")
    w(
        "The automatic step is `dt = factor * min sqrt(m/k)` (SPEC section 2). Normal "
        "impact: two disks of the paper's size at 1 m/s, `ks = 0`, no damping, against "
        "the Hertz solution (SPEC section 7; the setup of `crates/dem-core/tests/impact.rs`); "
        "its cost is the number of steps the contact lasts (a microsecond each). Energy: "
        "the undamped frictionless periodic packings of `crates/dem-core/tests/energy.rs` "
        "(400 disks; *persistent*: jitter 5e-5 m, contacts never open; *agitated*: jitter "
        "2e-4 m, contacts open and close), the maximum of |E - E0| / E0 over the same "
        "simulated time as 1e4 steps at factor 0.2, energy tracking on.\n"
    )
    rows = []
    for r in impact:
        ep = next(
            (e for e in energy if e["factor"] == r["factor"] and e["packing"] == "persistent"),
            {},
        )
        ea = next(
            (e for e in energy if e["factor"] == r["factor"] and e["packing"] == "agitated"), {}
        )
        rows.append(
            [
                fmt(r["factor"], "g"),
                str(r["steps_in_contact"]),
                pct(r["time_error"]),
                pct(r["overlap_error"]),
                fmt(r["restitution"], ".4f"),
                fmt(ep.get("energy_error"), ".2e"),
                cost(ep),
                fmt(ea.get("energy_error"), ".2e"),
                cost(ea),
            ]
        )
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
    w(
        "The biaxial test at the default rate (I = 1e-3) and damping (0.7), each factor "
        "from the same reference state; deviations from factor 0.05:\n"
    )
    f0 = factor[0] if factor else {}
    rows = []
    for r in factor:
        rows.append(
            [
                fmt(r["factor"], "g"),
                fmt(r.get("steps"), "d"),
                cost(r),
                *peak_cells(r, f0),
                kpa(r.get("global_peak")),
            ]
        )
    w(
        table(
            [
                "factor",
                "steps",
                "s",
                "first peak q, kPa",
                "at strain, %",
                "first peak vs 0.05",
                "mean q vs 0.05",
                "max q, kPa",
            ],
            rows,
        )
    )
    w("")
    w("![time-step factor](speed-accuracy-timestep.png)\n")
    w("FACTOR_FINDINGS\n")

    # 2. Noise.
    w("## 2. What a comparison of first peaks can resolve\n")
    w(
        "A sheared granular packing is chaotic: two runs that differ by a rounding error "
        "part ways after a few percent of strain. These runs change the time step by a "
        "relative 1e-9 to 1e-6 — no numerical effect — and show the spread any other "
        "change is measured against:\n"
    )
    rows = []
    for r in noise:
        base = default if r["inertial_number"] == 1e-3 else slow
        rows.append(
            [
                sci(r["inertial_number"]),
                fmt(r["perturb"], "+.0e"),
                *peak_cells(r, base),
                kpa(r.get("global_peak")),
            ]
        )
    w(
        table(
            [
                "inertial number",
                "dt changed by",
                "first peak q, kPa",
                "at strain, %",
                "vs unchanged",
                "mean q vs unchanged",
                "max q, kPa",
            ],
            rows,
        )
    )
    w("")

    # 3. Rate.
    w("## 3. Loading rate\n")
    w(
        "Inertial number `I = rate d sqrt(rho/p)` from 1e-4 to 1e-1 at the default factor "
        "and damping; deviations from the slowest rate (I = 1e-4):\n"
    )
    rows = []
    for r in rate:
        i = r["inertial_number"]
        if "error" in r:
            rows.append(
                [sci(i), fmt(strain_rate(i), ".3g"), "—", "—"]
                + [f"stopped: {r['error']}"]
                + ["—"] * 4
            )
            continue
        rows.append(
            [
                sci(i),
                fmt(strain_rate(i), ".3g"),
                fmt(r.get("steps"), "d"),
                cost(r),
                *peak_cells(r, slow),
                kpa(r.get("global_peak")),
            ]
        )
    w(
        table(
            [
                "I",
                "strain rate, 1/s",
                "steps",
                "s",
                "first peak q, kPa",
                "at strain, %",
                "first peak vs I = 1e-4",
                "mean q vs I = 1e-4",
                "max q, kPa",
            ],
            rows,
        )
    )
    w("")
    w("![loading rate](speed-accuracy-rate.png)\n")
    w("RATE_FINDINGS\n")

    # 4. Damping.
    w("## 4. Local damping\n")
    w(
        "The local damping coefficient `alpha` (default 0.7) at the default factor and "
        "rate, sheared from the same reference state; deviations from the slow-rate "
        "result (I = 1e-4, alpha 0.7). Its cost shows in the preparation (generation, "
        "consolidation and re-equilibration with that damping from the start, minimum "
        f"of {min(n, 2)} runs), not in the shearing, whose steps it does not change:\n"
    )
    rows = []
    for r in damping:
        a = r["local_damping"]
        p = prep.get(a, {})
        rows.append(
            [
                fmt(a, "g"),
                cost(r),
                *peak_cells(r, slow),
                fmt(p.get("prepare_steps"), "d") if "error" not in p else "did not settle",
                cost(p),
            ]
        )
    w(
        table(
            [
                "alpha",
                "shearing s",
                "first peak q, kPa",
                "at strain, %",
                "first peak vs slow rate",
                "mean q vs slow rate",
                "preparation steps",
                "preparation s",
            ],
            rows,
        )
    )
    w("")
    w("DAMPING_FINDINGS\n")

    # 5. Skin.
    w("## 5. Neighbour skin\n")
    w(
        "The Verlet skin (the protocol uses 0.2 mean radii, 0.001 m) at the default "
        "factor and rate. The list is rebuilt when something has moved half the skin; a "
        "larger skin rebuilds less often but carries more pairs that do not touch. The "
        "results are those of the default skin up to rounding (every row, 0.2 included, "
        "rebuilds the list at its start, which changes the pair order and so the bits):\n"
    )
    base_skin = next((r for r in skin if r["skin"] == 0.2), {})
    rows = []
    for r in skin:
        rows.append(
            [
                fmt(r["skin"], "g"),
                fmt(r["skin"] * 0.005, ".4g"),
                fmt(r.get("rebuilds"), "d"),
                fmt(r.get("pairs") and r["pairs"] / particles, ".2f"),
                cost(r),
                kpa(r.get("first_peak")),
                pct(rel(r.get("mean_q"), base_skin.get("mean_q")), 1),
            ]
        )
    w(
        table(
            [
                "skin, mean radii",
                "skin, m",
                "rebuilds",
                "pairs per particle (max)",
                "shearing s",
                "first peak q, kPa",
                "mean q vs skin 0.2",
            ],
            rows,
        )
    )
    w("")

    # 6. Threads.
    w("SKIN_FINDINGS\n")
    w("## 6. Thread count\n")
    t1 = next((r for r in threads if r["threads"] == 1), {})
    rows = []
    for r in threads:
        same = r.get("first_peak") == t1.get("first_peak") and r.get("mean_q") == t1.get("mean_q")
        speedup = None
        if r.get("seconds") and t1.get("seconds"):
            speedup = t1["seconds"] / r["seconds"]
        rows.append(
            [
                str(r["threads"]),
                cost(r),
                fmt(speedup, ".2f"),
                kpa(r.get("first_peak")),
                "yes" if same else "NO",
            ]
        )
    w(
        table(
            ["threads", "shearing s", "speed-up", "first peak q, kPa", "bitwise equal to 1 thread"],
            rows,
        )
    )
    w("")
    w("THREAD_FINDINGS\n")
    w("![damping, skin, threads](speed-accuracy-knobs.png)\n")
    if "speed-accuracy-presets.png" in images:
        w("![presets](speed-accuracy-presets.png)\n")

    w("## Reproducing\n")
    w(
        f"`{COMMAND}` (options: `--repeats N`, default {n}; `--from "
        "docs/speed-accuracy.jsonl` re-renders this page from the stored measurements "
        "without running). It needs cargo and the project's `.venv` with matplotlib "
        "(`source scripts/env.sh`). It is a benchmark: nothing of it runs in the test "
        "suite; the presets' mapping is unit-tested in `crates/dem-core/src/protocol/config.rs`.\n"
    )
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per cost (minimum taken)")
    ap.add_argument("--sections", help="comma-separated subset (for development)")
    ap.add_argument("--from", dest="source", type=Path, help="re-render stored measurements")
    a = ap.parse_args()
    DOCS.mkdir(exist_ok=True)
    if a.source:
        records = [json.loads(line) for line in a.source.read_text().splitlines() if line]
    else:
        records = [machine()] + run_measurements(a.repeats, a.sections)
        DATA.write_text("".join(json.dumps(r) + "\n" for r in records))
    images = plots(records)
    text = render(records, images)
    text = apply_findings(text, records)
    DOC.write_text(text)
    print(f"wrote {DOC.relative_to(ROOT)} and {', '.join(images)}", file=sys.stderr)


if __name__ == "__main__":
    main()
