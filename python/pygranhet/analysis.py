"""Analyses as compute objects, in the manner of freud: parameters in the
constructor, ``compute(...)`` returns ``self``, results are properties (reading one
before ``compute`` raises), ``plot(ax=None)`` returns the Axes. The computation is in
Rust (``hetero-analysis``); this module validates, converts once and plots."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native


class NotComputedError(AttributeError):
    """A result was read before ``compute`` was called."""


def _points(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"`{name}` must be numeric, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"`{name}` must have shape (N, 2), got {arr.shape}")
    return arr


def _radii(value: ArrayLike, n: int) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = np.ascontiguousarray(arr)
    if arr.shape != (n,):
        raise ValueError(f"`radii` must have shape ({n},) to match `positions`, got {arr.shape}")
    return arr


class Heterogeneity:
    """Radial and circumferential heterogeneous degrees of each particle (SPEC
    section 1, after Wang and Chu 2016): over the ``n_neighbors`` nearest centres,
    ``h_r = sum |r_i - mean r| / mean r`` and ``h_t`` the same of the angles between
    consecutive neighbours. Particles closer than ``margin_diameters`` mean diameters
    to a wall are flagged and left out of the specimen means.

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

    def __init__(self, n_neighbors: int = 6, margin_diameters: float = 2.0) -> None:
        if isinstance(n_neighbors, bool) or not isinstance(n_neighbors, int) or n_neighbors < 3:
            raise ValueError(f"`n_neighbors` must be an int >= 3, got {n_neighbors!r}")
        margin = float(margin_diameters)
        if not np.isfinite(margin) or margin < 0:
            raise ValueError(
                f"`margin_diameters` must be finite and >= 0, got {margin_diameters!r}"
            )
        self.n_neighbors = n_neighbors
        self.margin_diameters = margin
        self._result: dict[str, Any] | None = None
        self._positions: NDArray[np.float64] | None = None
        self._radii: NDArray[np.float64] | None = None

    def compute(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        box: tuple[tuple[float, float], tuple[float, float]] | None = None,
    ) -> Heterogeneity:
        """Compute the degrees of the packing. ``radii`` may be one number for all;
        ``box`` is ``((xmin, ymin), (xmax, ymax))`` of the walls, or None (no walls:
        nothing is flagged)."""
        pos = _points("positions", positions)
        rad = _radii(radii, pos.shape[0])
        if box is not None:
            (x0, y0), (x1, y1) = box
            box = ((float(x0), float(y0)), (float(x1), float(y1)))
        self._result = _native.heterogeneity(
            pos,
            rad,
            n_neighbors=self.n_neighbors,
            margin_diameters=self.margin_diameters,
            box_=box,
        )
        self._positions, self._radii = pos, rad
        return self

    def _get(self, key: str) -> Any:
        if self._result is None:
            raise NotComputedError(f"`{key}` is not available: call compute() first")
        return self._result[key]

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

    def plot(self, ax: Any = None, field: str = "h_r", cmap: str = "viridis") -> Any:
        """Draw the particles to scale, coloured by ``field`` (``"h_r"`` or ``"h_t"``);
        particles left out of the means are drawn grey. Returns the Axes."""
        if field not in ("h_r", "h_t"):
            raise ValueError(f"`field` must be 'h_r' or 'h_t', got {field!r}")
        values = self._get(field)
        import matplotlib.pyplot as plt
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Circle

        if ax is None:
            _, ax = plt.subplots()
        assert self._positions is not None and self._radii is not None
        inc = self.included
        circles = [
            Circle((x, y), r) for (x, y), r in zip(self._positions, self._radii, strict=True)
        ]
        colormap = plt.get_cmap(cmap).with_extremes(bad="0.8")
        coll = PatchCollection(circles, cmap=colormap, edgecolor="none")
        shown = np.where(inc, values, np.nan)
        coll.set_array(np.ma.masked_invalid(shown))
        ax.add_collection(coll)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.figure.colorbar(coll, ax=ax, label=field)
        return ax

    def plot_histogram(self, ax: Any = None, bins: int = 30) -> Any:
        """Histograms of h_r and h_t over the included particles. Returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        inc = self.included
        ax.hist(self.h_r[inc], bins=bins, alpha=0.6, label=f"h_r (mean {self.mean_h_r:.3f})")
        ax.hist(self.h_t[inc], bins=bins, alpha=0.6, label=f"h_t (mean {self.mean_h_t:.3f})")
        ax.set_xlabel("heterogeneous degree")
        ax.set_ylabel("particles")
        ax.legend()
        return ax

    def __repr__(self) -> str:
        return (
            f"Heterogeneity(n_neighbors={self.n_neighbors}, "
            f"margin_diameters={self.margin_diameters})"
        )
