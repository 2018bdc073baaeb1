"""Shear bands, deformation modes and their track over a run (SPEC section 3; hetero-
analysis `shear_band`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import as_points
from pygranhet.analysis._base import DEFAULTS, LABELS, _Compute, _radii, _series
from pygranhet.analysis.strain import ParticleStrain

if TYPE_CHECKING:
    from pygranhet.files import RunFile


class ShearBand(_Compute):
    """The shear band of a strain field (SPEC section 3).

    1. The mask: particles whose maximum shear exceeds a threshold. By default the
       threshold comes from the distribution itself: Otsu's split of ``max_shear``
       into the band and the background, the split with the largest between-class
       variance. ``k_std`` gives ``mean + k_std std`` instead (SPEC's rule; on small
       specimens the band inflates the std and ``k_std=2`` keeps under half of it,
       44 % on average on hetero-analysis's synthetic bands), ``threshold`` a fixed
       strain.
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

    def __init__(
        self,
        k_std: float | None = DEFAULTS["shear_band"]["k_std"],
        threshold: float | None = DEFAULTS["shear_band"]["threshold"],
    ) -> None:
        _native.validate_analysis_params("shear_band", k_std=k_std, threshold=threshold)
        self.k_std = None if k_std is None else float(k_std)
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
            pos, rad, shear, k_std=self.k_std, threshold=self.threshold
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
        """``"rising"`` (``/``, inclination below 90) or ``"falling"`` (``\\``,
        from 90 on), or None."""
        incl = self.inclination
        return None if incl is None else ("rising" if incl < 90.0 else "falling")

    mask = property(
        lambda self: self._get("mask"),
        doc="Particles above the threshold (the mask; :attr:`band` is the band in it).",
    )
    n_band = property(
        lambda self: self._get("n_band"), doc="Particles above the threshold (the mask's)."
    )
    fraction = property(
        lambda self: self._get("fraction"), doc="Fraction of the particles above the threshold."
    )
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

    def track(
        self,
        run: RunFile,
        reference: str | None = None,
        n_neighbors: int = DEFAULTS["strain"]["n_neighbors"],
    ) -> BandTrack:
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
        self,
        k_std: float | None = DEFAULTS["shear_band"]["k_std"],
        threshold: float | None = DEFAULTS["shear_band"]["threshold"],
        n_neighbors: int = DEFAULTS["strain"]["n_neighbors"],
    ) -> None:
        self._band = ShearBand(k_std, threshold)
        self._strain = ParticleStrain(n_neighbors)
        self.k_std, self.threshold = self._band.k_std, self._band.threshold
        self.n_neighbors = self._strain.n_neighbors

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
                threshold=self.threshold,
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
