"""Love-Weber stress of a region (SPEC sections 2 and 6; hetero-analysis `stress`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from pygranhet import _native
from pygranhet._convert import Periodic, as_points
from pygranhet.analysis._base import DEFAULTS, _Compute, _contact_arrays, _contacts_box, _radii

if TYPE_CHECKING:
    pass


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

    def __init__(
        self,
        thickness: float = DEFAULTS["stress"]["thickness"],
        weighting: str = DEFAULTS["stress"]["weighting"],
    ) -> None:
        _native.validate_analysis_params("stress", thickness=thickness, weighting=weighting)
        self.thickness, self.weighting = float(thickness), weighting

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
