"""The couple stress and its characterization size (SPEC section 6; hetero-analysis
`couple_stress`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from pygranhet import _native
from pygranhet._convert import Periodic, as_box, as_points
from pygranhet.analysis._base import (
    DEFAULTS,
    LABELS,
    _Compute,
    _contact_arrays,
    _contacts_box,
    _radii,
)

if TYPE_CHECKING:
    pass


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
        Circle radii from d to the largest that fits (>= 2; default 50), and centres
        drawn in the central half of the domain with ``seed`` (>= 1; default 100);
        hetero-analysis bounds each and their product.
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
        n_radii: int = DEFAULTS["couple_stress"]["n_radii"],
        n_centres: int = DEFAULTS["couple_stress"]["n_centres"],
        threshold: float = DEFAULTS["couple_stress"]["threshold"],
        seed: int = DEFAULTS["couple_stress"]["seed"],
        thickness: float = DEFAULTS["couple_stress"]["thickness"],
        centres: ArrayLike | None = None,
    ) -> None:
        points = None if centres is None else as_points("centres", centres)
        _native.validate_analysis_params(
            "couple_stress",
            n_radii=n_radii,
            n_centres=n_centres,
            threshold=threshold,
            seed=seed,
            thickness=thickness,
            centres=points,
        )
        self.n_radii, self.n_centres = int(n_radii), int(n_centres)
        self.threshold, self.seed, self.thickness = float(threshold), int(seed), float(thickness)
        self.centres = points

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
