"""The heterogeneity study (SPEC section 9): specimen families x levels x seeds run
through the biaxial test, each analysed for its heterogeneous degrees, its covariates
and its peaks, in parallel on dask.distributed, with the fits of the first peak
against mean heterogeneity.

``python -m pygranhet study STUDY.toml --out DIR`` (``--quick`` for the study's quick
size, ``--scheduler ADDRESS`` for an existing dask cluster, ``--workers N`` for the
size of the local one, ``--serial`` for no dask) calls :func:`main`; :func:`run` is the
same from Python. ``examples/heterogeneity_study.toml`` is the default study.

The study file
--------------
Top-level keys (a key not listed is an error naming it)::

    name = "heterogeneity"      # the study's name
    seeds = [1, 2, 3]           # the specimens' seeds, for every level of every family
    accuracy = "default"        # the accuracy preset of every run
    [scene]                     # scene keys every specimen shares (the scene's tables)
    specimen = { width = 0.2, height = 0.3 }
    [analysis]
    min_prominence = 63e3       # the first-peak threshold, Pa (SPEC section 5)
    couple_stress = true        # the characterization size and its null model
    [quick]                     # what --quick changes: seeds and scene keys
    seeds = [1, 2]              # every family's seeds (its own `seeds` too)
    scene = { specimen = { width = 0.1, height = 0.15 } }
    [[family]]                  # one table per family
    name = "hexagonal"
    set = { "specimen.kind" = "hexagonal" }   # dotted scene keys of the family
    key = "specimen.perturbation"             # the knob ...
    levels = [0.01, 0.1, 0.4]                 # ... and its levels
    seeds = [1]                               # optional: the family's own seeds

A level may also be a table of dotted scene keys with its number as ``level``:
``{ level = 0.1, "specimen.radius_min" = 0.0045, "specimen.radius_max" = 0.0055 }``.
A family without ``key`` and ``levels`` has one level (its seeds only).

What is written in ``DIR``
--------------------------
``runs/<id>.toml`` and ``runs/<id>.h5`` per specimen (``id`` = family, level index,
seed), ``results.parquet`` and ``results.csv`` (a row per specimen, in the study's
order, whatever order the workers finish in), ``summary.json`` (the fits),
``study.png`` and ``study.toml`` (the study as run). A rerun skips the specimens whose
runs are complete and resumes those left as ``.h5.part``; a worker killed mid-task is
retried by dask and resumes the run it left. Every number comes from the files, and
the engine is deterministic: the table is the same, bit for bit, however the work was
split or interrupted.
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import math
import os
import sys
import time
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pygranhet import _native

#: The first-peak detector's defaults (those of the paper pipeline, SPEC section 5).
FIRST_PEAK_DEFAULT = 63e3
#: Bootstrap resamples of each fit, and their seed.
BOOTSTRAP = 2000
BOOTSTRAP_SEED = 0
#: Shuffles of the tangential-force signs in the couple-stress null model.
#: Other thresholds the characterization size is read at (SPEC section 6's sweep).
THRESHOLD_SWEEP = (0.02, 0.10)
#: Mean h_r below which a specimen counts as a nearly perfect lattice: left out of the
#: `disordered` fits [choice: the hexagonal family's measured map jumps from below
#: 0.01 (perturbation up to 0.1 r) to above 0.25 (0.2 r)].
LATTICE_H_R = 0.05
RESULTS = "results.parquet"
RESULTS_CSV = "results.csv"
SUMMARY = "summary.json"
FIGURE = "study.png"
LOCK = "study.lock"

_TOP_KEYS = {"name", "seeds", "accuracy", "scene", "analysis", "quick", "family"}
_FAMILY_KEYS = {"name", "key", "levels", "set", "seeds"}
_ANALYSIS_KEYS = {"min_prominence", "couple_stress"}
_QUICK_KEYS = {"seeds", "scene"}


class StudyError(ValueError):
    """A study file that cannot run; the message names the key."""


@dataclass(frozen=True)
class Specimen:
    """One specimen of a study: its family, level, seed and full scene."""

    id: str
    family: str
    level: float
    level_index: int
    seed: int
    keys: dict[str, Any]
    scene: str


@dataclass
class Study:
    """A study file, checked, with every specimen's scene resolved by the engine."""

    name: str
    accuracy: str | None
    analysis: dict[str, Any]
    specimens: list[Specimen] = field(default_factory=list)
    text: str = ""


