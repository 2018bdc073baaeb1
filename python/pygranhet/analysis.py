"""Analyses as compute objects, in the manner of freud: parameters in the
constructor, ``compute(...)`` returns ``self``, results are properties (reading one
before ``compute`` raises), ``plot(ax=None)`` returns the Axes. The computation is in
Rust (``hetero-analysis``); this module validates, converts once and plots."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import Periodic, as_box, as_periodic, as_points

if TYPE_CHECKING:
    from pygranhet.files import RunFile


class NotComputedError(AttributeError):
    """A result was read before ``compute`` was called."""


def _series(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"`{name}` must be numeric, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"`{name}` must be one-dimensional, got shape {arr.shape}")
    return arr


class _Compute:
    """Shared result handling of the compute objects."""

    _result: dict[str, Any] | None = None

    def _get(self, key: str) -> Any:
        if self._result is None:
            raise NotComputedError(f"`{key}` is not available: call compute() first")
        return self._result[key]


def _radii(value: ArrayLike, n: int) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = np.ascontiguousarray(arr)
    if arr.shape != (n,):
        raise ValueError(f"`radii` must have shape ({n},) to match `positions`, got {arr.shape}")
    return arr


#: The typeset (matplotlib mathtext) axis and colorbar labels of every figure, by the
#: quantity's name: strains in percent, stresses in kPa.
LABELS: dict[str, str] = {
    "x": "$x$ (m)",
    "y": "$y$ (m)",
    "axial_strain": r"axial strain $\varepsilon_a$ (%)",
    "volumetric_strain": r"volumetric strain $\varepsilon_v$ (%)",
    "q": "deviator stress $q$ (kPa)",
    "first_peak_q": r"first peak $q_\mathrm{peak}$ (kPa)",
    "h_r": "$h_r$",
    "h_t": "$h_t$",
    "h": "heterogeneous degree $h$",
    "max_shear": r"maximum shear $\varepsilon_1 - \varepsilon_2$",
    "volumetric": r"$\mathrm{tr}\,\varepsilon$ (tension $+$)",
    "rotation": r"rotation $\omega$ (rad)",
    "d2min": r"$D^2_\mathrm{min}$ (m$^2$)",
    "spread": "replicate spread of $q$ (kPa)",
    "R/d": "$R/d$",
    "J": r"$J\,/\,(p\,d)^2$",
    "J(mu_R)": r"$J(\mu_R)$",
    "<J>(R)": r"$\langle J \rangle(R)$",
    "inclination": r"band inclination $\theta_b$ (° from $+x$)",
    "thickness": "band thickness $t_b/d$",
}


def _norm(norm: Any, vmin: float | None, vmax: float | None) -> Any:
    """One colour normalisation from ``norm`` or ``vmin``/``vmax`` (not both)."""
    from matplotlib.colors import Normalize

    if norm is not None:
        if vmin is not None or vmax is not None:
            raise ValueError("give either `norm` or `vmin`/`vmax`, not both")
        return norm
    return Normalize(vmin=vmin, vmax=vmax)


def _number(v: float) -> str:
    """A coefficient for a figure's text: three significant figures or the integer."""
    a = abs(v)
    if a >= 100 or a == 0:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    return f"{v:.3g}"


def _annotate(ax: Any, x: ArrayLike, y: ArrayLike, names: Any) -> None:
    """Name each point, set off its marker by a few points up and to the right."""
    for xi, yi, name in zip(np.asarray(x), np.asarray(y), names, strict=True):
        ax.annotate(
            str(name), (xi, yi), xytext=(5, 5), textcoords="offset points", fontsize="small"
        )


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


