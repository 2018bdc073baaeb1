"""Agreement of heterogeneity and strain fields (SPEC section 3; hetero-analysis
`shear_band::consistency`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from numpy.typing import ArrayLike

from pygranhet import _native
from pygranhet._convert import as_box, as_points
from pygranhet.analysis._base import DEFAULTS, _Compute, _series

if TYPE_CHECKING:
    pass


class Consistency(_Compute):
    """How far heterogeneity and strain agree (SPEC section 3): Pearson and Spearman
    correlation of a per-particle heterogeneity field with a strain field, per particle
    and on a grid of ``nx`` x ``ny`` cells (cells with fewer than ``min_count``
    particles left out)."""

    def __init__(
        self,
        nx: int = DEFAULTS["consistency"]["nx"],
        ny: int = DEFAULTS["consistency"]["ny"],
        min_count: int = DEFAULTS["consistency"]["min_count"],
    ) -> None:
        _native.validate_analysis_params("consistency", nx=nx, ny=ny, min_count=min_count)
        self.nx, self.ny, self.min_count = int(nx), int(ny), int(min_count)

    def compute(
        self,
        positions: ArrayLike,
        heterogeneity: ArrayLike,
        strain: ArrayLike,
        box: tuple[tuple[float, float], tuple[float, float]],
    ) -> Consistency:
        """Correlate ``heterogeneity`` (e.g. ``Heterogeneity.h_t``) with ``strain``
        (e.g. ``ParticleStrain.max_shear``) over the box ``((xmin, ymin), (xmax, ymax))``."""
        pos = as_points("positions", positions)
        h = _series("heterogeneity", heterogeneity)
        e = _series("strain", strain)
        box = as_box("box", box)
        self._result = _native.consistency(
            pos, h, e, box, nx=self.nx, ny=self.ny, min_count=self.min_count
        )
        return self

    pearson = property(lambda self: self._get("pearson"), doc="Per-particle Pearson r.")
    spearman = property(lambda self: self._get("spearman"), doc="Per-particle Spearman rho.")
    coarse_pearson = property(lambda self: self._get("coarse_pearson"), doc="Cell Pearson r.")
    coarse_spearman = property(lambda self: self._get("coarse_spearman"), doc="Cell Spearman rho.")

    def __repr__(self) -> str:
        return f"Consistency(nx={self.nx}, ny={self.ny}, min_count={self.min_count})"
