"""Particle strain from the displacement of each particle's neighbours (SPEC section 3;
hetero-analysis `strain`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import Periodic, as_periodic, as_points
from pygranhet.analysis._base import DEFAULTS, LABELS, _Compute, _draw_disks, _norm, _radii

if TYPE_CHECKING:
    pass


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
        Neighbours per particle, fixed in the reference (>= 2). Default 6.
    degeneracy_tolerance : float
        A neighbourhood is degenerate when ``det(A) <= tol tr(A)^2``, in [0, 0.25)
        (``det(A) / tr(A)^2`` never exceeds 1/4). Default 1e-10.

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

    def __init__(
        self,
        n_neighbors: int = DEFAULTS["strain"]["n_neighbors"],
        degeneracy_tolerance: float = DEFAULTS["strain"]["degeneracy_tolerance"],
    ) -> None:
        _native.validate_analysis_params(
            "strain", n_neighbors=n_neighbors, degeneracy_tolerance=degeneracy_tolerance
        )
        self.n_neighbors = int(n_neighbors)
        self.degeneracy_tolerance = float(degeneracy_tolerance)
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