def _draw_disks(
    ax: Any,
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    values: NDArray[np.float64],
    cmap: str,
    label: str,
    norm: Any = None,
    colorbar: bool = True,
) -> Any:
    """Disks to scale coloured by ``values`` (NaN grey) under ``norm``."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    if ax is None:
        _, ax = plt.subplots()
    circles = [Circle((x, y), r) for (x, y), r in zip(positions, radii, strict=True)]
    colormap = plt.get_cmap(cmap).with_extremes(bad="0.8")
    coll = PatchCollection(circles, cmap=colormap, norm=norm, edgecolor="none")
    coll.set_array(np.ma.masked_invalid(values))
    ax.add_collection(coll)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel(LABELS["x"])
    ax.set_ylabel(LABELS["y"])
    if colorbar:
        ax.figure.colorbar(coll, ax=ax, label=label)
    return ax


class ParticleStrain(_Compute):
    """Best-fit deformation of each particle's neighbourhood between a reference and
    a current configuration (SPEC section 3): ``F = (sum b (x) b0)(sum b0 (x) b0)^-1``
    over the ``n_neighbors`` nearest neighbours chosen in the reference, the small
    strain ``sym(F - I)``, rotation, Green–Lagrange strain, volumetric strain, maximum
    shear ``eps_1 - eps_2`` and the non-affine residual ``D2min``. Degenerate
    (collinear) neighbourhoods give NaN and a flag. In a periodic box the neighbours
    and branch vectors are nearest images, whichever images the positions are given
    as.

    Parameters
    ----------
    n_neighbors : int
        Neighbours per particle, fixed in the reference. Default 6.
    degeneracy_tolerance : float
        A neighbourhood is degenerate when ``det(A) <= tol tr(A)^2``. Default 1e-10.

    Examples
    --------
    >>> import numpy as np
    >>> from pygranhet.analysis import ParticleStrain
    >>> x0 = np.random.default_rng(0).uniform(0, 1, (200, 2))
    >>> x1 = x0 @ np.array([[1.01, 0.0], [0.0, 0.99]]).T
    >>> s = ParticleStrain().compute(x0, x1)
    >>> bool(np.allclose(s.small_strain[:, 0, 0], 0.01) and np.allclose(s.volumetric, 0.0))
    True
    """

    def __init__(self, n_neighbors: int = 6, degeneracy_tolerance: float = 1e-10) -> None:
        if isinstance(n_neighbors, bool) or not isinstance(n_neighbors, int) or n_neighbors < 2:
            raise ValueError(f"`n_neighbors` must be an int >= 2, got {n_neighbors!r}")
        tol = float(degeneracy_tolerance)
        if not np.isfinite(tol) or tol < 0:
            raise ValueError(
                f"`degeneracy_tolerance` must be finite and >= 0, got {degeneracy_tolerance!r}"
            )
        self.n_neighbors = n_neighbors
        self.degeneracy_tolerance = tol
        self._current: NDArray[np.float64] | None = None

    def compute(
        self,
        reference: ArrayLike,
        current: ArrayLike,
        periodic: Periodic | None = None,
        current_periodic: Periodic | None = None,
    ) -> ParticleStrain:
        """Strain from ``reference`` to ``current`` positions (same particle order).
        ``periodic`` is the reference's periodic box ``(x, y)``, each ``(lo, hi)`` or
        None; ``current_periodic`` the current one (default: the same; a box that
        deforms with the specimen, e.g. stretched by the affine map, goes here)."""
        x0 = as_points("reference", reference)
        x1 = as_points("current", current)
        if x1.shape != x0.shape:
            raise ValueError(f"`current` must have shape {x0.shape}, got {x1.shape}")
        per = as_periodic("periodic", periodic)
        cur = as_periodic("current_periodic", current_periodic)
        if cur is not None and (
            per is None or [a is None for a in cur] != [a is None for a in per]
        ):
            raise ValueError(
                "`current_periodic` must be periodic along the same axes as `periodic`, "
                f"got {cur!r} against {per!r}"
            )
        self._result = _native.particle_strain(
            x0,
            x1,
            n_neighbors=self.n_neighbors,
            degeneracy_tolerance=self.degeneracy_tolerance,
            periodic=per,
            current_periodic=cur,
        )
        self._current = x1
        return self

    @property
    def deformation_gradient(self) -> NDArray[np.float64]:
        """F per particle, shape (N, 2, 2)."""
        return self._get("deformation_gradient")

    @property
    def small_strain(self) -> NDArray[np.float64]:
        """``sym(F - I)``, shape (N, 2, 2) (tension positive)."""
        return self._get("small_strain")

    @property
    def green_lagrange(self) -> NDArray[np.float64]:
        """``(F^T F - I) / 2``, shape (N, 2, 2)."""
        return self._get("green_lagrange")

    @property
    def rotation(self) -> NDArray[np.float64]:
        """Rotation angle of the polar decomposition of F, rad."""
        return self._get("rotation")

    @property
    def volumetric(self) -> NDArray[np.float64]:
        """``tr(eps)`` (tension positive)."""
        return self._get("volumetric")

    @property
    def max_shear(self) -> NDArray[np.float64]:
        """``eps_1 - eps_2``."""
        return self._get("max_shear")

    @property
    def d2min(self) -> NDArray[np.float64]:
        """Non-affine residual ``sum |b - F b0|^2``, m^2."""
        return self._get("d2min")

    @property
    def degenerate(self) -> NDArray[np.bool_]:
        """Neighbourhoods too close to collinear for a fit."""
        return self._get("degenerate")

    def plot(
        self,
        radii: ArrayLike | None = None,
        ax: Any = None,
        field: str = "max_shear",
        cmap: str = "magma",
        vmin: float | None = None,
        vmax: float | None = None,
        norm: Any = None,
        colorbar: bool = True,
    ) -> Any:
        """Particles of the current configuration coloured by ``field``
        (``max_shear``, ``volumetric``, ``rotation`` or ``d2min``): disks drawn to scale
        with ``radii`` (one number or one per particle), or without them dots at the
        centres. ``vmin``/``vmax`` or a matplotlib ``norm`` fix the colour scale: give
        every panel of a strain-map figure the same one, with ``colorbar=False``, and
        draw one colorbar for all (see docs/gallery.md). Returns the Axes."""
        if field not in ("max_shear", "volumetric", "rotation", "d2min"):
            raise ValueError(f"`field` must be a per-particle scalar, got {field!r}")
        values = self._get(field)
        assert self._current is not None
        scale = _norm(norm, vmin, vmax)
        if radii is None:
            import matplotlib.pyplot as plt

            if ax is None:
                _, ax = plt.subplots()
            pts = ax.scatter(
                self._current[:, 0], self._current[:, 1], c=values, s=4, cmap=cmap, norm=scale
            )
            ax.set_aspect("equal")
            ax.set_xlabel(LABELS["x"])
            ax.set_ylabel(LABELS["y"])
            if colorbar:
                ax.figure.colorbar(pts, ax=ax, label=LABELS[field])
            return ax
        rad = _radii(radii, self._current.shape[0])
        return _draw_disks(ax, self._current, rad, values, cmap, LABELS[field], scale, colorbar)

    def __repr__(self) -> str:
        return (
            f"ParticleStrain(n_neighbors={self.n_neighbors}, "
            f"degeneracy_tolerance={self.degeneracy_tolerance})"
        )


def _odd_window(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1 or value % 2 == 0:
        raise ValueError(f"`{name}` must be an odd int >= 1, got {value!r}")
    return value


class FirstPeak(_Compute):
    """The first peak of a quasi-static stress–strain curve (SPEC section 5), the
    global peak and the physical markers beside them.

    The first peak is the first local maximum of ``q(eps_a)`` (optionally smoothed by
    a centred moving average) with at least ``min_rows_before`` samples before it,
    after which q falls at least the threshold below it before exceeding it again, and
    which stands at least the threshold above the lowest point on its left (so a
    start-up transient and the maxima on its decaying tail are not taken). The
    threshold is the larger of ``prominence_fraction * max(q)`` and ``min_prominence``.

    Parameters
    ----------
    smoothing_window : int
        Odd width of the moving average of q, in samples. Default 1: none.
    prominence_fraction : float
        Threshold as a fraction of max(q), in [0, 1). Default 0.02, provisional: SPEC
        section 5 sets the threshold above the spread of rounding-perturbed replicates;
        measure it with :class:`ReplicateSpread` and pass it as ``min_prominence``.
    min_prominence : float or None
        Absolute threshold, Pa (> 0), e.g. ``ReplicateSpread(...).max``. Default None.
    min_rows_before : int
        Fewest samples before a first peak (>= 0). Default 10 (SPEC section 5).
    marker_window : int
        Odd width of the moving average of the markers' slopes and of the sliding
        fraction, in samples. Default 5: the slope ``d eps_v / d eps_a`` is a secant
        over 6 row intervals.
    strain_step : float or None
        When given (> 0), the curves are first interpolated linearly onto a uniform
        grid of axial strain with this step, from the first strain to the last, so
        that runs recorded at different rates are read at one resolution (a run's
        rows every 100 steps are ten times denser at a tenth of the rate; its rows by
        strain are every 0.02 %, ``strain_step=2e-4``). Indices then refer to the
        grid. Default None: the samples as given.

    Examples
    --------
    >>> import numpy as np
    >>> from pygranhet.analysis import FirstPeak
    >>> e = np.linspace(0, 0.15, 301)
    >>> q = 4e5 * np.exp(-((e - 0.02) / 0.01) ** 2) + 5e5 * np.exp(-((e - 0.1) / 0.03) ** 2)
    >>> ev = 0.1 * e * (0.02 - e)  # compaction, then dilatancy from 1 % strain
    >>> p = FirstPeak().compute(e, q, volumetric=ev)
    >>> round(p.first_strain, 3), round(p.global_strain, 3)
    (0.02, 0.1)
    >>> round(p.dilatancy_onset["strain"], 4)
    0.01
    """

    def __init__(
        self,
        smoothing_window: int = 1,
        prominence_fraction: float = 0.02,
        min_prominence: float | None = None,
        min_rows_before: int = 10,
        marker_window: int = 5,
        strain_step: float | None = None,
    ) -> None:
        self.smoothing_window = _odd_window("smoothing_window", smoothing_window)
        step = None if strain_step is None else float(strain_step)
        if step is not None and not (np.isfinite(step) and step > 0):
            raise ValueError(f"`strain_step` must be None or finite and > 0, got {strain_step!r}")
        self.strain_step = step
        frac = float(prominence_fraction)
        if not (0.0 <= frac < 1.0):
            raise ValueError(
                f"`prominence_fraction` must be in [0, 1), got {prominence_fraction!r}"
            )
        absolute = None if min_prominence is None else float(min_prominence)
        if absolute is not None and not (np.isfinite(absolute) and absolute > 0):
            raise ValueError(
                f"`min_prominence` must be None or finite and > 0 (Pa), got {min_prominence!r}"
            )
        if (
            isinstance(min_rows_before, bool)
            or not isinstance(min_rows_before, int)
            or min_rows_before < 0
        ):
            raise ValueError(f"`min_rows_before` must be an int >= 0, got {min_rows_before!r}")
        self.prominence_fraction = frac
        self.min_prominence = absolute
        self.min_rows_before = min_rows_before
        self.marker_window = _odd_window("marker_window", marker_window)
        self._curve: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def compute(
        self,
        strain: ArrayLike,
        q: ArrayLike,
        volumetric: ArrayLike | None = None,
        sliding: ArrayLike | None = None,
    ) -> FirstPeak:
        """Find the peaks of ``q`` (Pa) against axial ``strain`` and, when given, the
        markers of the ``volumetric`` strain (compression positive) and of the
        ``sliding`` fraction of the contacts, each one value per sample."""
        e = _series("strain", strain)
        s = _series("q", q)
        if s.shape != e.shape:
            raise ValueError(f"`q` must have shape {e.shape}, got {s.shape}")
        extra: dict[str, NDArray[np.float64] | None] = {}
        for name, value in (("volumetric", volumetric), ("sliding", sliding)):
            arr = None if value is None else _series(name, value)
            if arr is not None and arr.shape != e.shape:
                raise ValueError(f"`{name}` must have shape {e.shape}, got {arr.shape}")
            extra[name] = arr
        if self.strain_step is not None and e.size >= 2:
            if np.any(np.diff(e) < 0):
                raise ValueError("`strain` must be non-decreasing to resample it (`strain_step`)")
            grid = np.arange(e[0], e[-1] + 0.5 * self.strain_step, self.strain_step)
            grid = grid[grid <= e[-1]]
            s = np.interp(grid, e, s)
            extra = {k: None if v is None else np.interp(grid, e, v) for k, v in extra.items()}
            e = np.ascontiguousarray(grid)
        self._result = _native.find_peaks(
            e,
            s,
            volumetric=extra["volumetric"],
            sliding=extra["sliding"],
            smoothing_window=self.smoothing_window,
            prominence_fraction=self.prominence_fraction,
            min_prominence=self.min_prominence,
            min_rows_before=self.min_rows_before,
            marker_window=self.marker_window,
        )
        self._curve = (e, s)
        return self

    @property
    def first(self) -> dict[str, Any] | None:
        """The first peak: ``index``, ``strain``, ``stress`` (Pa, unsmoothed q),
        ``prominence`` and ``drop`` (Pa, on the search curve), or None when the
        curve has none."""
        return self._get("first")

    @property
    def first_strain(self) -> float | None:
        """Axial strain of the first peak, or None."""
        first = self._get("first")
        return None if first is None else first["strain"]

    @property
    def first_stress(self) -> float | None:
        """q at the first peak, Pa, or None."""
        first = self._get("first")
        return None if first is None else first["stress"]

    @property
    def global_peak(self) -> dict[str, Any]:
        """The largest q: ``index``, ``strain``, ``stress`` (Pa), ``prominence``
        (max less the lowest q before it) and ``drop`` (max less the lowest q after)."""
        return self._get("global")

    @property
    def global_strain(self) -> float:
        """Axial strain of the largest q."""
        return self._get("global")["strain"]

    @property
    def global_stress(self) -> float:
        """The largest q, Pa."""
        return self._get("global")["stress"]

    @property
    def threshold(self) -> float:
        """The prominence threshold used, Pa: the larger of ``prominence_fraction *
        max(q)`` and ``min_prominence``."""
        return self._get("threshold")

    @property
    def dilatancy_onset(self) -> dict[str, Any] | None:
        """Onset of dilatancy, ``d eps_v / d eps_a = 0``: the first maximum of the
        volumetric strain after which it decreases. ``strain`` is the zero of the
        smoothed slope (interpolated), ``index`` the nearer sample, ``value`` the
        volumetric strain there. None without ``volumetric`` or when the curve has no
        such maximum."""
        return self._get("dilatancy_onset")

    @property
    def max_dilatancy_rate(self) -> dict[str, Any] | None:
        """The most negative smoothed ``d eps_v / d eps_a``: ``index``, ``strain``
        and ``value`` (the slope). None without ``volumetric`` or when it never
        dilates."""
        return self._get("max_dilatancy_rate")

    @property
    def sliding_jump(self) -> dict[str, Any] | None:
        """The largest increase of the smoothed sliding fraction between consecutive
        samples: ``strain`` (between the samples), ``index`` (the later one) and
        ``value`` (the increase). None without ``sliding`` or when it never rises."""
        return self._get("sliding_jump")

    def plot(self, ax: Any = None, color: str = "k", label: str | None = None) -> Any:
        """The curve (in ``color``, named ``label`` in the legend) with the first peak
        (and a bar of the threshold below it), the global peak and the markers as
        vertical lines (dashed: onset of dilatancy, dotted: maximum dilatancy rate,
        dash-dot: sliding jump; in the legend only when ``label`` is None). Returns
        the Axes."""
        import matplotlib.pyplot as plt

        self._get("global")
        assert self._curve is not None
        if ax is None:
            _, ax = plt.subplots()
        e, q = self._curve
        ax.plot(100 * e, q / 1e3, color=color, lw=1, label=label)
        suffix = "" if label is None else f" {label}"
        first = self._get("first")
        if first is not None:
            c = "C3" if label is None else color
            x, y = 100 * first["strain"], first["stress"] / 1e3
            ax.plot(x, y, "o", color=c, label=f"first peak{suffix}")
            ax.plot([x, x], [y, y - self.threshold / 1e3], color=c, lw=2, alpha=0.5)
        ax.plot(
            100 * self.global_strain,
            self.global_stress / 1e3,
            "s",
            mfc="none",
            color="C0" if label is None else color,
            label=f"global peak{suffix}",
        )
        for key, style, name in (
            ("dilatancy_onset", "--", "onset of dilatancy"),
            ("max_dilatancy_rate", ":", "max dilatancy rate"),
            ("sliding_jump", "-.", "sliding jump"),
        ):
            m = self._get(key)
            if m is not None:
                # Several labelled curves on one Axes: the lines, in the curve's colour,
                # stay out of the legend.
                ax.axvline(
                    100 * m["strain"],
                    ls=style,
                    lw=1,
                    color=color,
                    label=name if label is None else None,
                )
        ax.set_xlabel(LABELS["axial_strain"])
        ax.set_ylabel(LABELS["q"])
        ax.legend()
        return ax

    def __repr__(self) -> str:
        return (
            f"FirstPeak(smoothing_window={self.smoothing_window}, "
            f"prominence_fraction={self.prominence_fraction}, "
            f"min_prominence={self.min_prominence}, "
            f"min_rows_before={self.min_rows_before}, "
            f"marker_window={self.marker_window}, strain_step={self.strain_step})"
        )


class ReplicateSpread(_Compute):
    """How far replicate q(eps) curves — runs that differ only by rounding — lie
    apart at the same strain (SPEC section 5): each curve is interpolated linearly
    onto every replicate's strain within the range all of them cover, and the spread
    is the largest less the smallest q there. Its maximum is what the first-peak
    threshold must exceed: pass it as ``FirstPeak(min_prominence=...)``.

    Examples
    --------
    >>> import numpy as np
    >>> from pygranhet.analysis import ReplicateSpread
    >>> e = np.linspace(0, 0.1, 101)
    >>> s = ReplicateSpread().compute([(e, 1e6 * e), (e, 1e6 * e + 3e3)])
    >>> round(s.max), round(s.median), s.n_replicates
    (3000, 3000, 2)
    """

    def compute(self, curves: Any) -> ReplicateSpread:
        """Compare ``curves``, a sequence of ``(strain, q)`` pairs (strictly
        increasing strain, q in Pa), at least two, on possibly different grids."""
        pairs = []
        for k, curve in enumerate(curves):
            e, q = curve
            e, q = _series(f"curves[{k}] strain", e), _series(f"curves[{k}] q", q)
            if e.shape != q.shape:
                raise ValueError(f"`curves[{k}]`: q has shape {q.shape}, strain {e.shape}")
            pairs.append((e, q))
        self._result = _native.replicate_spread(pairs)
        return self

    strain = property(lambda self: self._get("strain"), doc="The common strain grid.")
    spread = property(lambda self: self._get("spread"), doc="max - min of q at each, Pa.")
    max = property(lambda self: self._get("max"), doc="Largest spread, Pa.")
    median = property(lambda self: self._get("median"), doc="Median spread, Pa.")
    strain_at_max = property(lambda self: self._get("strain_at_max"), doc="Its strain.")
    n_replicates = property(lambda self: self._get("n_replicates"), doc="Number of curves.")

    def plot(self, ax: Any = None) -> Any:
        """The spread against strain with its maximum and median. Returns the Axes."""
        import matplotlib.pyplot as plt

        e, d = self.strain, self.spread
        if ax is None:
            _, ax = plt.subplots()
        ax.plot(100 * e, d / 1e3, color="k", lw=1, label="spread")
        ax.axhline(self.max / 1e3, color="C3", ls="--", label=f"max {self.max / 1e3:.2f} kPa")
        ax.axhline(
            self.median / 1e3, color="C0", ls=":", label=f"median {self.median / 1e3:.2f} kPa"
        )
        ax.set_xlabel(LABELS["axial_strain"])
        ax.set_ylabel(LABELS["spread"])
        ax.legend()
        return ax

    def __repr__(self) -> str:
        return "ReplicateSpread()"


class ReplicatePeakStats(_Compute):
    """Mean, sample standard deviation (n - 1) and count of the replicates' first
    peaks: the uncertainty of a first peak (SPEC section 5). The standard
    deviations are NaN for fewer than two replicates.

    Examples
    --------
    >>> from pygranhet.analysis import ReplicatePeakStats
    >>> s = ReplicatePeakStats().compute([(0.02, 3.0e5), (0.022, 3.1e5), (0.018, 2.9e5)])
    >>> round(s.mean_stress), round(s.std_stress), s.n
    (300000, 10000, 3)
    """

    def compute(self, peaks: Any) -> ReplicatePeakStats:
        """``peaks``: one ``(strain, stress)`` per replicate that has a first peak, or
        :class:`FirstPeak` objects (computed; those without a first peak are left out
        and counted in :attr:`n_missing`)."""
        rows, missing = [], 0
        for p in peaks:
            if isinstance(p, FirstPeak):
                if p.first is None:
                    missing += 1
                    continue
                rows.append((p.first["strain"], p.first["stress"]))
            else:
                rows.append(tuple(p))
        arr = np.asarray(rows, dtype=np.float64).reshape(-1, 2)
        self._result = _native.replicate_peak_stats(np.ascontiguousarray(arr))
        self._result["n_missing"] = missing
        return self

    n = property(lambda self: self._get("n"), doc="Number of first peaks averaged.")
    n_missing = property(
        lambda self: self._get("n_missing"), doc="FirstPeak replicates without a first peak."
    )
    mean_strain = property(lambda self: self._get("mean_strain"), doc="Mean strain.")
    std_strain = property(lambda self: self._get("std_strain"), doc="Sample std of the strain.")
    mean_stress = property(lambda self: self._get("mean_stress"), doc="Mean stress, Pa.")
    std_stress = property(lambda self: self._get("std_stress"), doc="Sample std of the stress, Pa.")

    @property
    def sem_stress(self) -> float:
        """Standard error of the mean stress, ``std_stress / sqrt(n)``, Pa."""
        return self.std_stress / np.sqrt(self.n)

    def __repr__(self) -> str:
        return "ReplicatePeakStats()"


class PeakRegression(_Compute):
    """The least-squares line ``q_peak1 = a + b mean(h)`` across specimens (SPEC
    section 5), with R² and standard errors of a and b.

    Examples
    --------
    >>> from pygranhet.analysis import PeakRegression
    >>> r = PeakRegression().compute([1.0, 1.2, 1.4, 1.6], [400e3, 380e3, 362e3, 340e3])
    >>> round(r.slope / 1e3), r.r_squared > 0.99
    (-99, True)
    """

    def compute(self, mean_h: ArrayLike, q_peak: ArrayLike) -> PeakRegression:
        """Fit the first-peak stresses ``q_peak`` (Pa) against the specimens'
        mean degrees ``mean_h``."""
        x = _series("mean_h", mean_h)
        y = _series("q_peak", q_peak)
        if x.shape != y.shape:
            raise ValueError(f"`q_peak` must have shape {x.shape}, got {y.shape}")
        self._result = _native.linear_fit(x, y)
        self._data = (x, y)
        return self

    intercept = property(lambda self: self._get("intercept"), doc="a, Pa.")
    slope = property(lambda self: self._get("slope"), doc="b, Pa per unit degree.")
    r_squared = property(lambda self: self._get("r_squared"), doc="R².")
    intercept_se = property(lambda self: self._get("intercept_se"), doc="Standard error of a.")
    slope_se = property(lambda self: self._get("slope_se"), doc="Standard error of b.")

    def equation(self, symbol: str = "h") -> str:
        r"""The fitted line as mathtext, ``$q = a - b\,h$ kPa`` with the fitted
        numbers in kPa, the sign read off the slope (``+`` when it is positive);
        ``symbol`` is the mathtext of the degree (e.g. ``"h_r"``).

        Examples
        --------
        >>> from pygranhet.analysis import PeakRegression
        >>> PeakRegression().compute([0.2, 0.3, 0.4], [312e3, 258e3, 204e3]).equation("h_r")
        '$q = 420 - 540\\,h_r$ kPa'
        """
        a, b = self.intercept / 1e3, self.slope / 1e3
        sign = "-" if b < 0 else "+"
        return f"$q = {_number(a)} {sign} {_number(abs(b))}\\,{symbol}$ kPa"

    def plot(
        self,
        ax: Any = None,
        label: str = r"mean $h$",
        symbol: str = "h",
        names: Any = None,
    ) -> Any:
        """The specimens (labelled ``names``, one per point, set off the markers) and
        the fitted line over the range of the data, named in the legend by its
        :meth:`equation` in ``symbol`` and its R²; ``label`` is the x-axis label.
        Returns the Axes."""
        import matplotlib.pyplot as plt

        a, b = self.intercept, self.slope
        if ax is None:
            _, ax = plt.subplots()
        x, y = self._data
        ax.plot(x, y / 1e3, "o", color="k", label="specimens")
        xs = np.array([x.min(), x.max()])
        ax.plot(
            xs,
            (a + b * xs) / 1e3,
            color="C3",
            label=f"{self.equation(symbol)} ($R^2 = {self.r_squared:.3f}$)",
        )
        if names is not None:
            names = list(names)
            if len(names) != x.size:
                raise ValueError(f"`names` must have {x.size} entries, got {len(names)}")
            _annotate(ax, x, y / 1e3, names)
        ax.margins(x=0.1, y=0.15)  # room for the names beside the markers
        ax.set_xlabel(label)
        ax.set_ylabel(LABELS["first_peak_q"])
        ax.legend(fontsize="small")
        return ax

    def __repr__(self) -> str:
        return "PeakRegression()"


_ContactArrays = tuple[
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.float64],
]


def _contact_arrays(contacts: Any) -> _ContactArrays:
    """The six contact arrays, checked: ``pairs`` (M, 2) integers with ``points`` and
    ``forces`` (M, 2) (force on the first particle); wall contacts optional."""
    if not isinstance(contacts, Mapping):
        raise TypeError(
            "`contacts` must be a mapping of contact arrays (`pairs`, `points`, `forces`, "
            "optionally `wall_particles`, `wall_points`, `wall_forces`), as "
            "RunFile.contacts(snapshot) or Simulation.contacts() give; got "
            f"{type(contacts).__name__}"
        )
    try:
        pairs = np.asarray(contacts["pairs"])
        points = as_points("points", contacts["points"])
        forces = as_points("forces", contacts["forces"])
    except KeyError as e:
        raise ValueError(f"`contacts` needs the key {e.args[0]!r}") from None
    if pairs.size == 0:
        pairs = pairs.reshape(0, 2)
    if pairs.dtype.kind not in "iu" or pairs.ndim != 2 or pairs.shape[1] != 2:
        raise ValueError(
            f"`pairs` must be integers of shape (M, 2), got {pairs.dtype} {pairs.shape}"
        )
    pairs = np.ascontiguousarray(pairs, dtype=np.int64)
    if points.shape[0] != pairs.shape[0] or forces.shape[0] != pairs.shape[0]:
        raise ValueError("`points` and `forces` must have one row per row of `pairs`")
    wp = np.ascontiguousarray(np.asarray(contacts.get("wall_particles", []), dtype=np.int64))
    wpts = np.asarray(contacts.get("wall_points", np.zeros((0, 2))), dtype=np.float64)
    wf = np.asarray(contacts.get("wall_forces", np.zeros((0, 2))), dtype=np.float64)
    wpts = as_points("wall_points", wpts.reshape(-1, 2) if wpts.size == 0 else wpts)
    wf = as_points("wall_forces", wf.reshape(-1, 2) if wf.size == 0 else wf)
    if wp.ndim != 1 or wpts.shape[0] != wp.shape[0] or wf.shape[0] != wp.shape[0]:
        raise ValueError("`wall_points` and `wall_forces` must have one row per wall particle")
    return pairs, points, forces, wp, wpts, wf


def _contacts_box(contacts: Any, periodic: object) -> Periodic | None:
    """The checked ``periodic`` box of a contact-based analysis. Contacts that cross
    periodic sides (non-zero ``images``, as :meth:`pygranhet.Simulation.contacts`
    reports them) need it: without it their branch vectors would span the box."""
    per = as_periodic("periodic", periodic)
    images = contacts.get("images") if hasattr(contacts, "get") else None
    if per is None and images is not None and np.any(np.asarray(images) != 0):
        raise ValueError(
            "`contacts` cross periodic sides (non-zero `images`): give the periodic box as "
            "`periodic` (e.g. `periodic=sim.periodic`)"
        )
    return per


def _nearest(d: NDArray[np.float64], periodic: Periodic | None) -> NDArray[np.float64]:
    """Difference vectors ``d`` (M, 2) as nearest images, for drawing only (the
    analyses take theirs in Rust)."""
    d = d.copy()
    for k, interval in enumerate(periodic or (None, None)):
        if interval is not None:
            length = interval[1] - interval[0]
            d[:, k] -= length * np.round(d[:, k] / length)
    return d


def _unwrapped(
    pos: NDArray[np.float64], chain: NDArray[np.int64], periodic: Periodic | None
) -> NDArray[np.float64]:
    """The positions along ``chain`` with each step the nearest image of the last:
    a polyline that runs on across periodic sides (for drawing)."""
    steps = _nearest(np.diff(pos[chain], axis=0), periodic)
    return np.vstack([pos[chain[:1]], pos[chain[0]] + np.cumsum(steps, axis=0)])


class RegionStress(_Compute):
    """Love–Weber stress ``sigma = (1/A) sum_c r_c (x) f_c`` of the particles with
    centres in a rectangle, or of all particles over a given area (SPEC sections 2
    and 6), wall contacts included; reported compression positive with its principal
    values, ``p``, ``q`` and the antisymmetric part. Contacts across periodic sides
    need the ``periodic`` box: the arms are then nearest images and the rectangle wraps.

    Parameters
    ----------
    thickness : float
        Out-of-plane thickness, m. Default 1.
    weighting : {"centre", "area"}
        How the rectangle counts the disks its edges cut: ``"centre"`` (default)
        whole when the centre lies inside, ``"area"`` by the fraction of the disk
        inside (pass ``radii`` to :meth:`compute`). ``"area"`` is the engine's rule
        for the time series' ``interior_*`` stresses, and gives them to round-off on
        the same contacts (tests/love_weber_agree.rs); the centre rule differs by the
        disks the edges cut. Not across periodic sides.

    Examples
    --------
    >>> import pygranhet
    >>> from pygranhet.analysis import RegionStress
    >>> sim = pygranhet.Simulation([[0.0045, 0.05], [0.0955, 0.05]], [0.005, 0.005],
    ...                            periodic_x=(0.0, 0.1), local_damping=0.0)
    >>> sim.run(1)
    >>> sim.contacts()["images"].tolist()
    [[-1, 0]]
    >>> s = RegionStress().compute(sim.positions, sim.contacts(), area=0.01,
    ...                            periodic=sim.periodic)
    >>> round(float(s.tensor[0, 0]))  # compression positive, Pa
    7136
    """

    def __init__(self, thickness: float = 1.0, weighting: str = "centre") -> None:
        t = float(thickness)
        if not np.isfinite(t) or t <= 0:
            raise ValueError(f"`thickness` must be finite and > 0, got {thickness!r}")
        if weighting not in ("centre", "area"):
            raise ValueError(f'`weighting` must be "centre" or "area", got {weighting!r}')
        self.thickness, self.weighting = t, weighting

    def compute(
        self,
        positions: ArrayLike,
        contacts: Any,
        rect: tuple[tuple[float, float], tuple[float, float]] | None = None,
        area: float | None = None,
        periodic: Periodic | None = None,
        radii: ArrayLike | None = None,
    ) -> RegionStress:
        """Stress of the region ``rect = ((xmin, ymin), (xmax, ymax))``, or of every
        particle over ``area`` (m^2); give exactly one. ``periodic`` is the periodic
        box ``(x, y)``, each ``(lo, hi)`` or None (:attr:`pygranhet.Simulation.periodic`).
        ``radii`` (m) are needed by ``weighting="area"``."""
        pos = as_points("positions", positions)
        arrays = _contact_arrays(contacts)
        per = _contacts_box(contacts, periodic)
        rad = None if radii is None else _radii(radii, pos.shape[0])
        self._result = _native.love_weber_stress(
            pos,
            *arrays,
            rect=rect,
            area=area,
            thickness=self.thickness,
            periodic=per,
            radii=rad,
            weighting=self.weighting,
        )
        return self

    tensor = property(lambda self: self._get("tensor"), doc="Stress tensor, Pa (compression +).")
    p = property(lambda self: self._get("p"), doc="Mean stress, Pa.")
    q = property(lambda self: self._get("q"), doc="Deviator sigma_1 - sigma_3, Pa.")
    sigma1 = property(lambda self: self._get("sigma1"), doc="Major principal stress, Pa.")
    sigma3 = property(lambda self: self._get("sigma3"), doc="Minor principal stress, Pa.")
    antisymmetric = property(lambda self: self._get("antisymmetric"), doc="(s_xy - s_yx)/2, Pa.")
    n_particles = property(lambda self: self._get("n_particles"), doc="Particles counted.")

    def __repr__(self) -> str:
        return f"RegionStress(thickness={self.thickness}, weighting={self.weighting!r})"


def chain_colors(n: int) -> NDArray[np.float64]:
    """``n`` distinct RGBA colours, one per force chain: ``tab10`` up to 10,
    ``tab20`` up to 20, and beyond that hues spaced by the golden ratio, so that
    chains found one after another (by decreasing stress) differ in colour."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import hsv_to_rgb

    if n <= 10:
        return np.asarray(plt.get_cmap("tab10")(np.arange(n)), dtype=np.float64).reshape(n, 4)
    if n <= 20:
        return np.asarray(plt.get_cmap("tab20")(np.arange(n)), dtype=np.float64)
    hue = (np.arange(n) * 0.6180339887498949) % 1.0
    value = 0.95 - 0.3 * (np.arange(n) % 3) / 2  # three shades at each hue
    rgb = hsv_to_rgb(np.stack([hue, np.full(n, 0.85), value], axis=1))
    return np.column_stack([rgb, np.ones(n)])