def _dotted(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_dotted(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _nest(flat: dict[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, v in flat.items():
        parts = key.split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise StudyError(f"{where}: `{key}` sets a key under a value")
        node[parts[-1]] = v
    return out


def _seeds(v: Any, where: str) -> list[int]:
    if not isinstance(v, list) or not v:
        raise StudyError(f"`{where}` must be a non-empty list of seeds, got {v!r}")
    for s in v:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise StudyError(f"`{where}` must hold non-negative integers, got {s!r}")
    if len(set(v)) != len(v):
        raise StudyError(f"`{where}` lists a seed twice: {v!r}")
    return list(v)


def _scene_text(scene: dict[str, Any]) -> str:
    from pygranhet.paper.scenes import _toml_dumps

    return _toml_dumps(scene) + "\n"


def load(study: str | os.PathLike[str] | dict[str, Any], *, quick: bool = False) -> Study:
    """Read and check a study (a TOML file or its parsed table), resolving every
    specimen's scene with the engine, so a bad key anywhere is a :class:`StudyError`
    naming it before anything runs."""
    if isinstance(study, dict):
        raw, text = copy.deepcopy(study), json.dumps(study, sort_keys=True)
    else:
        path = Path(study)
        if not path.is_file():
            raise StudyError(f"the study file {path} does not exist")
        text = path.read_text()
        try:
            raw = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise StudyError(f"{path} is not valid TOML: {e}") from None
    unknown = sorted(set(raw) - _TOP_KEYS)
    if unknown:
        raise StudyError(
            f"unknown study key `{unknown[0]}` (known: {', '.join(sorted(_TOP_KEYS))})"
        )
    name = raw.get("name", "study")
    if not isinstance(name, str) or not name:
        raise StudyError(f"`name` must be a non-empty string, got {name!r}")
    seeds = _seeds(raw.get("seeds", [1]), "seeds")
    accuracy = raw.get("accuracy")
    if accuracy is not None and not isinstance(accuracy, str):
        raise StudyError(f"`accuracy` must be a preset name, got {accuracy!r}")
    base = raw.get("scene", {})
    if not isinstance(base, dict):
        raise StudyError("`scene` must be a table of scene keys")
    if "seed" in base:
        raise StudyError("`scene.seed`: the seeds are the study's `seeds`")
    analysis = raw.get("analysis", {})
    if not isinstance(analysis, dict):
        raise StudyError("`analysis` must be a table")
    for k in analysis:
        if k not in _ANALYSIS_KEYS:
            raise StudyError(
                f"unknown key `analysis.{k}` (known: {', '.join(sorted(_ANALYSIS_KEYS))})"
            )
    prominence = analysis.get("min_prominence", FIRST_PEAK_DEFAULT)
    if (
        isinstance(prominence, bool)
        or not isinstance(prominence, int | float)
        or not (math.isfinite(prominence) and prominence > 0)
    ):
        raise StudyError(
            f"`analysis.min_prominence` must be a positive number (Pa), got {prominence!r}"
        )
    couple = analysis.get("couple_stress", True)
    if not isinstance(couple, bool):
        raise StudyError(f"`analysis.couple_stress` must be true or false, got {couple!r}")
    flat_base = _dotted(base)
    quick_seeds = False
    if quick:
        q = raw.get("quick", {})
        if not isinstance(q, dict):
            raise StudyError("`quick` must be a table")
        for k in q:
            if k not in _QUICK_KEYS:
                raise StudyError(f"unknown key `quick.{k}` (known: seeds, scene)")
        if "seeds" in q:
            seeds = _seeds(q["seeds"], "quick.seeds")
            quick_seeds = True
        if not isinstance(q.get("scene", {}), dict):
            raise StudyError("`quick.scene` must be a table of scene keys")
        flat_base.update(_dotted(q.get("scene", {})))
    families = raw.get("family")
    if not isinstance(families, list) or not families:
        raise StudyError("the study needs at least one `[[family]]` table")
    out = Study(
        name=name,
        accuracy=accuracy,
        analysis={"min_prominence": float(prominence), "couple_stress": couple},
        text=text,
    )
    names: set[str] = set()
    for fi, fam in enumerate(families):
        where = f"family[{fi}]"
        if not isinstance(fam, dict):
            raise StudyError(f"`{where}` must be a table")
        for k in fam:
            if k not in _FAMILY_KEYS:
                raise StudyError(
                    f"unknown key `{where}.{k}` (known: {', '.join(sorted(_FAMILY_KEYS))})"
                )
        fname = fam.get("name")
        if not isinstance(fname, str) or not fname.replace("_", "").isalnum():
            raise StudyError(
                f"`{where}.name` must be a name of letters, digits and _, got {fname!r}"
            )
        if fname in names:
            raise StudyError(f"`{where}.name`: family {fname!r} is named twice")
        names.add(fname)
        where = f"family {fname!r}"
        fset = fam.get("set", {})
        if not isinstance(fset, dict):
            raise StudyError(f"`{where}.set` must be a table of dotted scene keys")
        fset = _dotted(fset)
        key, levels = fam.get("key"), fam.get("levels")
        if (key is None) != (levels is None) and not (
            key is None and isinstance(levels, list) and all(isinstance(x, dict) for x in levels)
        ):
            raise StudyError(f"`{where}`: `key` and `levels` go together")
        if levels is None:
            levels = [None]
        if not isinstance(levels, list) or not levels:
            raise StudyError(f"`{where}.levels` must be a non-empty list")
        fseeds = _seeds(fam["seeds"], f"{where}.seeds") if "seeds" in fam else seeds
        if quick_seeds:
            # --quick: every family takes the quick seeds, its own ones included.
            fseeds = seeds
        for li, lv in enumerate(levels):
            lwhere = f"{where}.levels[{li}]"
            if lv is None:
                keys, number = {}, math.nan
            elif isinstance(lv, dict):
                keys = {k: v for k, v in lv.items() if k != "level"}
                number = lv.get("level", math.nan)
                if isinstance(number, bool) or not isinstance(number, int | float):
                    raise StudyError(f"`{lwhere}.level` must be a number, got {number!r}")
            elif isinstance(lv, bool) or not isinstance(lv, int | float | str):
                raise StudyError(f"`{lwhere}` must be a number or a table, got {lv!r}")
            else:
                if not isinstance(key, str):
                    raise StudyError(f"`{where}.key` must be a dotted scene key, got {key!r}")
                keys = {key: lv}
                number = float(lv) if not isinstance(lv, str) else math.nan
            for sd in fseeds:
                flat = {**flat_base, **fset, **keys}
                scene = _nest(flat, lwhere)
                try:
                    resolved = _native.resolve_scene(
                        scene=_scene_text(scene), seed=sd, accuracy=accuracy
                    )
                except (_native.SceneError, ValueError) as e:
                    raise StudyError(f"{lwhere}, seed {sd}: {e}") from None
                out.specimens.append(
                    Specimen(
                        id=f"{fname}-{li:02d}-s{sd}",
                        family=fname,
                        level=float(number),
                        level_index=li,
                        seed=sd,
                        keys={**fset, **keys},
                        scene=resolved,
                    )
                )
    return out


# --------------------------------------------------------------------------------------
# One specimen: run (or resume, or reuse) and analyse. Runs on a dask worker.


def _shuffled_contacts(contacts: dict[str, Any], positions: Any, seed: int) -> dict[str, Any]:
    """The null model of SPEC section 6: each disk-disk contact's tangential force
    keeps its magnitude and takes a random sign (seeded), so the couples are
    uncorrelated; normal forces and wall contacts are kept."""
    c = dict(contacts)
    pairs = np.asarray(c["pairs"], dtype=np.int64)
    if pairs.size == 0:
        return c
    f = np.asarray(c["forces"], dtype=np.float64)
    d = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    fn = np.sum(f * n, axis=1)[:, None] * n
    ft = f - fn
    sign = np.random.default_rng(seed).choice([-1.0, 1.0], size=len(f))[:, None]
    c["forces"] = fn + sign * ft
    return c


def _size_at(res: Any, threshold: float) -> float:
    """The characterization size in diameters read on a computed study's ratio curve
    at another threshold: the smallest R beyond which ``J(mu_R)/J(mu at R = d)`` stays
    below it (NaN when it never does, or the ratio is undefined)."""
    ratio = np.asarray(res.ratio)
    if ratio.size == 0 or not np.all(np.isfinite(ratio)):
        return math.nan
    above = np.nonzero(ratio >= threshold)[0]
    k = 0 if above.size == 0 else int(above[-1]) + 1
    if k >= ratio.size:
        return math.nan
    return float(res.radii[k] / res._get("diameter"))


def _angle(sin_value: float) -> float:
    return math.degrees(math.asin(min(1.0, max(-1.0, sin_value))))


def analyse(run: str | os.PathLike[str] | Any, analysis: dict[str, Any]) -> dict[str, Any]:
    """The row of a complete run file (a path, or a :class:`pygranhet.RunFile`
    already open): covariates at the start of shearing, peaks and their markers,
    friction and dilatancy angles, the band, the characterization size. Missing
    results are NaN (a specimen with no first peak has NaN there)."""
    from pygranhet.analysis import (
        BandTrack,
        CoupleStressSize,
        FirstPeak,
        Heterogeneity,
        PackingStructure,
    )
    from pygranhet.files import RunFile, open_run

    if not isinstance(run, RunFile):
        run = open_run(run)
    ref = run.shear_snapshots()[0]
    box = run.box(ref)
    contacts = run.contacts(ref)
    het = Heterogeneity().compute(ref.positions, ref.radii, box)
    pk = PackingStructure().compute(ref.positions, ref.radii, contacts, box)
    rows = run.shear_rows()
    e, q = rows["axial_strain"], rows["q"]
    peak = FirstPeak(min_prominence=analysis["min_prominence"], strain_step=2e-4).compute(
        e, q, volumetric=rows["volumetric_strain"], sliding=rows["sliding_fraction"]
    )
    confining = float(tomllib.loads(run.scene)["test"]["confining_stress"])
    inc = het.included
    nan = math.nan

    def marker(m: Any) -> tuple[float, float]:
        return (nan, nan) if m is None else (float(m["strain"]), float(m["value"]))

    first = peak.first
    r: dict[str, Any] = {
        "particles": int(ref.radii.size),
        "mean_diameter": float(2 * ref.radii.mean()),
        "mean_h_r": float(het.mean_h_r),
        "std_h_r": float(np.std(het.h_r[inc])),
        "mean_h_t": float(het.mean_h_t),
        "std_h_t": float(np.std(het.h_t[inc])),
        "porosity": float(pk.porosity),
        "mechanical_coordination": float(pk.mechanical_coordination),
        "rattlers": int(pk.rattlers),
        "psi6": float(pk.psi6),
        "psi6_global": float(pk.psi6_global),
        "overlap_mean": float(pk.mean_overlap),
        "overlap_max": float(pk.max_overlap),
        "first_peak_strain": nan if first is None else float(first["strain"]),
        "first_peak_q": nan if first is None else float(first["stress"]),
        "first_peak_drop": nan if first is None else float(first["drop"]),
        "first_peak_is_global": bool(first is not None and first["strain"] == peak.global_strain),
        "global_peak_strain": float(peak.global_strain),
        "global_peak_q": float(peak.global_stress),
        "peak_threshold": float(peak.threshold),
    }
    for name in ("dilatancy_onset", "max_dilatancy_rate", "sliding_jump"):
        s, v = marker(getattr(peak, name))
        r[f"{name}_strain"], r[f"{name}_value"] = s, v
    # 2D Mohr-Coulomb: sin(phi) = (s1 - s3) / (s1 + s3) with s3 the confining stress;
    # sin(psi) = -(d ev / d ea) / (2 - d ev / d ea) (ev compression positive, the
    # shear strain rate d(ea - el) = 2 d ea - d ev), from the largest dilatancy rate.
    r["friction_angle_deg"] = _angle(peak.global_stress / (peak.global_stress + 2 * confining))
    rate = r["max_dilatancy_rate_value"]
    r["dilatancy_angle_deg"] = nan if not math.isfinite(rate) else _angle(rate / (2 + rate))
    track = BandTrack().compute(run)
    r["band_strain"] = float(track.axial_strain[-1])
    r["band_inclination_deg"] = float(track.inclination[-1])
    r["band_thickness"] = float(track.thickness[-1])
    r["band_mode"] = str(track.modes[-1])
    if analysis["couple_stress"]:
        cs = CoupleStressSize().compute(ref.positions, ref.radii, contacts, box)
        null = CoupleStressSize().compute(
            ref.positions, ref.radii, _shuffled_contacts(contacts, ref.positions, 0), box
        )
        for tag, res in (("", cs), ("null_", null)):
            size = res.characterization_size_over_d
            r[f"{tag}characterization_size_over_d"] = nan if size is None else float(size)
            # The threshold swept (SPEC section 6): the same curve read at 2 % and 10 %.
            for t in THRESHOLD_SWEEP:
                r[f"{tag}characterization_size_over_d_t{round(100 * t):02d}"] = _size_at(res, t)
    r["final_axial_strain"] = float(e[-1])
    r["final_volumetric_strain"] = float(rows["volumetric_strain"][-1])
    r["wall_interior_gap"] = (
        float(np.median(((q - rows["q_interior"]) / rows["q_interior"])[e > 0.005]))
        if np.any(e > 0.005)
        else nan
    )
    return r


def run_specimen(spec: Specimen, out: str, analysis: dict[str, Any]) -> dict[str, Any]:
    """Run one specimen into ``out/runs`` (or resume its ``.part``, or reuse its
    complete run) and return its row. The run file's own scene must be the
    specimen's: a file from another study is refused, not overwritten."""
    from pygranhet.experiments import biaxial, resume
    from pygranhet.files import open_run

    runs = Path(out) / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    toml, h5 = runs / f"{spec.id}.toml", runs / f"{spec.id}.h5"
    part = Path(f"{h5}.part")
    if toml.exists() and toml.read_text() != spec.scene:
        raise FileExistsError(f"{toml} holds another scene: it belongs to another study")
    if not toml.exists():
        toml.write_text(spec.scene)
    t0 = time.perf_counter()
    if h5.exists():
        how = "reused"
    elif part.exists():
        resume(h5, progress=False)
        how = "resumed"
    else:
        biaxial(h5, scene=toml, progress=False)
        how = "run"
    seconds = time.perf_counter() - t0
    run = open_run(h5)
    if run.scene != spec.scene:
        raise FileExistsError(f"{h5} was run from another scene: it belongs to another study")
    row: dict[str, Any] = {
        "id": spec.id,
        "family": spec.family,
        "level_index": spec.level_index,
        "level": spec.level,
        "seed": spec.seed,
        "keys": json.dumps(spec.keys, sort_keys=True),
    }
    row |= analyse(run, analysis)
    row["file"] = str(Path("runs") / h5.name)
    row["software_version"] = _native.__version__
    # How this row's run was obtained and its cost: not part of the table (they depend
    # on the machine and on interruptions), reported in summary.json.
    row["_how"], row["_seconds"] = how, seconds
    return row


# --------------------------------------------------------------------------------------
# Statistics


def _betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta I_x(a, b) (continued fraction, Numerical Recipes)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbeta = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
    front = math.exp(lbeta + a * math.log(x) + b * math.log1p(-x))
    if x > (a + 1) / (a + b + 2):
        return 1.0 - _betainc(b, a, 1.0 - x)
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        for num in (
            m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1)),
        ):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return front * h / a


def t_pvalue(t: float, dof: int) -> float:
    """Two-sided p-value of Student's t with ``dof`` degrees of freedom."""
    if not math.isfinite(t):
        return 0.0 if math.isinf(t) else math.nan
    return _betainc(dof / 2.0, 0.5, dof / (dof + t * t))


def _residual(y: np.ndarray, z: np.ndarray) -> np.ndarray:
    a = np.column_stack([np.ones(len(y)), z])
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    return y - a @ coef


def fit(x: Sequence[float], y: Sequence[float], covariates: np.ndarray | None = None) -> dict:
    """``y = a + b x`` by least squares (the engine's fit, SPEC section 5) with R²,
    standard errors, Pearson r and its two-sided p-value, a 95 % bootstrap interval of
    the slope (:data:`BOOTSTRAP` resamples of the specimens, seed
    :data:`BOOTSTRAP_SEED`), the partial correlation of x and y controlling for the
    ``covariates`` columns (porosity and coordination) and the design's verdict:
    ``resolved`` when the slope's standard error is below a quarter of |b|, ``zero``
    when the interval holds 0 and its widest slope moves y over the x span by less
    than the standard deviation of y, else ``unresolved`` [choice]."""
    from pygranhet.analysis import PeakRegression

    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = len(xa)
    out: dict[str, Any] = {"n": n}
    if n < 3 or np.ptp(xa) == 0:
        return out | {"slope": None, "verdict": "too few specimens or no spread in x"}
    reg = PeakRegression().compute(xa, ya)
    r = math.copysign(math.sqrt(max(reg.r_squared, 0.0)), reg.slope)
    dof = n - 2
    t = r * math.sqrt(dof / max(1e-300, 1 - r * r)) if abs(r) < 1 else math.inf
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    slopes = []
    for _ in range(BOOTSTRAP):
        k = rng.integers(0, n, n)
        if np.ptp(xa[k]) > 0:
            slopes.append(np.polyfit(xa[k], ya[k], 1)[0])
    lo, hi = (float(v) for v in np.percentile(slopes, [2.5, 97.5]))
    out |= {
        "slope": reg.slope,
        "intercept": reg.intercept,
        "slope_se": reg.slope_se,
        "intercept_se": reg.intercept_se,
        "r_squared": reg.r_squared,
        "r": r,
        "p_value": t_pvalue(t, dof),
        "slope_ci95": [lo, hi],
        "x_range": [float(xa.min()), float(xa.max())],
    }
    if covariates is not None and n >= covariates.shape[1] + 3:
        rx, ry = _residual(xa, covariates), _residual(ya, covariates)
        if np.std(rx) > 0 and np.std(ry) > 0:
            pr = float(np.corrcoef(rx, ry)[0, 1])
            dof_p = n - 2 - covariates.shape[1]
            tp = pr * math.sqrt(dof_p / max(1e-300, 1 - pr * pr))
            out["partial_r"] = pr
            out["partial_p_value"] = t_pvalue(tp, dof_p)
            out["partial_controls"] = ["porosity", "mechanical_coordination"]
    if reg.slope_se < abs(reg.slope) / 4:
        out["verdict"] = "resolved"
    elif lo <= 0 <= hi and max(abs(lo), abs(hi)) * np.ptp(xa) < np.std(ya):
        out["verdict"] = "zero"
    else:
        out["verdict"] = "unresolved"
    return out


def fits(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The fits of SPEC section 5 over all specimens, over all but the nearly perfect
    lattices (``disordered``) and per family: the first peak (where the specimen has
    one) and the global peak against mean h_r and mean h_t."""
    out: dict[str, Any] = {}
    # Besides all specimens and each family: all but the nearly perfect lattices
    # (mean h_r below LATTICE_H_R), whose peaks stand apart and could alone make a line
    # through two clusters.
    groups = {
        "all": rows,
        "disordered": [r for r in rows if r["mean_h_r"] >= LATTICE_H_R],
    } | {f: [r for r in rows if r["family"] == f] for f in dict.fromkeys(r["family"] for r in rows)}
    for g, members in groups.items():
        out[g] = {}
        for peak in ("first_peak_q", "global_peak_q"):
            have = [r for r in members if math.isfinite(r[peak])]
            z = np.array([[r["porosity"], r["mechanical_coordination"]] for r in have])
            for h in ("mean_h_r", "mean_h_t"):
                out[g][f"{peak}~{h}"] = fit(
                    [r[h] for r in have], [r[peak] for r in have], z if len(have) else None
                )
    return out


# --------------------------------------------------------------------------------------
# The client


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class _Lock:
    """``DIR/study.lock``: one study at a time writes a directory. A lock whose
    process is gone is taken over."""

    def __init__(self, directory: Path) -> None:
        self.path = directory / LOCK

    def __enter__(self) -> _Lock:
        while True:
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid = int(self.path.read_text().strip() or "0")
                except (OSError, ValueError):
                    pid = 0
                if pid and _pid_alive(pid):
                    raise FileExistsError(
                        f"{self.path.parent} is being written by another study (pid {pid})"
                    ) from None
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as f:
                f.write(str(os.getpid()))
            return self

    def __exit__(self, *exc: object) -> None:
        self.path.unlink(missing_ok=True)


def _replicate_spread(rows: list[dict[str, Any]]) -> None:
    """The peaks' uncertainty from replicates (SPEC section 5): beside each row, the
    number of seeds of its level and the standard deviation (ddof 1) of the first and
    global peaks over them (NaN with fewer than two)."""
    groups: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["family"], r["level_index"]), []).append(r)
    for members in groups.values():
        for peak in ("first_peak_q", "global_peak_q"):
            v = [m[peak] for m in members if math.isfinite(m[peak])]
            sd = float(np.std(v, ddof=1)) if len(v) >= 2 else math.nan
            for m in members:
                m[f"level_{peak}_std"] = sd
        for m in members:
            m["level_seeds"] = len(members)


def _write_table(directory: Path, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = list(rows[0])
    table = pa.Table.from_pylist(rows)
    tmp = directory / f"{RESULTS}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, directory / RESULTS)
    tmp = directory / f"{RESULTS_CSV}.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            # repr of a float round-trips: the CSV holds the same bits as the Parquet.
            w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in cols])
    os.replace(tmp, directory / RESULTS_CSV)


# The study figure's typeset axis labels.
XLABELS = {"mean_h_r": r"mean $h_r$", "mean_h_t": r"mean $h_t$"}
YLABELS = {
    "first_peak_q": r"first peak $q_\mathrm{peak}$ (kPa)",
    "global_peak_q": r"global peak $q_\mathrm{max}$ (kPa)",
}


def _draw(directory: Path, rows: list[dict[str, Any]], summary: dict[str, Any]) -> Any:
    """Writes the study figure (peaks against mean h_r and h_t) and returns it."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 9))
    axes = fig.subplots(2, 2)
    fams = list(dict.fromkeys(r["family"] for r in rows))
    for i, peak in enumerate(("first_peak_q", "global_peak_q")):
        for j, h in enumerate(("mean_h_r", "mean_h_t")):
            ax = axes[i][j]
            for k, f in enumerate(fams):
                pts = [(r[h], r[peak]) for r in rows if r["family"] == f and math.isfinite(r[peak])]
                if pts:
                    x, y = zip(*pts, strict=True)
                    ax.plot(x, np.array(y) / 1e3, "o", color=f"C{k}", label=f, ms=5)
            ft = summary["fits"]["all"][f"{peak}~{h}"]
            if ft.get("slope") is not None:
                # All specimens: the line and its 95 % bootstrap band.
                have = [r for r in rows if math.isfinite(r[peak])]
                xa = np.array([r[h] for r in have])
                ya = np.array([r[peak] for r in have])
                xs = np.linspace(xa.min(), xa.max(), 50)
                rng = np.random.default_rng(BOOTSTRAP_SEED)
                lines = []
                for _ in range(BOOTSTRAP):
                    kk = rng.integers(0, len(xa), len(xa))
                    if np.ptp(xa[kk]) > 0:
                        b, a = np.polyfit(xa[kk], ya[kk], 1)
                        lines.append(a + b * xs)
                lo, hi = np.percentile(lines, [2.5, 97.5], axis=0)
                ax.fill_between(xs, lo / 1e3, hi / 1e3, color="0.8", label="95 % bootstrap")
                ax.plot(xs, (ft["intercept"] + ft["slope"] * xs) / 1e3, "k-", lw=1)
                ax.set_title(
                    f"{peak.replace('_q', '')}: R² {ft['r_squared']:.2f}, "
                    f"p {ft['p_value']:.2g}, partial r {ft.get('partial_r', math.nan):.2f}",
                    fontsize=9,
                )
            # Each family's own least-squares line over its own range of h.
            for k, f in enumerate(fams):
                fam_fit = summary["fits"].get(f, {}).get(f"{peak}~{h}", {})
                if fam_fit.get("slope") is not None:
                    x0, x1 = fam_fit["x_range"]
                    xf = np.array([x0, x1])
                    yf = fam_fit["intercept"] + fam_fit["slope"] * xf
                    ax.plot(xf, yf / 1e3, "-", color=f"C{k}", lw=1.2, alpha=0.8)
            ax.set_xlabel(XLABELS[h])
            ax.set_ylabel(YLABELS[peak])
    axes[1][0].legend(fontsize=7)  # the global peaks: every specimen has one
    fig.tight_layout()
    fig.savefig(directory / FIGURE, dpi=100)
    return fig


def run(
    study: str | os.PathLike[str] | dict[str, Any],
    out: str | os.PathLike[str],
    *,
    quick: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    progress: bool | Callable[[str], object] = False,
) -> dict[str, Any]:
    """Run the ``study`` (a study file or its table) into the directory ``out`` and
    return the summary (also in ``out/summary.json``).

    Parameters
    ----------
    quick : bool
        The study's ``[quick]`` size.
    scheduler : str, optional
        The address of a running dask scheduler (``tcp://host:8786``); by default a
        ``LocalCluster`` of ``workers`` processes (default: the machine's cores), one
        task and one engine thread each.
    serial : bool
        Run in this process, without dask.
    progress : bool or callable
        True: the dashboard link, a progress bar over specimens and a line per stage
        on stderr; a callable receives the lines.

    Raises
    ------
    StudyError
        A bad study file, naming the key (before anything runs).
    FileExistsError
        ``out`` holds another study's files, or another study is writing it.
    """
    s = load(study, quick=quick)
    directory = Path(out)
    if directory.exists() and not directory.is_dir():
        raise StudyError(f"`out`: {directory} exists and is not a directory")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise StudyError(f"`workers` must be a positive int, got {workers!r}")

    def say(msg: str) -> None:
        if callable(progress) and not isinstance(progress, bool):
            progress(msg)
        elif progress:
            print(msg, file=sys.stderr, flush=True)

    directory.mkdir(parents=True, exist_ok=True)
    with _Lock(directory):
        record = directory / "study.toml"
        stamp = f"# quick = {str(quick).lower()}\n" + s.text
        if record.exists() and record.read_text() != stamp:
            raise FileExistsError(
                f"{directory} holds another study (its study.toml differs): use another `out`"
            )
        record.write_text(stamp)
        t0 = time.perf_counter()
        rows = _execute(s, directory, scheduler, workers, serial, progress is True, say)
        wall = time.perf_counter() - t0
        how = {r["id"]: (r.pop("_how"), r.pop("_seconds")) for r in rows}
        _replicate_spread(rows)
        _write_table(directory, rows)
        summary = {
            "study": s.name,
            "quick": quick,
            "software_version": _native.__version__,
            "specimens": len(rows),
            "families": list(dict.fromkeys(r["family"] for r in rows)),
            "mean_h_r_range": [min(r["mean_h_r"] for r in rows), max(r["mean_h_r"] for r in rows)],
            "with_first_peak": sum(math.isfinite(r["first_peak_q"]) for r in rows),
            "analysis": s.analysis,
            "fits": fits(rows),
            "wall_seconds": wall,
            "execution": "serial"
            if serial
            else f"scheduler {scheduler}"
            if scheduler is not None
            else _cluster_name(workers or os.cpu_count() or 1),
            "runs": {k: {"how": v[0], "seconds": v[1]} for k, v in how.items()},
        }
        from pygranhet.paper.analyses import _finite

        (directory / SUMMARY).write_text(
            json.dumps(_finite(summary), indent=1, allow_nan=False) + "\n"
        )
        try:
            _draw(directory, rows, summary)
        except ImportError:
            say("matplotlib is not installed: no figure")
        say(f"{len(rows)} specimens in {wall:.1f} s: {directory}")
        return summary


def _cluster_name(n: int) -> str:
    return f"a LocalCluster of {n} worker process{'' if n == 1 else 'es'}"


def _execute(
    s: Study,
    directory: Path,
    scheduler: str | None,
    workers: int | None,
    serial: bool,
    bar: bool,
    say: Callable[[str], None],
) -> list[dict[str, Any]]:
    specs = s.specimens
    if serial:
        rows = []
        for k, sp in enumerate(specs):
            rows.append(run_specimen(sp, str(directory), s.analysis))
            say(f"[{k + 1}/{len(specs)}] {sp.id}: {rows[-1]['_how']}")
        return rows
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            env={"RAYON_NUM_THREADS": "1"},
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        say(f"dask dashboard: {client.dashboard_link}")
        futures = client.map(
            run_specimen,
            specs,
            out=str(directory.resolve()),
            analysis=s.analysis,
            pure=False,
            key=[f"specimen-{sp.id}" for sp in specs],
        )
        done: dict[str, dict[str, Any]] = {}
        tq = None
        if bar:
            try:
                from tqdm.auto import tqdm

                tq = tqdm(total=len(specs), unit="specimen")
            except ImportError:
                tq = None
        for fut in as_completed(futures):
            row = fut.result()
            done[row["id"]] = row
            if tq is not None:
                tq.update(1)
            else:
                say(f"[{len(done)}/{len(specs)}] {row['id']}: {row['_how']}")
        if tq is not None:
            tq.close()
        return [done[sp.id] for sp in specs]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m pygranhet study``."""
    p = argparse.ArgumentParser(
        prog="python -m pygranhet study",
        description="Run a heterogeneity study: families x levels x seeds, in parallel.",
    )
    p.add_argument("study", help="the study file (TOML)")
    p.add_argument("--out", required=True, help="output directory (made if missing)")
    p.add_argument("--quick", action="store_true", help="the study's [quick] size")
    p.add_argument("--scheduler", help="address of a running dask scheduler")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster")
    p.add_argument("--serial", action="store_true", help="run in this process, without dask")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: parse ``argv``, run, return the exit status (2: a bad study file or
    arguments, or ``out`` in use; 1: a failed run)."""
    p = parser()
    a = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    try:
        summary = run(
            a.study,
            a.out,
            quick=a.quick,
            scheduler=a.scheduler,
            workers=a.workers,
            serial=a.serial,
            progress=not a.quiet,
        )
    except (StudyError, FileExistsError) as e:
        p.error(str(e))
    except _native.GranhetError as e:
        print(f"{p.prog}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    if not a.quiet:
        f = summary["fits"]["all"]["first_peak_q~mean_h_r"]
        print(
            f"mean h_r {summary['mean_h_r_range'][0]:.3f}-{summary['mean_h_r_range'][1]:.3f}; "
            f"first peak ~ h_r: n {f['n']}, slope {f.get('slope')}, verdict {f.get('verdict')}",
            file=sys.stderr,
        )
    return 0
