"""The paper's specimens A-D as scenes, the quick size, the figure sizes and the outputs
(part of :mod:`pygranhet.paper`)."""

from __future__ import annotations

import json
import math
import os
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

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