def _reference_forces(fmax: float) -> list[float]:
    """The three largest of 1, 2, 5 times a power of ten not above ``fmax``."""
    e = np.floor(np.log10(fmax))
    steps = [m * 10.0**p for p in (e - 1, e) for m in (1, 2, 5)]
    return sorted((f for f in steps if f <= fmax * (1 + 1e-12)), reverse=True)[:3]


def _force_text(f: float) -> str:
    for unit, size in (("MN", 1e6), ("kN", 1e3)):
        if f >= size:
            return f"{f / size:g} {unit}"
    return f"{f:g} N"


class ForceChains(_Compute):
    """Force chains after Peters et al., Phys. Rev. E 72, 041307 (2005) (SPEC section
    4): candidates are particles whose most compressive principal stress exceeds the
    mean; chains link candidates through contacts within ``max_angle_deg`` of the
    major direction at both ends, and have at least ``min_particles`` particles. With
    the ``periodic`` box, chains run on across the periodic sides."""

    def __init__(
        self, max_angle_deg: float = 45.0, min_particles: int = 3, thickness: float = 1.0
    ) -> None:
        a = float(max_angle_deg)
        if not (0.0 < a <= 90.0):
            raise ValueError(f"`max_angle_deg` must be in (0, 90], got {max_angle_deg!r}")
        if (
            isinstance(min_particles, bool)
            or not isinstance(min_particles, int)
            or (min_particles < 2)
        ):
            raise ValueError(f"`min_particles` must be an int >= 2, got {min_particles!r}")
        self.max_angle_deg, self.min_particles, self.thickness = a, min_particles, thickness
        self._positions: NDArray[np.float64] | None = None
        self._periodic: Periodic | None = None

    def compute(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        contacts: Any,
        periodic: Periodic | None = None,
    ) -> ForceChains:
        """Find the chains of a packing and its contact forces; ``periodic`` is the
        periodic box ``(x, y)``, each ``(lo, hi)`` or None."""
        pos = as_points("positions", positions)
        rad = _radii(radii, pos.shape[0])
        arrays = _contact_arrays(contacts)
        per = _contacts_box(contacts, periodic)
        self._result = _native.force_chains(
            pos,
            rad,
            *arrays,
            max_angle_deg=self.max_angle_deg,
            min_particles=self.min_particles,
            thickness=float(self.thickness),
            periodic=per,
        )
        self._periodic = per
        self._positions = pos
        self._radii = rad
        self._forces = np.hypot(*arrays[2].T)
        self._pairs = arrays[0]
        return self

    chains = property(lambda self: self._get("chains"), doc="Particle ids of each chain.")
    lengths = property(lambda self: self._get("lengths"), doc="Chain lengths, m.")
    orientations = property(lambda self: self._get("orientations"), doc="Chain angles, rad.")
    chain_of = property(lambda self: self._get("chain_of"), doc="Chain of each particle, -1: none.")
    fraction_in_chains = property(
        lambda self: self._get("fraction_in_chains"), doc="Fraction of particles in chains."
    )

    @property
    def forces(self) -> NDArray[np.float64]:
        """Magnitude of the force of each disk–disk contact, N (what :meth:`plot`
        draws as widths)."""
        self._get("chains")
        return self._forces

    def plot(
        self,
        ax: Any = None,
        max_width: float = 3.0,
        force_scale: float | None = None,
        legend: bool = True,
    ) -> Any:
        """Contacts drawn as segments between centres with width proportional to the
        contact force (``max_width`` points at ``force_scale`` N, by default the
        largest force; pass the same ``force_scale`` to panels that should compare),
        grey outside the chains and in the colour of their chain inside one, each chain
        in its own colour; each chain's particles are marked by dots of its colour.
        The legend shows reference widths with their forces. Returns the Axes."""
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection
        from matplotlib.lines import Line2D

        self._get("chains")
        assert self._positions is not None
        if ax is None:
            _, ax = plt.subplots()
        pos = self._positions
        # Each contact from its first particle to the nearest image of the second.
        start = pos[self._pairs[:, 0]]
        end = start + _nearest(pos[self._pairs[:, 1]] - start, self._periodic)
        segs = np.stack([start, end], axis=1)
        fmax = float(self._forces.max()) if self._forces.size else 1.0
        scale = fmax if force_scale is None else float(force_scale)
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"`force_scale` must be a force > 0, N, got {force_scale!r}")
        widths = max_width * self._forces / scale
        colors = chain_colors(len(self.chains))
        chain_of = np.asarray(self.chain_of)
        ci, cj = chain_of[self._pairs[:, 0]], chain_of[self._pairs[:, 1]]
        inside = (ci >= 0) & (ci == cj)
        rgba = np.tile(np.array([0.55, 0.55, 0.55, 1.0]), (len(segs), 1))
        if inside.any():
            rgba[inside] = colors[ci[inside]]
        order = np.argsort(inside, kind="stable")  # the chains' links on top
        ax.add_collection(
            LineCollection(list(segs[order]), linewidths=widths[order], colors=rgba[order])
        )
        for k, chain in enumerate(self.chains):
            line = _unwrapped(pos, chain, self._periodic)
            ax.plot(line[:, 0], line[:, 1], "o", ms=1.5, color=colors[k], zorder=3)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel(LABELS["x"])
        ax.set_ylabel(LABELS["y"])
        if legend and self._forces.size:
            handles = [
                Line2D([], [], color="0.55", lw=max_width * f / scale, label=_force_text(f))
                for f in _reference_forces(scale)
            ]
            ax.legend(
                handles=handles,
                title=f"contact force ({len(self.chains)} chains)",
                fontsize="small",
                title_fontsize="small",
                loc="upper right",
                framealpha=0.9,
            )
        return ax

    def __repr__(self) -> str:
        return (
            f"ForceChains(max_angle_deg={self.max_angle_deg}, min_particles={self.min_particles})"
        )


