"""The analyses of one specimen's run and the regressions across specimens (part of
:mod:`pygranhet.paper`)."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from typing import Any

import numpy as np

from pygranhet.analysis import (
    BandTrack,
    CoupleStressSize,
    FirstPeak,
    Heterogeneity,
    PeakRegression,
)
from pygranhet.files import RunFile, Snapshot
from pygranhet.paper.scenes import FIRST_PEAK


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
