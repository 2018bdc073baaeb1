"""The first peak of a stress-strain curve, replicate spreads and the peak-heterogeneity
regression (SPEC section 5; hetero-analysis `peak`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet.analysis._base import DEFAULTS, LABELS, _annotate, _Compute, _number, _series

if TYPE_CHECKING:
    pass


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
        smoothing_window: int = DEFAULTS["first_peak"]["smoothing_window"],
        prominence_fraction: float = DEFAULTS["first_peak"]["prominence_fraction"],
        min_prominence: float | None = DEFAULTS["first_peak"]["min_prominence"],
        min_rows_before: int = DEFAULTS["first_peak"]["min_rows_before"],
        marker_window: int = DEFAULTS["first_peak"]["marker_window"],
        strain_step: float | None = None,
    ) -> None:
        _native.validate_analysis_params(
            "first_peak",
            smoothing_window=smoothing_window,
            prominence_fraction=prominence_fraction,
            min_prominence=min_prominence,
            min_rows_before=min_rows_before,
            marker_window=marker_window,
        )
        # The resampling is Python's own (no hetero-analysis parameter): checked here.
        step = None if strain_step is None else float(strain_step)
        if step is not None and not (np.isfinite(step) and step > 0):
            raise ValueError(f"`strain_step` must be None or finite and > 0, got {strain_step!r}")
        self.strain_step = step
        self.smoothing_window = int(smoothing_window)
        self.prominence_fraction = float(prominence_fraction)
        self.min_prominence = None if min_prominence is None else float(min_prominence)
        self.min_rows_before = int(min_rows_before)
        self.marker_window = int(marker_window)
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
