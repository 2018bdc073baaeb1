"""The paper's figures reproduced (Wang and Chu 2016, see SPEC): specimens A–D run
through the biaxial test, analysed and drawn, with every number behind the figures
in ``summary.json``.

``python -m pygranhet paper --out DIR`` (or ``examples/paper.py``) calls
:func:`main`; :func:`run` is the same from Python. ``--quick`` runs reduced
specimens (the same material, confining stress and seeds on a small box, to a
shorter final strain) so the whole set is made in about a minute.

What is computed, per specimen, on its run file (``DIR/runs/specimen_<x>.h5``):

- heterogeneous degrees at the reference state (the start of shearing), inside the
  walls of that state (:class:`~pygranhet.analysis.Heterogeneity`);
- first and global peaks of ``q`` against axial strain over the shearing
  (:class:`~pygranhet.analysis.FirstPeak`, SPEC defaults);
- the largest relative deviation of the lateral stress from the confining stress
  over the shearing (the servo's error);
- the shear band of every snapshot of the shearing, strain from the reference
  (:class:`~pygranhet.analysis.BandTrack`), its final inclination and thickness;
- couple-stress volume averages at the reference state and the characterization
  size (:class:`~pygranhet.analysis.CoupleStressSize`) [choice: the state before
  any deviatoric loading, common to all four specimens];
- force chains of specimen A at the reference and at the snapshot nearest its first
  peak (:class:`~pygranhet.analysis.ForceChains`);

and across specimens the first peak against mean ``h_r`` and mean ``h_t``
(:class:`~pygranhet.analysis.PeakRegression`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pygranhet import _native
from pygranhet.analysis import (
    LABELS,
    BandTrack,
    CoupleStressSize,
    FirstPeak,
    ForceChains,
    Heterogeneity,
    ParticleStrain,
    PeakRegression,
    ShearBand,
    histogram_bins,
    plot_histograms,
)
from pygranhet.experiments import biaxial
from pygranhet.files import RunFile, Snapshot, open_run

#: The specimens of the paper and their seeds (``examples/specimen_a..d.toml``: the
#: paper preset, differing only in the seed).
SPECIMENS: tuple[str, ...] = ("A", "B", "C", "D")
SEEDS: dict[str, int] = {"A": 1, "B": 2, "C": 3, "D": 4}

#: Resolution of every figure, dots per inch.
DPI = 100
#: Every figure written, with its size in inches (width, height); the PNG is
#: ``round(width * DPI)`` by ``round(height * DPI)`` pixels.
FIGURES: dict[str, tuple[float, float]] = {
    "heterogeneity_A.png": (15.0, 4.5),
    "heterogeneity_histograms.png": (12.0, 4.5),
    "strain_maps_A.png": (16.0, 5.0),
    "force_chains_A.png": (11.0, 6.0),
    "stress_strain.png": (12.0, 4.5),
    "band_tracking.png": (12.0, 4.5),
    "peak_regression.png": (12.0, 4.5),
    "couple_stress_size.png": (11.0, 8.0),
}
SUMMARY = "summary.json"

#: What ``--quick`` changes in each specimen's scene: a 0.25 m x 0.375 m box (about
#: 1000 disks instead of 8500) sheared to 12 % axial strain, snapshots every 3 %.
QUICK: dict[str, dict[str, Any]] = {
    "specimen": {"width": 0.25, "height": 0.375},
    "test": {"final_strain": 0.12},
    "output": {"snapshot_strains": [0.0, 0.03, 0.06, 0.09, 0.12]},
}

#: The first-peak detector of every specimen (SPEC section 5): the curve read on the
#: rows by strain (0.02 %), a first peak only where q then falls by at least
#: ``min_prominence`` Pa: 63 kPa, the largest difference at one strain between four
#: rounding-perturbed replicates of the paper-size specimen A at the default preset,
#: measured by ``python benches/validation.py`` (docs/validation.md, "The first
#: peak"). The same parameters serve the quick specimens, whose own spread is not
#: measured.
FIRST_PEAK: dict[str, Any] = {"min_prominence": 63e3, "strain_step": 2e-4}

#: Strain maps are drawn at this many snapshots of the shearing, evenly spread.
N_STRAIN_MAPS = 4


def _toml_value(v: Any, key: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"scene key `{key}` = {v!r} is not finite")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x, key) for x in v) + "]"
    raise ValueError(f"scene key `{key}` has a value of type {type(v).__name__}")


def _toml_dumps(d: dict[str, Any], prefix: str = "") -> str:
    """TOML text of a scene (scalars, arrays and tables of them)."""
    lines = [f"{k} = {_toml_value(v, prefix + k)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"\n[{prefix}{k}]")
            lines.append(_toml_dumps(v, f"{prefix}{k}."))
    return "\n".join(lines)


def scene_text(scene: dict[str, Any], quick: bool) -> str:
    """The TOML of a specimen's scene, with the :data:`QUICK` overrides when
    ``quick``.

    Examples
    --------
    >>> from pygranhet.paper import scene_text
    >>> print(scene_text({"seed": 2, "material": {"friction": 0.3}}, quick=True), end="")
    seed = 2
    <BLANKLINE>
    [material]
    friction = 0.3
    <BLANKLINE>
    [specimen]
    width = 0.25
    height = 0.375
    <BLANKLINE>
    [test]
    final_strain = 0.12
    <BLANKLINE>
    [output]
    snapshot_strains = [0.0, 0.03, 0.06, 0.09, 0.12]
    """
    merged = {k: (dict(v) if isinstance(v, dict) else v) for k, v in scene.items()}
    if quick:
        for table, values in QUICK.items():
            sub = merged.setdefault(table, {})
            if not isinstance(sub, dict):
                raise ValueError(f"scene key `{table}` must be a table")
            sub.update(values)
    return _toml_dumps(merged) + "\n"


def outputs(out: str | os.PathLike[str]) -> list[Path]:
    """Every path :func:`run` writes under ``out``."""
    d = Path(out)
    runs = [
        d / "runs" / f"specimen_{k.lower()}{ext}"
        for k in SPECIMENS
        for ext in (".toml", ".h5", ".xdmf")
    ]
    return [d / name for name in FIGURES] + [d / SUMMARY] + runs


def _finite(x: Any) -> Any:
    """JSON-safe: NaN and infinities become None, NumPy scalars Python numbers."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    if isinstance(x, np.ndarray):
        return _finite(x.tolist())
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    return x