class CoupleStressSize(_Compute):
    """The couple-stress volume averages over growing circles around many interior
    centres and the characterization size (SPEC section 6): ``J(mu_R)`` (invariant of
    the average) and ``<J>(R)`` (average of the invariant), normalised by ``(p d)^2``;
    the size is the smallest R beyond which ``J(mu_R)/J(mu at R = d)`` stays under
    ``threshold``. In a periodic box the circles cross the periodic sides and reach
    half the periodic length there.

    Parameters
    ----------
    n_radii, n_centres : int
        Circle radii from d to the largest that fits (50), and centres drawn in the
        central half of the domain with ``seed`` (100).
    threshold : float
        On ``J(mu_R)/J(mu at R = d)``, in (0, 1). Default 0.05 [choice].
    seed : int
        Seed of the centre draw.
    thickness : float
        Out-of-plane thickness, m. Default 1.
    centres : array_like, shape (M, 2), optional
        Explicit circle centres, m, instead of the draw (e.g. to follow a packing's
        translation or compare specimens at the same points).
    """

    def __init__(
        self,
        n_radii: int = 50,
        n_centres: int = 100,
        threshold: float = 0.05,
        seed: int = 0,
        thickness: float = 1.0,
        centres: ArrayLike | None = None,
    ) -> None:
        for name, v in (("n_radii", n_radii), ("n_centres", n_centres)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"`{name}` must be a positive int, got {v!r}")
        if not (0.0 < float(threshold) < 1.0):
            raise ValueError(f"`threshold` must be in (0, 1), got {threshold!r}")
        self.n_radii, self.n_centres, self.threshold = n_radii, n_centres, float(threshold)
        self.seed, self.thickness = int(seed), float(thickness)
        self.centres = None if centres is None else as_points("centres", centres)
        if self.centres is not None and self.centres.shape[0] == 0:
            raise ValueError("`centres` must hold at least one centre")

    def compute(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        contacts: Any,
        box: tuple[tuple[float, float], tuple[float, float]] | None = None,
        periodic: Periodic | None = None,
    ) -> CoupleStressSize:
        """Run the study inside the walls ``box = ((xmin, ymin), (xmax, ymax))``
        (None: no walls, the particles' extent), across the sides of the ``periodic``
        box ``(x, y)``, each ``(lo, hi)`` or None (a side of ``box`` along a periodic
        axis is not a wall)."""
        pos = as_points("positions", positions)
        rad = _radii(radii, pos.shape[0])
        arrays = _contact_arrays(contacts)
        per = _contacts_box(contacts, periodic)
        box = as_box("box", box, pos if per is None else None)
        self._result = _native.couple_stress_size_study(
            pos,
            rad,
            *arrays,
            box,
            n_radii=self.n_radii,
            n_centres=self.n_centres,
            threshold=self.threshold,
            seed=self.seed,
            thickness=self.thickness,
            periodic=per,
            centres=self.centres,
        )
        return self

    radii = property(lambda self: self._get("radii"), doc="Circle radii R, m.")
    j_of_mean = property(
        lambda self: self._get("j_of_mean"), doc="J of the averaged couple stress, / (p d)^2."
    )
    mean_of_j = property(
        lambda self: self._get("mean_of_j"), doc="Average of J over the centres, / (p d)^2."
    )
    ratio = property(lambda self: self._get("ratio"), doc="J(mu_R) / J(mu at R = d).")
    characterization_size = property(
        lambda self: self._get("characterization_size"),
        doc="Characterization size, m (None when not reached).",
    )
    characterization_size_over_d = property(
        lambda self: self._get("characterization_size_over_d"), doc="The size in diameters."
    )

    def plot(self, ax: Any = None) -> Any:
        """Both curves against R/d with the characterization size marked."""
        import matplotlib.pyplot as plt

        d = self._get("diameter")
        if ax is None:
            _, ax = plt.subplots()
        x = self.radii / d
        ax.semilogy(x, self.j_of_mean, label=LABELS["J(mu_R)"])
        ax.semilogy(x, self.mean_of_j, label=LABELS["<J>(R)"])
        size = self.characterization_size_over_d
        if size is not None:
            ax.axvline(size, color="C3", ls="--", label=f"size $R_c = {size:.1f}\\,d$")
        ax.set_xlabel(LABELS["R/d"])
        ax.set_ylabel(LABELS["J"])
        ax.legend()
        return ax

    def __repr__(self) -> str:
        return (
            f"CoupleStressSize(n_radii={self.n_radii}, n_centres={self.n_centres}, "
            f"threshold={self.threshold})"
        )


