"""Heterogeneous degrees h_r and h_t (SPEC section 1; hetero-analysis `heterogeneity`)
and their histograms."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import Periodic, as_box, as_periodic, as_points
from pygranhet.analysis._base import DEFAULTS, LABELS, _Compute, _draw_disks, _norm, _radii

if TYPE_CHECKING:
    pass


def histogram_bins(hets: Any, bins: int = 30) -> NDArray[np.float64]:
    """Common bin edges for the h_r and h_t histograms of one or several computed
    :class:`Heterogeneity` objects: ``bins`` equal bins over the range of both degrees
    of the included particles of every one, so that all histograms compare bin by bin.

    Examples
    --------
    >>> import numpy as np
    >>> from pygranhet.analysis import Heterogeneity, histogram_bins
    >>> pos = np.random.default_rng(0).uniform(0, 1, (300, 2))
    >>> h = Heterogeneity().compute(pos, 0.01)
    >>> edges = histogram_bins([h], bins=10)
    >>> len(edges), bool(edges[0] <= np.nanmin(h.h_r) and edges[-1] >= np.nanmax(h.h_t))
    (11, True)
    """
    if isinstance(hets, Heterogeneity):
        hets = [hets]
    if isinstance(bins, bool) or not isinstance(bins, int) or bins < 1:
        raise ValueError(f"`bins` must be a positive int, got {bins!r}")
    values = [v for h in hets for v in (h.h_r[h.included], h.h_t[h.included])]
    pooled = np.concatenate(values) if values else np.zeros(0)
    pooled = pooled[np.isfinite(pooled)]
    if pooled.size == 0:
        raise ValueError("no finite heterogeneous degree to bin")
    return np.histogram_bin_edges(pooled, bins=bins)


def plot_histograms(
    hets: Any, names: Any = None, axes: Any = None, bins: int | ArrayLike = 30
) -> Any:
    """Histograms of h_r (first Axes) and h_t (second) of several specimens (computed
    :class:`Heterogeneity` objects, named ``names`` in the legends), all on the same
    bin edges (:func:`histogram_bins`, or ``bins`` given as edges), as step outlines.
    ``axes`` is two Axes (made side by side when None). Returns the two Axes."""
    import matplotlib.pyplot as plt

    hets = list(hets)
    if not hets:
        raise ValueError("`hets` must hold at least one Heterogeneity")
    names = [f"specimen {k + 1}" for k in range(len(hets))] if names is None else list(names)
    if len(names) != len(hets):
        raise ValueError(f"`names` must have {len(hets)} entries, got {len(names)}")
    edges = histogram_bins(hets, bins) if isinstance(bins, int) else np.asarray(bins, float)
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(9, 3.5), layout="constrained", sharey=True)
    if len(axes) != 2:
        raise ValueError("`axes` must be two Axes (h_r, h_t)")
    for ax, field in zip(axes, ("h_r", "h_t"), strict=True):
        for k, (h, name) in enumerate(zip(hets, names, strict=True)):
            v = getattr(h, field)[h.included]
            mean = getattr(h, f"mean_{field}")
            ax.hist(
                v,
                bins=edges,
                histtype="step",
                lw=1.3,
                color=f"C{k % 10}",
                label=f"{name} (mean {mean:.3f})",
            )
        ax.set_xlabel(LABELS[field])
        ax.set_xlim(edges[0], edges[-1])
        ax.legend(fontsize="small")
    axes[0].set_ylabel("particles")
    return axes


class Heterogeneity(_Compute):
    """Radial and circumferential heterogeneous degrees of each particle (SPEC
    section 1, after Wang and Chu 2016): over the ``n_neighbors`` nearest centres,
    ``h_r = sum |r_i - mean r| / mean r`` and ``h_t`` the same of the angles between
    consecutive neighbours. Particles closer than ``margin_diameters`` mean diameters
    to a wall are flagged and left out of the specimen means.

    In a periodic box (``compute(..., periodic=sim.periodic)``) the shells are the
    nearest images, so particles at a periodic side have whole shells.

    Parameters
    ----------
    n_neighbors : int
        Shell size n (>= 3). Default 6, the paper's.
    margin_diameters : float
        Wall margin in mean diameters. Default 2 [choice].

    Examples
    --------
    >>> import numpy as np
    >>> from pygranhet.analysis import Heterogeneity
    >>> d = 0.01
    >>> pos = np.array([[d + i * d + (d / 2 if j % 2 else 0), d + j * d * np.sqrt(3) / 2]
    ...                 for j in range(20) for i in range(20)])
    >>> h = Heterogeneity().compute(pos, 0.005, box=((0.005, 0.005), (0.21, 0.175)))
    >>> bool(h.mean_h_r < 1e-12 and h.mean_h_t < 1e-12)
    True
    """

    def __init__(
        self,
        n_neighbors: int = DEFAULTS["heterogeneity"]["n_neighbors"],
        margin_diameters: float = DEFAULTS["heterogeneity"]["margin_diameters"],
    ) -> None:
        _native.validate_analysis_params(
            "heterogeneity", n_neighbors=n_neighbors, margin_diameters=margin_diameters
        )
        self.n_neighbors = int(n_neighbors)
        self.margin_diameters = float(margin_diameters)
        self._result: dict[str, Any] | None = None
        self._positions: NDArray[np.float64] | None = None
        self._radii: NDArray[np.float64] | None = None

    def compute(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        box: tuple[tuple[float, float], tuple[float, float]] | None = None,
        periodic: Periodic | None = None,
    ) -> Heterogeneity:
        """Compute the degrees of the packing. ``radii`` may be one number for all;
        ``box`` is ``((xmin, ymin), (xmax, ymax))`` of the walls, or None (no walls:
        nothing is flagged); ``periodic`` the periodic sides ``(x, y)``, each
        ``(lo, hi)`` or None (e.g. :attr:`pygranhet.Simulation.periodic`)."""
        pos = as_points("positions", positions)
        rad = _radii(radii, pos.shape[0])
        per = as_periodic("periodic", periodic)
        box = as_box("box", box, pos if per is None else None)
        self._result = _native.heterogeneity(
            pos,
            rad,
            n_neighbors=self.n_neighbors,
            margin_diameters=self.margin_diameters,
            box_=box,
            periodic=per,
        )
        self._positions, self._radii = pos, rad
        return self

    @property
    def h_r(self) -> NDArray[np.float64]:
        """Radial degree per particle (NaN where the shell is incomplete)."""
        return self._get("h_r")

    @property
    def h_t(self) -> NDArray[np.float64]:
        """Circumferential degree per particle."""
        return self._get("h_t")

    @property
    def near_boundary(self) -> NDArray[np.bool_]:
        """Particles within the wall margin."""
        return self._get("near_boundary")

    @property
    def included(self) -> NDArray[np.bool_]:
        """Particles counted in the specimen means."""
        return self._get("included")

    @property
    def mean_h_r(self) -> float:
        """Specimen radial degree, mean over the included particles."""
        return self._get("mean_h_r")

    @property
    def mean_h_t(self) -> float:
        """Specimen circumferential degree."""
        return self._get("mean_h_t")

    @property
    def n_included(self) -> int:
        """Number of particles in the means."""
        return self._get("n_included")

    def plot(
        self,
        ax: Any = None,
        field: str = "h_r",
        cmap: str = "viridis",
        vmin: float | None = None,
        vmax: float | None = None,
        norm: Any = None,
        colorbar: bool = True,
    ) -> Any:
        """Draw the particles to scale, coloured by ``field`` (``"h_r"`` or ``"h_t"``);
        particles left out of the means are drawn grey. ``vmin``/``vmax`` or a
        matplotlib ``norm`` fix the colour scale (to share it between panels, with
        ``colorbar=False`` and one colorbar for all). Returns the Axes."""
        if field not in ("h_r", "h_t"):
            raise ValueError(f"`field` must be 'h_r' or 'h_t', got {field!r}")
        values = self._get(field)
        assert self._positions is not None and self._radii is not None
        shown = np.where(self.included, values, np.nan)
        return _draw_disks(
            ax,
            self._positions,
            self._radii,
            shown,
            cmap,
            LABELS[field],
            _norm(norm, vmin, vmax),
            colorbar,
        )

    def plot_histogram(self, ax: Any = None, bins: int | ArrayLike = 30) -> Any:
        """Histograms of h_r and h_t over the included particles, on the same bin
        edges: ``bins`` equal bins over the range of both (:func:`histogram_bins`), or
        ``bins`` given as the edges (e.g. common to several specimens). Returns the
        Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        inc = self.included
        edges = histogram_bins([self], bins) if isinstance(bins, int) else np.asarray(bins, float)
        ax.hist(self.h_r[inc], bins=edges, alpha=0.6, label=f"$h_r$ (mean {self.mean_h_r:.3f})")
        ax.hist(self.h_t[inc], bins=edges, alpha=0.6, label=f"$h_t$ (mean {self.mean_h_t:.3f})")
        ax.set_xlabel(LABELS["h"])
        ax.set_ylabel("particles")
        ax.legend()
        return ax

    def __repr__(self) -> str:
        return (
            f"Heterogeneity(n_neighbors={self.n_neighbors}, "
            f"margin_diameters={self.margin_diameters})"
        )