def _evenly(items: Sequence[Any], n: int) -> list[Any]:
    if len(items) <= n:
        return list(items)
    idx = np.unique(np.round(np.linspace(0, len(items) - 1, n)).astype(int))
    return [items[i] for i in idx]


class _Specimen:
    """One specimen's run file and analyses."""

    def __init__(self, name: str, run: RunFile) -> None:
        self.name, self.run = name, run
        shear = run.shear_snapshots()
        if len(shear) < 2:
            raise ValueError(f"{run.path}: fewer than two snapshots of the shearing")
        self.reference: Snapshot = shear[0]
        self.box = run.box(self.reference)
        self.confining = float(tomllib.loads(run.scene)["test"]["confining_stress"])
        self.rows = run.shear_rows()
        self.het = Heterogeneity().compute(self.reference.positions, self.reference.radii, self.box)
        e = self.rows["axial_strain"]
        self.peak = FirstPeak(**FIRST_PEAK).compute(
            e,
            self.rows["q"],
            volumetric=self.rows["volumetric_strain"],
            sliding=self.rows["sliding_fraction"],
        )
        self.first = self.peak.first
        lateral = self.rows["sigma_lateral"]
        self.lateral_deviation = float(np.max(np.abs(lateral - self.confining)) / self.confining)
        self.track = BandTrack().compute(run)
        ref_contacts = run.contacts(self.reference)
        self.couple = CoupleStressSize().compute(
            self.reference.positions, self.reference.radii, ref_contacts, self.box
        )

    def summary(self) -> dict[str, Any]:
        inc = self.het.included
        h_r, h_t = self.het.h_r[inc], self.het.h_t[inc]
        t = self.track
        return {
            "seed": self.run.seed,
            "particles": int(self.reference.radii.size),
            "mean_diameter": float(2 * np.mean(self.reference.radii)),
            "confining_stress": self.confining,
            "reference_box": [list(self.box[0]), list(self.box[1])],
            "heterogeneity": {
                "n_included": self.het.n_included,
                "mean_h_r": self.het.mean_h_r,
                "std_h_r": float(np.std(h_r)),
                "mean_h_t": self.het.mean_h_t,
                "std_h_t": float(np.std(h_t)),
            },
            "first_peak": None
            if self.first is None
            else {"strain": self.first["strain"], "q": self.first["stress"]},
            "first_peak_note": "no first peak distinct from the global maximum: q never "
            "falls by the threshold before it rises past an earlier maximum"
            if self.first is None
            else (
                "the first peak is the global maximum"
                if self.first["strain"] == self.peak.global_strain
                else "a first peak before the global maximum"
            ),
            "global_peak": {"strain": self.peak.global_strain, "q": self.peak.global_stress},
            "peak_markers": {
                k: getattr(self.peak, k)
                for k in ("dilatancy_onset", "max_dilatancy_rate", "sliding_jump")
            },
            "final_axial_strain": float(self.rows["axial_strain"][-1]),
            "final_volumetric_strain": float(self.rows["volumetric_strain"][-1]),
            "lateral_stress_max_deviation": self.lateral_deviation,
            "band": {
                "axial_strain": float(t.axial_strain[-1]),
                "inclination_deg": float(t.inclination[-1]),
                "thickness": float(t.thickness[-1]),
                "mode": t.modes[-1],
                "track": {
                    "axial_strain": t.axial_strain,
                    "inclination_deg": t.inclination,
                    "thickness": t.thickness,
                    "fraction": t.fraction,
                    "mode": t.modes,
                },
            },
            "couple_stress": {
                "axial_strain": 0.0,
                "characterization_size": self.couple.characterization_size,
                "characterization_size_over_d": self.couple.characterization_size_over_d,
                "threshold": self.couple.threshold,
            },
        }