class PackingStructure(_Compute):
    """The packing's covariates beside its heterogeneous degrees (SPEC section 9), so
    that a fit of the peak against heterogeneity can control for density and order:
    the hexatic order of the ``n_neighbors`` shell, ``psi6_i = (1/n) sum_j exp(6 i
    theta_ij)``, as its local mean ``psi6 = mean |psi6_i|`` (1 for any hexagonal
    lattice, about 0.6 for a random dense packing) and its global ``|mean psi6_i|``
    over the particles farther than ``margin_diameters`` mean diameters from the walls;
    the mechanical coordination without rattlers (Thornton 2000, wall contacts
    counted); the mean and largest overlap over the pair's mean diameter
    (``r_i + r_j - |x_j - x_i|``; a wall contact ``r - distance to the nearest wall``
    over ``2 r``); the porosity ``1 - sum(pi r^2) / area`` of the box.

    The parameters are checked by the engine's analysis, which names the bad one.
    """

    def __init__(self, n_neighbors: int = 6, margin_diameters: float = 2.0) -> None:
        self.n_neighbors, self.margin_diameters = n_neighbors, margin_diameters

    def compute(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        contacts: Any,
        box: tuple[tuple[float, float], tuple[float, float]] | None = None,
        periodic: Periodic | None = None,
    ) -> PackingStructure:
        """The covariates of the packing with its ``contacts`` (a snapshot's
        :meth:`~pygranhet.files.RunFile.contacts`, or a mapping of the same arrays;
        points and forces are not used) inside the walls ``box = ((xmin, ymin),
        (xmax, ymax))``: None means no walls, NaN porosity, and wall contacts counted
        in the coordination only (nothing locates the walls to measure their overlaps).
        ``periodic`` as in :meth:`Heterogeneity.compute`."""
        pos = as_points("positions", positions)
        rad = _radii(radii, pos.shape[0])
        arrays = _contact_arrays(contacts)
        per = _contacts_box(contacts, periodic)
        box = as_box("box", box, pos if per is None else None)
        self._result = _native.packing_structure(
            pos,
            rad,
            *arrays,
            box,
            n_neighbors=self.n_neighbors,
            margin_diameters=self.margin_diameters,
            periodic=per,
        )
        return self

    psi6 = property(lambda self: self._get("psi6"), doc="Local hexatic order mean |psi6_i|.")
    psi6_global = property(
        lambda self: self._get("psi6_global"), doc="Global hexatic order |mean psi6_i|."
    )
    psi6_particle = property(
        lambda self: self._get("psi6_particle"), doc="psi6_i per particle as (re, im), (N, 2)."
    )
    near_boundary = property(
        lambda self: self._get("near_boundary"), doc="Particles left out of the psi6 means."
    )
    n_included = property(lambda self: self._get("n_included"), doc="Particles in psi6.")
    mechanical_coordination = property(
        lambda self: self._get("mechanical_coordination"),
        doc="(sum of contacts - N_1) / (N - N_0 - N_1), rattlers left out.",
    )
    rattlers = property(lambda self: self._get("rattlers"), doc="Particles with < 2 contacts.")
    mean_overlap = property(
        lambda self: self._get("mean_overlap"), doc="Mean overlap / d (NaN: no contact)."
    )
    max_overlap = property(lambda self: self._get("max_overlap"), doc="Largest overlap / d.")
    n_overlaps = property(
        lambda self: self._get("n_overlaps"), doc="Contacts in the overlap figures."
    )
    porosity = property(
        lambda self: self._get("porosity"), doc="1 - sum(pi r^2) / box area (NaN: no box)."
    )

    def __repr__(self) -> str:
        if self._result is None:
            return (
                f"PackingStructure(n_neighbors={self.n_neighbors}, "
                f"margin_diameters={self.margin_diameters})"
            )
        return (
            f"PackingStructure(psi6={self.psi6:.3f}, mechanical_coordination="
            f"{self.mechanical_coordination:.3f}, mean_overlap={self.mean_overlap:.2e}, "
            f"porosity={self.porosity:.4f})"
        )


