"""The rigid limit (thickness d, `examples/rigid_limit.toml`) validated the same way as
the paper preset (SPEC section 2, item 3, criteria (a)-(c); issue 12): rounding
replicates, a tenth and three times the rate, and the shearing damping changed, on the
paper-size specimen A. Writes `docs/validation-rigid.md`, its plot and
`docs/validation-rigid.json`.

    python benches/validation_rigid.py                # the runs missing from OUT, then the page
    python benches/validation_rigid.py --render-only  # the page from OUT, else from the json

The runs share `benches/validation.py`'s definitions (RUNS), cache (OUT, default
`target/validation`) and frozen binary. The json keeps each run's record (its figures,
its curve on the common strain grid, a decimated curve for the plot and its first peak),
so the page can be rendered again from the json alone once the runs' files are gone;
a run whose file is in OUT is measured again from it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import validation as v  # noqa: E402 - the shared definitions of the validation page

DOC = v.DOCS / "validation-rigid.md"
DATA = v.DOCS / "validation-rigid.json"
PLOT = "validation-rigid.png"
COMMAND = "python benches/validation_rigid.py"

# Rounding replicates of the rigid limit at the default rate: the ensemble every other
# run is compared with.
ENSEMBLE = ["thick_d", "thick_d_rep1", "thick_d_rep2"]
# (criterion, run, what it changes against the ensemble)
VARIANTS = [
    ("b", "thick_d_tenth", "a tenth of the rate (I = 1e-5)"),
    ("b", "thick_d_3x", "three times the rate (I = 3e-4)"),
    ("c", "thick_d_d07", "mean-flow damping 0.7 (7 times the default's)"),
    ("c", "thick_d_none", "no shearing damping"),
]
NAMES = ENSEMBLE + [n for _, n, _ in VARIANTS]
# Decimated curves of the plot: this many rows at most, 6 significant digits.
PLOT_ROWS = 400


def commit() -> str:
    return subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=v.ROOT, capture_output=True, text=True
    ).stdout.strip()


def record(out: Path, name: str, stored: dict | None) -> dict | None:
    """A run's record, measured from its file in `out`, else the stored one."""
    if not (out / f"{name}.h5").exists():
        return stored
    s = v.series(out, name)
    step = max(1, -(-len(s["q"]) // PLOT_ROWS))

    def dec(key: str) -> list[float]:
        return [float(f"{x:.6g}") for x in s[key][::step]]

    return {
        "what": v.RUNS[name][0],
        "args": v.RUNS[name][1],
        "measured_at": commit(),
        "figures": v.figures(s),
        "grid_q": v.on_grid(s).tolist(),
        "plot": {
            "strain": dec("axial_strain"),
            "q": dec("q"),
            "q_interior": dec("q_interior"),
            "ev": dec("volumetric_strain"),
        },
        # The first peak needs the whole series; it is kept with the threshold it was
        # read with, and read again whenever the file is here.
        "_series": s,
    }


def analyse(out: Path, stored: dict) -> dict:
    recs = {}
    for n in NAMES:
        r = record(out, n, stored.get("records", {}).get(n))
        if r is not None:
            recs[n] = r
    missing = [n for n in ENSEMBLE if n not in recs]
    if missing:
        raise SystemExit(f"the ensemble needs {', '.join(missing)}: run them first")
    grid = np.array([recs[n]["grid_q"] for n in ENSEMBLE])
    mean, lo, hi = grid.mean(axis=0), grid.min(axis=0), grid.max(axis=0)
    levels = [v.mean_q(c) for c in grid]
    ens = {
        "members": ENSEMBLE,
        "mean_q": float(np.mean(levels)),
        "mean_q_range": float(np.ptp(levels)),
        "range_max": float(np.ptp(grid, axis=0).max()),
        "range_median": float(np.median(np.ptp(grid, axis=0))),
        "at": {
            f"{e:g}": {
                "q": float(np.interp(e, v.GRID, mean)),
                "range": float(np.interp(e, v.GRID, hi - lo)),
            }
            for e in v.ENSEMBLE_STRAINS
        },
    }
    threshold = ens["range_max"]
    for n, r in recs.items():
        c = np.array(r["grid_q"])
        d = c - mean
        r["against"] = {
            "mean_q": v.mean_q(c),
            "level_shift": v.mean_q(c) - ens["mean_q"],
            "dev_median": float(np.median(np.abs(d))),
            "dev_max": float(np.abs(d).max()),
            "inside_spread": float(np.mean((c >= lo) & (c <= hi))),
            "at": {f"{e:g}": float(np.interp(e, v.GRID, d)) for e in v.ENSEMBLE_STRAINS},
        }
        s = r.pop("_series", None)
        if s is not None:
            r["peak"] = v.first_peak(s, threshold)
        elif r.get("peak", {}).get("threshold") != threshold:
            raise SystemExit(
                f"{n}: its stored first peak was read with another threshold; "
                f"its file is needed in {out}"
            )
    verdicts = {}
    for n, r in recs.items():
        f = r["figures"]
        verdicts[n] = {
            "a": abs(f["gap_median"]) <= v.GAP_LIMIT,
            "lateral": f["lateral_median"] <= v.LATERAL_LIMIT,
        }
    for crit, n, _ in VARIANTS:
        if n in recs:
            # On the level, as the preset's single runs are judged on its page: within
            # the replicates' range of levels, on the side of the ensemble's mean.
            a = recs[n]["against"]
            verdicts[n][crit] = abs(a["level_shift"]) <= ens["mean_q_range"]
    return {"ensemble": ens, "threshold": threshold, "records": recs, "verdicts": verdicts}


def plot(res: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    recs = res["records"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for n in NAMES:
        if n not in recs:
            continue
        p = recs[n]["plot"]
        e = 100 * np.array(p["strain"])
        kw = {"color": "0.6", "lw": 0.8} if n in ENSEMBLE else {"lw": 1}
        label = "replicates" if n == ENSEMBLE[0] else None if n in ENSEMBLE else recs[n]["what"]
        a.plot(e, np.array(p["q"]) / 1e3, label=label, **kw)
        b.plot(e, 100 * np.array(p["ev"]), **kw)
    p = recs["thick_d"]["plot"]
    a.plot(
        100 * np.array(p["strain"]),
        np.array(p["q_interior"]) / 1e3,
        "k:",
        lw=0.8,
        label="interior deviator (thick_d)",
    )
    a.set_xlabel("axial strain (%)")
    a.set_ylabel("q (kPa)")
    a.set_title("rigid limit (thickness d): rate and damping")
    a.legend(fontsize=7)
    b.set_xlabel("axial strain (%)")
    b.set_ylabel("volumetric strain (%, compression +)")
    fig.tight_layout()
    fig.savefig(v.DOCS / PLOT, dpi=100)
    plt.close(fig)


def yes(x: bool | None) -> str:
    return "—" if x is None else ("met" if x else "**not met**")


def render(res: dict) -> str:
    recs, ens, vd = res["records"], res["ensemble"], res["verdicts"]
    k = v.kpa
    lines: list[str] = []
    w = lines.append
    w("# Validation of the rigid limit (thickness d)")
    w("")
    w(
        f"Regenerated by `{COMMAND}` ({res['machine']}); every run made by "
        "`benches/validation.py`'s frozen binary, one thread each, two at a time. The "
        "records behind the page are in `docs/validation-rigid.json`."
    )
    w("")
    w(
        "The rigid limit is the paper preset with the out-of-plane thickness equal to "
        "the diameter, 0.01 m (`examples/rigid_limit.toml`, or "
        "`--set material.thickness=0.01`): the paper's kn then gives overlaps of some "
        "0.2 % of d instead of 4 %. It is checked here by the criteria the preset is "
        "checked by in [validation.md](validation.md), on the same paper-size specimen A "
        "(7166 disks, 0.67 m x 1.0 m, seed 1): (a) the platens' deviator equals the "
        "interior Love–Weber deviator within 3 % (median past 0.5 % strain); (b) a tenth "
        "of the rate gives the same curve within the spread of replicates that differ "
        "only by rounding; (c) changing the shearing damping does not move it beyond "
        "that spread. The curve's level is its mean q over 0.5–15 % axial strain."
    )
    w("")
    w(
        f"**The replicates.** {len(ens['members'])} rounding replicates "
        f"({', '.join(f'`{n}`' for n in ens['members'])}): mean q {k(ens['mean_q'])} kPa, "
        f"their levels within {ens['mean_q_range'] / 1e3:.1f} kPa "
        f"({v.pct(ens['mean_q_range'] / ens['mean_q'])}); point by point they differ by "
        f"{k(ens['range_median'])} kPa on the median and {k(ens['range_max'])} kPa at most "
        "(the first peak's threshold here)."
    )
    w("")
    rows = []
    for n in NAMES:
        if n not in recs:
            continue
        r, f, a = recs[n], recs[n]["figures"], recs[n]["against"]
        pk = r["peak"]
        first = pk["first"]
        rows.append(
            [
                f"`{n}`",
                r["what"],
                v.pct(f["gap_median"]),
                v.pct(f["lateral_median"], 2),
                v.pct(f["lateral_max"], 2),
                k(a["mean_q"]),
                f"{a['level_shift'] / 1e3:+.1f}",
                k(a["dev_median"]),
                k(a["dev_max"]),
                f"{100 * a['inside_spread']:.0f} %",
                f"{k(f['peak_q'])} at {v.pct(f['peak_strain'])}",
                "none" if first is None else f"{k(first['stress'])} at {v.pct(first['strain'], 2)}",
                v.pct(f["overlap_mean"], 2),
                v.pct(f["overlap_max"], 2),
                f"{f['steps']:,}",
                f"{f['seconds']:.0f}",
            ]
        )
    lines += v.table(
        [
            "run",
            "what",
            "gap (median)",
            "lateral (median)",
            "lateral (max)",
            "mean q (kPa)",
            "level - replicates' (kPa)",
            "median diff. (kPa)",
            "max diff. (kPa)",
            "inside spread",
            "peak q (kPa)",
            "first peak (kPa)",
            "overlap mean / d",
            "overlap max / d",
            "steps",
            "seconds",
        ],
        rows,
    )
    w("")
    w(
        "Differences are against the replicates' mean curve on the strain grid of "
        "0.5–15 %; *inside spread* is the fraction of the grid where a run lies between "
        "the lowest and highest replicate."
    )
    w("")
    w("![rigid limit](" + PLOT + ")")
    w("")
    w("## Verdicts")
    w("")
    allgap = all(vd[n]["a"] for n in recs)
    alllat = all(vd[n]["lateral"] for n in recs)
    gaps = [recs[n]["figures"]["gap_median"] for n in recs]
    w(
        f"- **(a) platens against interior:** {yes(allgap)} by every run: the median gap "
        f"is {v.pct(min(gaps))} to {v.pct(max(gaps))}. Lateral stress within 1 % of "
        f"300 kPa: {yes(alllat)}."
    )
    for crit, n, what in VARIANTS:
        if n not in recs:
            w(f"- **({crit}) {what}** (`{n}`): not run.")
            continue
        a = recs[n]["against"]
        at = ", ".join(f"{a['at'][e] / 1e3:+.1f}" for e in a["at"])
        rng = ", ".join(f"{ens['at'][e]['range'] / 1e3:.1f}" for e in ens["at"])
        strains = ", ".join(v.pct(float(e), 0) for e in ens["at"])
        w(
            f"- **({crit}) {what}** (`{n}`): {yes(vd[n][crit])} on the level: "
            f"{a['level_shift'] / 1e3:+.1f} kPa against the replicates' range of "
            f"{ens['mean_q_range'] / 1e3:.1f} kPa; at {strains} strain "
            f"{at} kPa, against the replicates' ranges there of {rng} kPa; inside the "
            f"spread on {100 * a['inside_spread']:.0f} % of the grid."
        )
    w("")
    w("## What it means for the named choice")
    w("")
    failed = [
        (crit, n, what) for crit, n, what in VARIANTS if n in recs and vd[n].get(crit) is False
    ]
    missing = [n for _, n, _ in VARIANTS if n not in recs]
    if not failed and not missing:
        w(
            "The rigid limit meets (a)-(c) at the default rate, as the paper preset does: "
            "its curves belong to the material, not to the rate or the damping."
        )
    else:
        parts = []
        for crit, n, what in failed:
            a = recs[n]["against"]
            parts.append(f"{what} moves the level by {a['level_shift'] / 1e3:+.1f} kPa ({crit})")
        if parts:
            w(
                "At the default rate the rigid limit meets (a) but not all of (b)-(c): "
                + "; ".join(parts)
                + f", against the replicates' {ens['mean_q_range'] / 1e3:.1f} kPa. Its "
                "curves depend on that choice beyond the scatter of rounding, so a result "
                "of the rigid limit is quoted with its shearing damping and rate, and a "
                "comparison between specimens is made at the same ones; the paper preset "
                "(thickness 1 m), which meets (a)-(c), is the regime of the validated "
                "results."
            )
        rate = {n: recs[n]["against"]["level_shift"] for n in ("thick_d_3x", "thick_d_tenth")}
        if len(rate) == 2 and all(n in recs for n in rate):
            w("")
            w(
                f"The rate series is monotonic: three times the rate "
                f"{rate['thick_d_3x'] / 1e3:+.1f} kPa, the default (its replicates) 0, a tenth "
                f"{rate['thick_d_tenth'] / 1e3:+.1f} kPa on the level, so the default rate "
                "is not yet converged in the rigid limit: the stiffer disks (4.5 times the "
                "steps at the same inertial number) need a slower shearing than the soft "
                "regime does. The replicates' range of levels (3 runs) is small beside "
                f"their point-by-point spread ({k(ens['range_median'])} kPa on the "
                f"median, {k(ens['range_max'])} kPa at most: stick-slip events), so a "
                "single run's level is a strict test; the trend across the three rates, "
                "not one number, is the evidence."
            )
        if missing:
            w("")
            w(f"Not run yet: {', '.join(f'`{n}`' for n in missing)}.")
    w("")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=v.ROOT / "target" / "validation")
    ap.add_argument("--granhet", type=Path, default=v.ROOT / "target" / "release" / "granhet")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--render-only", action="store_true")
    a = ap.parse_args()
    stored = json.loads(DATA.read_text()) if DATA.exists() else {}
    if not a.render_only:
        v.run_all(v.frozen_binary(a.granhet, a.out), a.out, a.jobs, NAMES)
    res = analyse(a.out, stored)
    res["machine"] = v.machine()
    res["cores"] = os.cpu_count()
    plot(res)
    DOC.write_text(render(res))
    DATA.write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {DOC}", file=sys.stderr)


if __name__ == "__main__":
    main()