def _regression(
    specimens: list[_Specimen], field: str, peak: str = "first"
) -> tuple[PeakRegression | None, dict]:
    """The first peak (or, with ``peak="global"``, the global maximum) against the
    specimens' mean ``field``; None when fewer than three specimens have one."""
    if peak == "global":
        have = list(specimens)
        y = [s.peak.global_stress for s in have]
    else:
        have = [s for s in specimens if s.first is not None]
        y = [s.first["stress"] for s in have if s.first is not None]
    x = [getattr(s.het, f"mean_{field}") for s in have]
    info: dict[str, Any] = {"specimens": [s.name for s in have], "n": len(have)}
    if len(have) < 3:
        return None, info | {"slope": None, "intercept": None, "r": None}
    reg = PeakRegression().compute(x, y)
    r = math.copysign(math.sqrt(max(reg.r_squared, 0.0)), reg.slope)
    return reg, info | {
        "slope": reg.slope,
        "intercept": reg.intercept,
        "r": r,
        "r_squared": reg.r_squared,
        "slope_se": reg.slope_se,
        "intercept_se": reg.intercept_se,
    }


def _figure(name: str) -> Any:
    from matplotlib.figure import Figure

    w, h = FIGURES[name]
    return Figure(figsize=(w, h), dpi=DPI, layout="constrained")


def _save(fig: Any, out: Path, name: str) -> None:
    fig.savefig(out / name, dpi=DPI)


def _strain_title(strain: float) -> str:
    return rf"$\varepsilon_a = {100 * strain:.1f}$ %"