class Fabric(_Compute):
    """The contact fabric (Satake; Oda): ``F = (1/N_c) sum_c n_c (x) n_c`` over the
    disk–disk contact normals (unit branch vectors centre to centre), its anisotropy
    ``a = 2 (F_1 - F_2)`` — the ``a`` of Rothenburg and Bathurst's
    ``E(theta) = (1 + a cos 2 (theta - theta_a)) / (2 pi)``, 0 for isotropic normals —
    and its major direction ``theta_a``; with ``force_weighted`` each contact weighs by
    its normal force. Wall contacts are not counted. :meth:`plot` draws the rose of
    contact-normal directions with the fitted ``E(theta)``."""

    def __init__(self, force_weighted: bool = False) -> None:
        if not isinstance(force_weighted, bool):
            raise TypeError(f"`force_weighted` must be a bool, got {force_weighted!r}")
        self.force_weighted = force_weighted

    def compute(
        self, positions: ArrayLike, contacts: Any, periodic: Periodic | None = None
    ) -> Fabric:
        """The fabric of a packing's ``contacts`` (a snapshot's
        :meth:`~pygranhet.files.RunFile.contacts` or :meth:`pygranhet.Simulation.contacts`)."""
        pos = as_points("positions", positions)
        arrays = _contact_arrays(contacts)
        per = _contacts_box(contacts, periodic)
        self._result = _native.fabric(
            pos, *arrays, force_weighted=self.force_weighted, periodic=per
        )
        return self

    tensor = property(lambda self: self._get("tensor"), doc="F, (2, 2), trace 1.")
    anisotropy = property(lambda self: self._get("anisotropy"), doc="a = 2 (F_1 - F_2).")
    direction_deg = property(
        lambda self: self._get("direction_deg"), doc="theta_a of F_1, degrees in [0, 180)."
    )
    angles_deg = property(
        lambda self: self._get("angles_deg"), doc="Each contact's normal angle, [0, 180)."
    )
    n_contacts = property(lambda self: self._get("n_contacts"), doc="Contacts counted.")

    def plot(self, ax: Any = None, bins: int = 36) -> Any:
        """The rose of contact-normal directions over the full circle (each normal and
        its opposite), as the fraction per bin, with the fitted ``E(theta)``; on a
        polar Axes (made when ``ax`` is None). Returns the Axes."""
        import matplotlib.pyplot as plt

        if isinstance(bins, bool) or not isinstance(bins, int) or bins < 4 or bins % 2:
            raise ValueError(f"`bins` must be an even int >= 4, got {bins!r}")
        if ax is None:
            _, ax = plt.subplots(subplot_kw={"projection": "polar"})
        t = np.radians(self.angles_deg)
        both = np.concatenate([t, t + np.pi])
        counts, edges = np.histogram(both, bins=bins, range=(0.0, 2 * np.pi))
        width = edges[1] - edges[0]
        density = counts / (both.size * width)
        ax.bar(edges[:-1], density, width=width, align="edge", alpha=0.6, label="contacts")
        th = np.linspace(0, 2 * np.pi, 361)
        ta = np.radians(self.direction_deg)
        ax.plot(th, (1 + self.anisotropy * np.cos(2 * (th - ta))) / (2 * np.pi), "k-",
                label=f"$E(\\theta)$, $a = {self.anisotropy:.3f}$")  # fmt: skip
        ax.set_title(f"contact normals ({self.n_contacts} contacts)")
        ax.legend(loc="lower left", fontsize=7)
        return ax

    def __repr__(self) -> str:
        if self._result is None:
            return f"Fabric(force_weighted={self.force_weighted})"
        return (
            f"Fabric(anisotropy={self.anisotropy:.4f}, direction_deg={self.direction_deg:.1f}, "
            f"n_contacts={self.n_contacts})"
        )


