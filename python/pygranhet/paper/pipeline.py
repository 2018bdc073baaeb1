"""The paper pipeline: run specimens A-D, analyse them, draw the figures and write
``summary.json`` (part of :mod:`pygranhet.paper`)."""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pygranhet import _native
from pygranhet.analysis import (
    PeakRegression,
)
from pygranhet.experiments import biaxial
from pygranhet.files import open_run
from pygranhet.paper.analyses import _finite, _regression, _Specimen
from pygranhet.paper.figures import _draw
from pygranhet.paper.scenes import (
    DPI,
    FIGURES,
    FIRST_PEAK,
    SPECIMENS,
    SUMMARY,
    _scenes,
    outputs,
    scene_text,
)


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