def _draw(out: Path, specimens: list[_Specimen], regressions: dict[str, Any]) -> None:
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    a = specimens[0]
    # Bins common to every histogram of every specimen: h_r against h_t, and one
    # specimen against another, compare bin by bin.
    edges = histogram_bins([s.het for s in specimens])
    # Heterogeneity distributions of specimen A: histograms, then the two maps.
    fig = _figure("heterogeneity_A.png")
    axes = fig.subplots(1, 3)
    a.het.plot_histogram(ax=axes[0], bins=edges)
    axes[0].set_title("specimen A, reference state")
    a.het.plot(ax=axes[1], field="h_r")
    a.het.plot(ax=axes[2], field="h_t")
    _save(fig, out, "heterogeneity_A.png")

    # The h_r and h_t histograms of every specimen on the same bins.
    fig = _figure("heterogeneity_histograms.png")
    axes = fig.subplots(1, 2, sharey=True)
    plot_histograms([s.het for s in specimens], [s.name for s in specimens], axes, edges)
    for ax in axes:
        ax.set_title("reference state, included particles")
    _save(fig, out, "heterogeneity_histograms.png")

    # Strain maps of specimen A with the band marked, on one colour scale: from 0 to
    # the 99th percentile of the maximum shear over all the panels (larger values
    # saturate, the colorbar's arrow says so).
    shear = a.run.shear_snapshots()[1:]
    chosen = _evenly(shear, N_STRAIN_MAPS)
    strains = [ParticleStrain().compute(a.reference.positions, s.positions) for s in chosen]
    pooled = np.concatenate([st.max_shear for st in strains])
    top = float(np.nanpercentile(pooled, 99)) if np.isfinite(pooled).any() else 1.0
    norm = Normalize(vmin=0.0, vmax=top if top > 0 else 1.0)
    fig = _figure("strain_maps_A.png")
    axes = np.atleast_1d(fig.subplots(1, len(chosen), sharey=True))
    for ax, snap, strain in zip(axes, chosen, strains, strict=True):
        strain.plot(snap.radii, ax=ax, field="max_shear", norm=norm, colorbar=False)
        band = ShearBand().compute(snap.positions, snap.radii, strain.max_shear)
        band.mark(ax)
        ax.set_title(_strain_title(snap.axial_strain - a.reference.axial_strain))
    for ax in axes[1:]:
        ax.set_ylabel("")
    fig.colorbar(
        ScalarMappable(norm=norm, cmap="magma"),
        ax=list(axes),
        label=LABELS["max_shear"],
        extend="max",
        shrink=0.9,
    )
    _save(fig, out, "strain_maps_A.png")

    # Force chains of specimen A: at the reference and near the first peak, widths
    # on one force scale (the larger of the two snapshots' largest forces).
    target = a.first["strain"] if a.first is not None else a.peak.global_strain
    near = min(shear, key=lambda s: abs(s.axial_strain - target))
    found = [
        ForceChains().compute(snap.positions, snap.radii, a.run.contacts(snap))
        for snap in (a.reference, near)
    ]
    scale = max((float(np.max(c.forces)) for c in found if c.forces.size), default=1.0)
    fig = _figure("force_chains_A.png")
    axes = fig.subplots(1, 2)
    for ax, snap, chains in zip(axes, (a.reference, near), found, strict=True):
        chains.plot(ax=ax, max_width=2.0, force_scale=scale)
        ax.set_title(
            f"{_strain_title(snap.axial_strain)}: {len(chains.chains)} chains, "
            f"{100 * chains.fraction_in_chains:.0f} % of particles"
        )
    _save(fig, out, "force_chains_A.png")

    # Stress–strain and volumetric curves with the first peaks.
    fig = _figure("stress_strain.png")
    ax_q, ax_v = fig.subplots(1, 2)
    for k, s in enumerate(specimens):
        color = f"C{k}"
        s.peak.plot(ax=ax_q, color=color, label=s.name)
        e, ev = s.rows["axial_strain"], s.rows["volumetric_strain"]
        ax_v.plot(100 * e, 100 * ev, color=color, lw=1, label=s.name)
        if s.first is not None:
            # The peak's index is on the detector's strain grid: place it by strain.
            ef = s.first["strain"]
            ax_v.plot(100 * ef, 100 * np.interp(ef, e, ev), "o", color=color)
    ax_q.legend(fontsize="small", ncols=2)
    ax_v.axhline(0.0, color="0.6", lw=0.8, zorder=0)
    ax_v.set_xlabel(LABELS["axial_strain"])
    ax_v.set_ylabel(LABELS["volumetric_strain"] + ", compression $+$")
    ax_v.legend(fontsize="small")
    _save(fig, out, "stress_strain.png")

    # Band inclination and thickness against axial strain.
    fig = _figure("band_tracking.png")
    ax_i, ax_t = fig.subplots(1, 2)
    for k, s in enumerate(specimens):
        s.track.plot(ax=ax_i, field="inclination", color=f"C{k}", label=s.name)
        s.track.plot(ax=ax_t, field="thickness", color=f"C{k}", label=s.name)
    _save(fig, out, "band_tracking.png")

    # First peak against mean heterogeneity, with the fitted lines over the data.
    fig = _figure("peak_regression.png")
    for ax, field in zip(fig.subplots(1, 2), ("h_r", "h_t"), strict=True):
        reg = regressions[field]
        have = [s for s in specimens if s.first is not None]
        names = [s.name for s in have]
        label = f"mean {LABELS[field]}"
        if reg is not None:
            reg.plot(ax=ax, label=label, symbol=field, names=names)
        else:
            x = [getattr(s.het, f"mean_{field}") for s in have]
            y = [s.first["stress"] / 1e3 for s in have if s.first is not None]
            ax.plot(x, y, "o", color="k")
            for xi, yi, name in zip(x, y, names, strict=True):
                ax.annotate(
                    name, (xi, yi), xytext=(5, 5), textcoords="offset points", fontsize="small"
                )
            ax.set_xlabel(label)
            ax.set_ylabel(LABELS["first_peak_q"])
            ax.set_title("fewer than three first peaks: no fit")
    _save(fig, out, "peak_regression.png")

    # Couple-stress size curves, one panel per specimen.
    fig = _figure("couple_stress_size.png")
    for ax, s in zip(np.ravel(fig.subplots(2, 2)), specimens, strict=True):
        s.couple.plot(ax=ax)
        ax.set_title(f"specimen {s.name}, reference state")
    _save(fig, out, "couple_stress_size.png")