class ShearBand(_Compute):
    """The shear band of a strain field (SPEC section 3).

    1. The mask: particles whose maximum shear exceeds a threshold. By default the
       threshold comes from the distribution itself: Otsu's split of
       ``ln(max_shear)`` into the band and the background, the split with the largest
       between-class variance. ``k_std`` gives ``mean + k_std std`` instead (SPEC's
       rule; on small specimens the band inflates the std and ``k_std=2`` keeps a
       fifth of it), ``threshold`` a fixed strain.
    2. The deformation mode of the snapshot (``single_band``, ``crossing_bands`` or
       ``diffuse_bulging``) from the mask's connected parts and their orientations
       (``hetero_analysis::classify_deformation``).
    3. The band: the particles of the strongest orientation (within 15 degrees of it,
       in the part that holds most of them), its inclination, thickness and centroid.
       A diffuse field has none (None), whatever its mask.

    Inclinations are degrees from +x, counter-clockwise, in [0, 180): a band rising to
    the right (``/``) lies in (0, 90), a falling one (``\\``) in (90, 180), so the two
    conjugate bands of a biaxial test (each at 45 + phi/2 from the horizontal, the
    major principal plane under vertical loading: e.g. 60 and 120) are told apart;
    :attr:`dip` is the angle from the horizontal in [0, 90] and :attr:`sense`
    ``"rising"`` or ``"falling"``.
    """

    def __init__(self, k_std: float | None = None, threshold: float | None = None) -> None:
        if k_std is not None and threshold is not None:
            raise ValueError("give at most one of `k_std` and `threshold`")
        if k_std is not None:
            k = float(k_std)
            if not np.isfinite(k) or k < 0:
                raise ValueError(f"`k_std` must be finite and >= 0, got {k_std!r}")
            k_std = k
        if threshold is not None and not np.isfinite(float(threshold)):
            raise ValueError(f"`threshold` must be finite, got {threshold!r}")
        self.k_std = k_std
        self.threshold = None if threshold is None else float(threshold)
        self._positions: NDArray[np.float64] | None = None

    def compute(self, positions: ArrayLike, radii: ArrayLike, max_shear: ArrayLike) -> ShearBand:
        """Find the band of the per-particle ``max_shear`` (e.g.
        ``ParticleStrain.max_shear``)."""
        pos = as_points("positions", positions)
        rad = _radii(radii, pos.shape[0])
        shear = _series("max_shear", max_shear)
        if shear.shape != (pos.shape[0],):
            raise ValueError(f"`max_shear` must have shape ({pos.shape[0]},), got {shear.shape}")
        self._result = _native.shear_band(
            pos, rad, shear, k_std=self.k_std, absolute=self.threshold
        )
        self._positions, self._radii = pos, rad
        return self

    band = property(
        lambda self: self._get("band"),
        doc="Particles of the band along the strongest orientation (all False if none).",
    )
    threshold_value = property(
        lambda self: self._get("threshold"), doc="The threshold on the maximum shear used."
    )

    @property
    def inclinations(self) -> NDArray[np.float64]:
        """Every dominant band orientation of the mode, strongest first, degrees in
        [0, 180) (two or more: crossing bands)."""
        return np.degrees(np.asarray(self._get("orientations"), dtype=np.float64))

    @property
    def dip(self) -> float | None:
        """The band's angle from the horizontal, degrees in [0, 90], or None."""
        incl = self.inclination
        return None if incl is None else min(incl, 180.0 - incl)

    @property
    def sense(self) -> str | None:
        """``"rising"`` (``/``, inclination below 90) or ``"falling"`` (``\\``), or
        None."""
        incl = self.inclination
        return None if incl is None else ("rising" if incl <= 90.0 else "falling")

    mask = property(lambda self: self._get("mask"), doc="Particles in the band.")
    n_band = property(lambda self: self._get("n_band"), doc="Particles in the band.")
    fraction = property(lambda self: self._get("fraction"), doc="Fraction in the band.")
    thickness = property(
        lambda self: self._get("thickness"),
        doc="Band thickness ``sqrt(12) std`` across it, m, or None.",
    )
    centroid = property(lambda self: self._get("centroid"), doc="Band centroid, m, or None.")
    mode = property(lambda self: self._get("mode"), doc="Deformation mode of the snapshot.")

    @property
    def inclination(self) -> float | None:
        """Inclination of the band from +x, degrees in [0, 180) (rising ``/`` below 90,
        falling above), or None when the field is diffuse."""
        rad = self._get("inclination")
        return None if rad is None else float(np.degrees(rad))

    def plot(self, ax: Any = None, band_color: str = "C3", other_color: str = "0.82") -> Any:
        """The mask in two colours: the particles above the threshold in
        ``band_color``, the others in ``other_color``, drawn to scale, with a
        two-entry legend (no colorbar: the mask has two values); the band, when there
        is one, marked over it by its axis and edges (:meth:`mark`). Returns the
        Axes."""
        import matplotlib.pyplot as plt
        from matplotlib.collections import PatchCollection
        from matplotlib.colors import to_rgba
        from matplotlib.patches import Circle, Patch

        mask = np.asarray(self.mask, dtype=bool)
        assert self._positions is not None
        if ax is None:
            _, ax = plt.subplots()
        inside, outside = to_rgba(band_color), to_rgba(other_color)
        circles = [
            Circle((x, y), r) for (x, y), r in zip(self._positions, self._radii, strict=True)
        ]
        faces = np.where(mask[:, None], inside, outside)
        ax.add_collection(PatchCollection(circles, facecolors=faces, edgecolor="none"))
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel(LABELS["x"])
        ax.set_ylabel(LABELS["y"])
        n = int(mask.sum())
        ax.legend(
            handles=[
                Patch(color=inside, label=f"above threshold ({n})"),
                Patch(color=outside, label=f"below ({mask.size - n})"),
            ],
            fontsize="small",
            loc="upper right",
            framealpha=0.9,
        )
        self.mark(ax)
        incl = self.inclination
        where = "no band" if incl is None else f"band at {incl:.1f}° ({self.sense})"
        ax.set_title(f"{self.mode.replace('_', ' ')}, {where}")
        return ax

    def mark(self, ax: Any, color: str = "c") -> Any:
        """Draw the band on ``ax`` (e.g. over a strain map): its axis through the
        centroid at the inclination (solid) and its edges half a thickness either
        side (dashed), across the particles' extent. Nothing is drawn when there is
        no band. Returns the Axes."""
        centroid, thickness = self.centroid, self.thickness
        if centroid is None or thickness is None or self.inclination is None:
            return ax
        assert self._positions is not None
        a = np.radians(self.inclination)
        u, n = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        lo, hi = self._positions.min(axis=0), self._positions.max(axis=0)
        half = 0.5 * float(np.hypot(*(hi - lo)))
        c = np.asarray(centroid)
        for offset, style in ((0.0, "-"), (0.5 * thickness, "--"), (-0.5 * thickness, "--")):
            p0, p1 = c + offset * n - half * u, c + offset * n + half * u
            ax.plot([p0[0], p1[0]], [p0[1], p1[1]], style, color=color, lw=1.2)
        ax.set_xlim(lo[0] - self._radii.max(), hi[0] + self._radii.max())
        ax.set_ylim(lo[1] - self._radii.max(), hi[1] + self._radii.max())
        return ax

    def track(self, run: RunFile, reference: str | None = None, n_neighbors: int = 6) -> BandTrack:
        """The band of each snapshot of ``run`` with this object's threshold: a
        computed :class:`BandTrack`."""
        return BandTrack(self.k_std, self.threshold, n_neighbors).compute(run, reference)

    def __repr__(self) -> str:
        return f"ShearBand(k_std={self.k_std}, threshold={self.threshold})"


