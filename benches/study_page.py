"""Writes `docs/study.md` from a finished study directory (default: the quick study
in `target/study/quick`, made by
`python -m pygranhet study examples/heterogeneity_study.toml --out target/study/quick --quick`):
the family map (mean degrees, porosity, coordination and psi6 against each family's
knob, `docs/study-families.png`), the fits of `summary.json` and the study's figure
(`docs/study-quick.png`), and the scaling of `docs/study-scaling.json` when present.

    python benches/study_page.py [--study DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from validation import table  # noqa: E402 - the markdown tables of the validation page

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
COVARIATES = [
    ("mean_h_r", "mean h_r"),
    ("mean_h_t", "mean h_t"),
    ("porosity", "porosity"),
    ("mechanical_coordination", "mech. coordination"),
    ("psi6", "psi6"),
]
KNOBS = {
    "random": "seed",
    "generation_friction": "specimen.friction",
    "hexagonal": "specimen.perturbation (radii)",
    "vacancies": "specimen.vacancies",
    "polydisperse": "radius half-range / mean",
}


def rows_of(d: Path) -> list[dict]:
    import pyarrow.parquet as pq

    return pq.read_table(d / "results.parquet").to_pylist()


def fam_map(rows: list[dict]) -> list[list[str]]:
    out = []
    for fam in dict.fromkeys(r["family"] for r in rows):
        mine = [r for r in rows if r["family"] == fam]
        for li in sorted({r["level_index"] for r in mine}):
            at = [r for r in mine if r["level_index"] == li]
            lv = at[0]["level"]
            cells = [f"`{fam}`", "—" if not math.isfinite(lv) else f"{lv:g}", str(len(at))]
            for key, _ in COVARIATES:
                v = np.array([r[key] for r in at])
                cells.append(f"{v.mean():.3f}" + (f" ± {v.std(ddof=1):.3f}" if len(v) > 1 else ""))
            cells.append(f"{np.mean([r['particles'] for r in at]):.0f}")
            out.append(cells)
    return out


def plot_map(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fams = [f for f in dict.fromkeys(r["family"] for r in rows) if f != "random"]
    fig, axes = plt.subplots(len(COVARIATES), len(fams), figsize=(3.2 * len(fams), 11))
    axes = np.atleast_2d(axes)
    for j, fam in enumerate(fams):
        mine = [r for r in rows if r["family"] == fam]
        for i, (key, label) in enumerate(COVARIATES):
            ax = axes[i][j]
            x = [r["level"] for r in mine]
            ax.plot(x, [r[key] for r in mine], "o", ms=4)
            rnd = [r[key] for r in rows if r["family"] == "random"]
            if rnd:
                ax.axhspan(min(rnd), max(rnd), color="0.85", label="random (seeds)")
            if i == len(COVARIATES) - 1:
                ax.set_xlabel(KNOBS.get(fam, "level"))
            if j == 0:
                ax.set_ylabel(label)
            if i == 0:
                ax.set_title(fam)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def fmt(x: float | None, spec: str = ".3g") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def fit_rows(summary: dict) -> list[list[str]]:
    out = []
    for group, fits in summary["fits"].items():
        for name, f in fits.items():
            if f.get("slope") is None:
                out.append([group, f"`{name}`", str(f["n"])] + ["—"] * 6 + [f["verdict"]])
                continue
            lo, hi = f["slope_ci95"]
            out.append(
                [
                    group,
                    f"`{name}`",
                    str(f["n"]),
                    f"{f['slope'] / 1e3:+.0f} ± {f['slope_se'] / 1e3:.0f}",
                    f"[{lo / 1e3:+.0f}, {hi / 1e3:+.0f}]",
                    fmt(f["r_squared"], ".2f"),
                    fmt(f["p_value"], ".2g"),
                    fmt(f.get("partial_r"), ".2f"),
                    fmt(f.get("partial_p_value"), ".2g"),
                    f["verdict"],
                ]
            )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=ROOT / "target" / "study" / "quick")
    a = ap.parse_args()
    rows = rows_of(a.study)
    from pygranhet import study

    default = ROOT / "examples" / "heterogeneity_study.toml"
    n_full = len(study.load(default).specimens)
    n_quick = len(study.load(default, quick=True).specimens)
    summary = json.loads((a.study / "summary.json").read_text())
    plot_map(rows, DOCS / "study-families.png")
    shutil.copy2(a.study / "study.png", DOCS / "study-quick.png")
    scaling = DOCS / "study-scaling.json"
    sc = json.loads(scaling.read_text()) if scaling.exists() else None
    hr = [r["mean_h_r"] for r in rows]
    first = [r for r in rows if r["first_peak_q"] is not None and math.isfinite(r["first_peak_q"])]
    distinct = [r for r in first if not r["first_peak_is_global"]]
    fa = summary["fits"]["all"]
    g = fa["global_peak_q~mean_h_r"]
    f1 = fa["first_peak_q~mean_h_r"]
    secs = sum(v["seconds"] for v in summary["runs"].values())
    kinds = [v["how"] for v in summary["runs"].values()]
    how = ", ".join(f"{kinds.count(k)} {k}" for k in dict.fromkeys(kinds))
    lines: list[str] = []
    w = lines.append
    w("# The heterogeneity study")
    w("")
    w(
        "The paper's claim is a linear relation between a packing's mean heterogeneity and "
        "its first peak stress; its four specimens differ only in their seed, which cannot "
        "test it (SPEC section 9). `pygranhet.study` runs designed families of specimens "
        "that span heterogeneity, each through the biaxial test at the default (quasi-"
        "static) preset, analyses every run file, and fits the peaks against mean h_r and "
        "h_t with porosity and coordination as covariates."
    )
    w("")
    w("## Running a study")
    w("")
    w("On a laptop or one machine (a dask `LocalCluster`, one worker process per core):")
    w("")
    w("```")
    w("python -m pygranhet study examples/heterogeneity_study.toml --out study")
    w("python -m pygranhet study examples/heterogeneity_study.toml --out quick --quick")
    w("```")
    w("")
    w(
        "The dashboard link is printed, then a progress bar over specimens. `--workers N` "
        "sizes the local cluster, `--serial` runs without dask. From Python: "
        "`pygranhet.study.run('examples/heterogeneity_study.toml', 'study')`."
    )
    w("")
    w(
        "On a cluster, start a scheduler and workers (one thread each: the engine of a "
        "task is one thread; `RAYON_NUM_THREADS=1`) and pass the scheduler's address; "
        "`DIR` must be on a file system every worker sees:"
    )
    w("")
    w("```")
    w("dask scheduler --scheduler-file sched.json           # on one node")
    w("RAYON_NUM_THREADS=1 dask worker --scheduler-file sched.json --nthreads 1 --nworkers 8")
    w("python -m pygranhet study STUDY.toml --out DIR --scheduler tcp://HOST:8786")
    w("```")
    w("")
    w(
        "With a batch system, `dask-jobqueue` starts the workers as jobs "
        "(`SLURMCluster(cores=1, processes=1, memory='2GB', job_script_prologue=["
        "'export RAYON_NUM_THREADS=1'])`, `cluster.scale(jobs=32)`) and "
        "`dask.distributed.SSHCluster` over SSH; give `--scheduler` the cluster's "
        "`scheduler_address`."
    )
    w("")
    w(
        "A study directory holds `runs/<id>.toml` and `runs/<id>.h5` per specimen (`id` "
        "= family, level index, seed), `results.parquet` and `results.csv` (one row per "
        "specimen, in the study's order), `summary.json` (the fits, and how each run was "
        "obtained and its seconds), `study.png` and `study.toml`. A rerun skips the "
        "complete runs and resumes those left as `.h5.part`; a worker killed mid-task is "
        "retried by dask and resumes the run it left; another study in the same "
        "directory is refused, and so is a bad study file, naming the key, before "
        "anything runs. The engine is deterministic, so the table is the same bit for "
        "bit serially, on a LocalCluster, on a real scheduler with separate workers, and "
        "after a worker or the client was killed (tests/python/test_study.py)."
    )
    w("")
    w(
        "The study file's keys are documented in `pygranhet.study`; "
        "`examples/heterogeneity_study.toml` is the default study: random packings "
        "(8 seeds), generation friction 0–0.5, hexagonal lattices perturbed by 0.5 % to "
        "20 % of d, a perturbed lattice with 1–20 % vacancies and radii ±5 % to ±20 %, "
        f"three seeds per level ({n_full} specimens of about 2,600 disks to 10 %); "
        f"`--quick` makes it {n_quick} specimens of about 640 disks (0.2 m x 0.3 m) to "
        "8 %, two seeds each."
    )
    w("")
    w("## The quick study")
    w("")
    w(
        "`python -m pygranhet study examples/heterogeneity_study.toml --out "
        "target/study/quick --quick`, then `python benches/study_page.py`: "
        f"{len(rows)} specimens over {len(summary['families'])} families in "
        f"{summary['wall_seconds']:.0f} s of wall clock on {summary['execution']} "
        f"({secs:.0f} s of runs and analyses, {how}). "
        f"Mean h_r spans {min(hr):.3f} to {max(hr):.3f}."
    )
    w("")
    w("### Which knob reaches which range")
    w("")
    w(
        "At the start of shearing, mean ± standard deviation over the seeds of each level "
        "(for `random`, over its seeds):"
    )
    w("")
    lines += table(["family", "level", "n"] + [c[1] for c in COVARIATES] + ["disks"], fam_map(rows))
    w("")
    w("![family map](study-families.png)")
    w("")
    w("### The peaks against heterogeneity")
    w("")
    w(
        f"The first peak is SPEC section 5's detector with the study's threshold "
        f"({summary['analysis']['min_prominence'] / 1e3:.0f} kPa): {len(first)} of "
        f"{len(rows)} specimens have one, {len(distinct)} of them before the global "
        "maximum. The threshold is the largest difference between rounding replicates of "
        "the paper-size specimen; the quick specimens' own rounding spread is not "
        "measured here, and smaller specimens scatter more, so some of their first "
        "peaks may be within it. Slopes in kPa per unit of mean h (± standard error), their 95 % "
        "bootstrap interval, R², the p-value of Pearson's r, the partial correlation "
        "controlling for porosity and mechanical coordination and its p-value; the "
        "verdict is `resolved` when the standard error is below a quarter of |slope|, "
        "`zero` when the interval holds 0 and its widest slope moves the peak over the "
        "h span by less than the peaks' standard deviation, else `unresolved`:"
    )
    w("")
    lines += table(
        [
            "specimens",
            "fit",
            "n",
            "slope (kPa)",
            "95 % interval",
            "R²",
            "p",
            "partial r",
            "partial p",
            "verdict",
        ],
        fit_rows(summary),
    )
    w("")
    w("![quick study](study-quick.png)")
    w("")
    w("### What it says about the paper's claim")
    w("")
    claim = []
    if g.get("slope") is not None:
        claim.append(
            f"Over all {g['n']} specimens the global peak falls with mean h_r: "
            f"{g['slope'] / 1e3:+.0f} ± {g['slope_se'] / 1e3:.0f} kPa per unit h_r, R² "
            f"{g['r_squared']:.2f}" + "."
            if g["slope"] < 0
            else f"Over all {g['n']} specimens the global peak against mean h_r has a "
            f"slope of {g['slope'] / 1e3:+.0f} ± {g['slope_se'] / 1e3:.0f} kPa per unit "
            f"h_r, R² {g['r_squared']:.2f}."
        )
    if f1.get("slope") is not None:
        claim.append(
            f"The first peak, where there is one ({f1['n']} specimens), gives "
            f"{f1['slope'] / 1e3:+.0f} ± {f1['slope_se'] / 1e3:.0f} kPa per unit h_r "
            f"(verdict {f1['verdict']})."
        )
    else:
        claim.append(
            "Too few specimens have a first peak distinct enough for a fit of the first "
            "peak: on these quasi-static curves the paper's first peak is mostly the "
            "global one."
        )
    gt = fa["global_peak_q~mean_h_t"]
    for name, ft in (("h_r", g), ("h_t", gt)):
        if "partial_p_value" in ft:
            held = ft["partial_p_value"] < 0.05
            claim.append(
                f"Holding porosity and coordination, the global peak's partial correlation "
                f"with mean {name} is {ft['partial_r']:.2f} (p {ft['partial_p_value']:.2g}): "
                + (
                    f"{name} carries information beyond density."
                    if held
                    else "its relation with the peak is explained by density and "
                    "coordination at this sample size."
                )
            )
    gd = summary["fits"].get("disordered", {}).get("global_peak_q~mean_h_r", {})
    if gd.get("slope") is not None:
        text = (
            f"Without the nearly perfect lattices (mean h_r below 0.05; {gd['n']} specimens "
            f"left), the global peak's slope is {gd['slope'] / 1e3:+.0f} ± "
            f"{gd['slope_se'] / 1e3:.0f} kPa per unit h_r, R² {gd['r_squared']:.2f} "
            f"(verdict {gd['verdict']})"
        )
        if "partial_p_value" in gd:
            text += (
                f"; holding porosity and coordination, its partial correlation is "
                f"{gd['partial_r']:.2f} (p {gd['partial_p_value']:.2g}): "
                + (
                    "among disordered packings too, h_r carries information beyond density."
                    if gd["partial_p_value"] < 0.05
                    else "among disordered packings the relation is carried by density and "
                    "coordination, and the all-specimen partial correlation comes from the "
                    "lattices."
                )
            )
        claim.append(text + ("" if text.endswith(".") else "."))
    fd = summary["fits"].get("disordered", {}).get("first_peak_q~mean_h_r", {})
    if fd.get("slope") is not None and "partial_p_value" in fd:
        claim.append(
            f"The first peak, the paper's quantity, keeps its relation without the lattices: "
            f"{fd['slope'] / 1e3:+.0f} ± {fd['slope_se'] / 1e3:.0f} kPa per unit h_r over "
            f"{fd['n']} specimens, partial correlation {fd['partial_r']:.2f} (p "
            f"{fd['partial_p_value']:.2g})"
            + (
                ", beyond what density and coordination explain."
                if fd["partial_p_value"] < 0.05
                else ", which density and coordination explain."
            )
            if fd["verdict"] == "resolved"
            else f"Without the lattices the first peak's slope is not resolved ({fd['n']} "
            "specimens)."
        )
    if distinct:
        claim.append(
            f"Only {len(distinct)} of the {len(first)} first peaks come before the global "
            "maximum; the others are the global maximum itself, so the first-peak fit is "
            "mostly a fit of global maxima."
        )
    gaps = []
    for fam in dict.fromkeys(r["family"] for r in rows):
        a = [r["characterization_size_over_d"] for r in rows if r["family"] == fam]
        b = [r["null_characterization_size_over_d"] for r in rows if r["family"] == fam]
        a = [x for x in a if x is not None and math.isfinite(x)]
        b = [x for x in b if x is not None and math.isfinite(x)]
        if a and b:
            gaps.append(abs(float(np.median(a)) - float(np.median(b))))
    if gaps:
        claim.append(
            "The couple-stress characterization size is within "
            f"{max(gaps):.1f} d of its null model's in every family (at 5 %): at the start "
            "of shearing it measures the decay of uncorrelated couples, not a material "
            "length."
        )
    claim.append(
        "Heterogeneity and density move together across the families (the map above), "
        "so the partial correlation is the figure that separates them. These are small "
        "specimens (about 640 disks, two seeds a level; `generation_friction` 0.1 is the "
        "random family's own scene, so those two specimens appear in both); the full "
        "study's larger specimens and three seeds a level are the measurement to quote."
    )
    w(" ".join(claim))
    w("")
    w("### The characterization size against its null model")
    w("")
    w(
        "Per family, the median over specimens of the couple-stress characterization "
        "size (R/d at which J(mu_R)/J(mu at R = d) stays below 5 %, and read on the same "
        "curve at 2 % and 10 %) at the start of shearing, beside the same for the null "
        "model, the contacts' tangential-force signs shuffled (uncorrelated couples, the "
        "pure R^-3 decay). A size is a material length only where it differs from the "
        "null model's:"
    )
    w("")
    cs_rows = []
    for fam in dict.fromkeys(r["family"] for r in rows):
        mine = [r for r in rows if r["family"] == fam]
        cells = [f"`{fam}`", str(len(mine))]
        for tag in ("", "null_"):
            for suffix in ("_t02", "", "_t10"):
                v = [r.get(f"{tag}characterization_size_over_d{suffix}") for r in mine]
                v = [x for x in v if x is not None and math.isfinite(x)]
                cells.append(f"{np.median(v):.1f}" if v else "—")
        cs_rows.append(cells)
    lines += table(
        ["family", "n", "size 2 %", "size 5 %", "size 10 %", "null 2 %", "null 5 %", "null 10 %"],
        cs_rows,
    )
    w("")
    w("## Scaling")
    w("")
    if sc:
        w(
            f"`{sc['command']}`: {sc['specimens']} specimens on a LocalCluster, best of "
            f"{len(sc['seconds']['1'])}: 1 worker {sc['best']['1']:.1f} s, 2 workers "
            f"{sc['best']['2']:.1f} s, {sc['speedup']:.2f}x on {sc['cores']} cores; the "
            f"two tables {'are' if sc['tables_identical'] else 'are NOT'} identical."
        )
    else:
        w("`python benches/study_scaling.py` has not been run on this page's machine yet.")
    w("")
    (DOCS / "study.md").write_text("\n".join(lines))
    print("wrote docs/study.md")


if __name__ == "__main__":
    main()