def _scenes(scenes: Sequence[str | os.PathLike[str]] | None) -> list[dict[str, Any]]:
    if scenes is None:
        return [{"seed": SEEDS[k]} for k in SPECIMENS]
    if isinstance(scenes, str | os.PathLike) or len(scenes) != len(SPECIMENS):
        raise ValueError(
            f"`scenes` must be {len(SPECIMENS)} TOML files (specimens A–D), got {scenes!r}"
        )
    parsed = []
    for p in scenes:
        path = Path(p)
        if not path.is_file():
            raise ValueError(f"`scenes`: {path} is not a file")
        try:
            parsed.append(tomllib.loads(path.read_text()))
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"`scenes`: {path} is not valid TOML: {e}") from None
    return parsed


def run(
    out: str | os.PathLike[str],
    *,
    quick: bool = False,
    force: bool = False,
    scenes: Sequence[str | os.PathLike[str]] | None = None,
    progress: bool | Callable[[str], object] = False,
    reuse: bool = False,
) -> dict[str, Any]:
    """Run specimens A–D and write the figures (:data:`FIGURES`) and ``summary.json``
    into the directory ``out`` (made if missing); the run files go to
    ``out/runs``. Returns the summary.

    Parameters
    ----------
    out : path
        Output directory.
    quick : bool
        Reduced specimens (:data:`QUICK`), for tests and a first look.
    force : bool
        Overwrite existing outputs; without it any existing output is an error
        before anything runs.
    scenes : four paths, optional
        TOML scenes of specimens A–D; by default the paper preset with seeds 1–4
        (what ``examples/specimen_a..d.toml`` spell out).
    progress : bool or callable
        True: a progress bar per run and a line per stage on stderr; a callable
        receives those lines.
    reuse : bool
        Analyse again, without running, each specimen whose complete run file is in
        ``out/runs`` beside the scene file it was run from, when that scene is the
        one asked for (the same text); other specimens are run. Figures and the
        summary are rewritten. Implies ``force`` for the figures and summary only.

    Raises
    ------
    ValueError
        Invalid arguments.
    FileExistsError
        An output exists and ``force`` is not set.
    """
    if not isinstance(out, str | os.PathLike):
        raise TypeError(f"`out` must be a path, got {type(out).__name__}")
    for name, flag in (("quick", quick), ("force", force), ("reuse", reuse)):
        if not isinstance(flag, bool):
            raise TypeError(f"`{name}` must be a bool, got {flag!r}")
    if not (isinstance(progress, bool) or callable(progress)):
        raise TypeError(f"`progress` must be a bool or a callable, got {progress!r}")
    directory = Path(out)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"`out`: {directory} exists and is not a directory")
    texts = [scene_text(s, quick) for s in _scenes(scenes)]

    def reusable(name: str, text: str) -> bool:
        stem = directory / "runs" / f"specimen_{name.lower()}"
        toml, h5 = stem.with_suffix(".toml"), stem.with_suffix(".h5")
        if not (reuse and toml.exists() and h5.exists() and toml.read_text() == text):
            return False
        return open_run(h5).status == "complete"

    reused = {n for n, t in zip(SPECIMENS, texts, strict=True) if reusable(n, t)}
    kept = {
        directory / "runs" / f"specimen_{n.lower()}{ext}"
        for n in reused
        for ext in (".toml", ".h5", ".xdmf")
    }
    existing = [
        p
        for p in outputs(directory)
        if p.exists()
        and p not in kept
        and not (reuse and p.suffix == ".png" or reuse and p.name == SUMMARY)
    ]
    if existing and not force:
        listed = ", ".join(str(p) for p in existing[:4]) + (" ..." if len(existing) > 4 else "")
        raise FileExistsError(f"outputs exist (use force=True / --force to overwrite): {listed}")

    def say(msg: str) -> None:
        if callable(progress) and not isinstance(progress, bool):
            progress(msg)
        elif progress:
            print(msg, file=sys.stderr, flush=True)

    (directory / "runs").mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    specimens = []
    for name, text in zip(SPECIMENS, texts, strict=True):
        scene_file = directory / "runs" / f"specimen_{name.lower()}.toml"
        h5 = directory / "runs" / f"specimen_{name.lower()}.h5"
        if name in reused:
            say(f"specimen {name}: reusing {h5}")
        else:
            scene_file.write_text(text)
            t0 = time.perf_counter()
            biaxial(h5, scene=scene_file, force=force, progress=progress is True)
            say(f"specimen {name}: run in {time.perf_counter() - t0:.1f} s")
        t0 = time.perf_counter()
        specimens.append(_Specimen(name, open_run(h5)))
        say(f"specimen {name}: analysed in {time.perf_counter() - t0:.1f} s")
    regressions: dict[str, PeakRegression | None] = {}
    reg_summary = {}
    for field in ("h_r", "h_t"):
        regressions[field], reg_summary[field] = _regression(specimens, field)
    distinct = [
        s.name
        for s in specimens
        if s.first is not None and s.first["strain"] != s.peak.global_strain
    ]
    fitted = reg_summary["h_r"]["n"] >= 3
    reg_summary["peaks"] = (
        "first peaks before the global maxima: " + ", ".join(distinct)
        if distinct
        else "no specimen has a first peak distinct from its global maximum"
        + (
            ": the first-peak fits are of global maxima"
            if fitted
            else "; fewer than three have a peak q falls from by the threshold: no first-peak fit"
        )
    )
    regression_global = {f: _regression(specimens, f, peak="global")[1] for f in ("h_r", "h_t")}
    t0 = time.perf_counter()
    _draw(directory, specimens, regressions)
    say(f"figures drawn in {time.perf_counter() - t0:.1f} s")
    summary = {
        "mode": "quick" if quick else "paper",
        "software_version": _native.__version__,
        "parameters": {
            "heterogeneity": {"n_neighbors": 6, "margin_diameters": 2.0, "std": "population"},
            "first_peak": {
                "smoothing_window": 1,
                "prominence_fraction": 0.02,
                "min_rows_before": 10,
                "marker_window": 5,
            }
            | FIRST_PEAK,
            "shear_band": {
                "threshold": "Otsu split of ln(max_shear)",
                "strain_from": "reference state",
            },
            "couple_stress": {"n_radii": 50, "n_centres": 100, "threshold": 0.05, "seed": 0},
            "lateral_stress_max_deviation": "max |sigma_lateral - confining| / confining "
            "over the shearing rows",
        },
        "specimens": {
            s.name: {"run": f"runs/specimen_{s.name.lower()}.h5"} | s.summary() for s in specimens
        },
        "regression": reg_summary,
        "regression_global": regression_global,
        "figures": {
            name: {"width_px": round(w * DPI), "height_px": round(h * DPI)}
            for name, (w, h) in FIGURES.items()
        },
    }
    summary = _finite(summary)
    (directory / SUMMARY).write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    say(f"done in {time.perf_counter() - start:.1f} s: {directory}")
    return summary


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m pygranhet paper``."""
    p = argparse.ArgumentParser(
        prog="python -m pygranhet paper",
        description="Run specimens A-D of the paper and write its figures and summary.json.",
    )
    p.add_argument("--out", required=True, help="output directory (made if missing)")
    p.add_argument(
        "--quick", action="store_true", help="reduced specimens (about 1000 disks, to 12 %%)"
    )
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument(
        "--scenes",
        nargs=len(SPECIMENS),
        metavar="TOML",
        help="scenes of specimens A-D (default: the paper preset with seeds 1-4)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument(
        "--reuse",
        action="store_true",
        help="analyse again the complete runs in OUT/runs whose scene is unchanged",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: parse ``argv``, run, return the exit status (2: invalid
    arguments or existing outputs, 1: a failed run)."""
    p = parser()
    args = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    try:
        run(
            args.out,
            quick=args.quick,
            force=args.force,
            scenes=args.scenes,
            progress=not args.quiet,
            reuse=args.reuse,
        )
    except (ValueError, FileExistsError) as e:
        p.error(str(e))
    except _native.GranhetError as e:
        print(f"{p.prog}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0