class BandTrack(_Compute):
    """Band generation and growth over the snapshots of a run (SPEC section 3): the
    maximum shear of each particle from the reference state to each later snapshot
    (:class:`ParticleStrain`, neighbours chosen in the reference), then the band of
    each snapshot as :class:`ShearBand` finds it (``hetero_analysis::band_evolution``):
    inclination, thickness, fraction and deformation mode against axial strain.

    Parameters
    ----------
    k_std, threshold : float, optional
        The band threshold, as for :class:`ShearBand` (default: Otsu's split of each
        snapshot's distribution).
    n_neighbors : int
        Neighbours of the strain fit. Default 6.
    """

    def __init__(
        self, k_std: float | None = None, threshold: float | None = None, n_neighbors: int = 6
    ) -> None:
        self._band = ShearBand(k_std, threshold)
        self._strain = ParticleStrain(n_neighbors)
        self.k_std, self.threshold, self.n_neighbors = self._band.k_std, threshold, n_neighbors

    def compute(self, run: RunFile, reference: str | None = None) -> BandTrack:
        """Track the band over the snapshots of ``run`` (a :class:`pygranhet.RunFile`)
        taken after ``reference`` (a snapshot label; default the reference state of
        the shearing, :meth:`RunFile.shear_snapshots`)."""
        from pygranhet.files import RunFile

        if not isinstance(run, RunFile):
            raise TypeError(f"`run` must be a pygranhet.RunFile, got {type(run).__name__}")
        snaps = run.snapshots
        if reference is None:
            shear = run.shear_snapshots()
            if not shear:
                raise ValueError("`run` has no snapshot of the shearing to start from")
            ref, later = shear[0], shear[1:]
        else:
            ref = run.snapshot(reference)
            k = next(i for i, s in enumerate(snaps) if s is ref)
            later = snaps[k + 1 :]
        later = [s for s in later if s.positions.shape == ref.positions.shape]
        if not later:
            raise ValueError(f"`run` has no snapshot after {ref.label!r}")
        shears = [self._strain.compute(ref.positions, s.positions).max_shear for s in later]
        self._result = {
            "bands": _native.band_evolution(
                [s.positions for s in later],
                [np.ascontiguousarray(s.radii) for s in later],
                shears,
                k_std=self.k_std,
                absolute=self.threshold,
            ),
            "axial_strain": np.array([s.axial_strain - ref.axial_strain for s in later]),
            "labels": [s.label for s in later],
            "diameter": float(2.0 * np.mean(ref.radii)),
        }
        self._max_shear = shears
        return self

    def _column(self, key: str) -> NDArray[np.float64]:
        return np.array([np.nan if b[key] is None else float(b[key]) for b in self._get("bands")])

    axial_strain = property(
        lambda self: self._get("axial_strain"),
        doc="Axial strain of each snapshot from the reference.",
    )
    labels = property(lambda self: self._get("labels"), doc="Labels of the snapshots tracked.")

    @property
    def inclination(self) -> NDArray[np.float64]:
        """Band inclination from +x, degrees in [0, 180): rising (``/``) below 90,
        falling above (NaN: no band, the field is diffuse)."""
        return np.degrees(self._column("inclination"))

    @property
    def thickness(self) -> NDArray[np.float64]:
        """Band thickness, m (NaN: no band)."""
        return self._column("thickness")

    @property
    def fraction(self) -> NDArray[np.float64]:
        """Fraction of the particles in the band."""
        return self._column("fraction")

    @property
    def n_band(self) -> NDArray[np.int64]:
        """Particles in the band."""
        return np.array([b["n_band"] for b in self._get("bands")], dtype=np.int64)

    @property
    def modes(self) -> list[str]:
        """Deformation mode of each snapshot."""
        return [b["mode"] for b in self._get("bands")]

    @property
    def masks(self) -> list[NDArray[np.bool_]]:
        """Band mask of each snapshot."""
        return [b["mask"] for b in self._get("bands")]

    @property
    def max_shear(self) -> list[NDArray[np.float64]]:
        """Maximum shear of each particle from the reference, per snapshot."""
        self._get("bands")
        return self._max_shear

    def plot(
        self,
        ax: Any = None,
        field: str = "inclination",
        color: str | None = None,
        label: str | None = None,
    ) -> Any:
        """``field`` (``"inclination"`` in degrees or ``"thickness"`` in mean
        diameters) against axial strain (%). Returns the Axes."""
        if field not in ("inclination", "thickness"):
            raise ValueError(f"`field` must be 'inclination' or 'thickness', got {field!r}")
        import matplotlib.pyplot as plt

        if field == "inclination":
            y = self.inclination
        else:
            y = self.thickness / self._get("diameter")
        if ax is None:
            _, ax = plt.subplots()
        ax.plot(100 * self.axial_strain, y, "o-", color=color, label=label, ms=4)
        ax.set_xlabel(LABELS["axial_strain"])
        ax.set_ylabel(LABELS[field])
        if label is not None:
            ax.legend()
        return ax

    def __repr__(self) -> str:
        return (
            f"BandTrack(k_std={self.k_std}, threshold={self.threshold}, "
            f"n_neighbors={self.n_neighbors})"
        )


class Consistency(_Compute):
    """How far heterogeneity and strain agree (SPEC section 3): Pearson and Spearman
    correlation of a per-particle heterogeneity field with a strain field, per particle
    and on a grid of ``nx`` x ``ny`` cells (cells with fewer than ``min_count``
    particles left out)."""

    def __init__(self, nx: int = 10, ny: int = 15, min_count: int = 3) -> None:
        for name, v in (("nx", nx), ("ny", ny), ("min_count", min_count)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"`{name}` must be a positive int, got {v!r}")
        self.nx, self.ny, self.min_count = nx, ny, min_count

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
