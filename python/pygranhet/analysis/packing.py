"""Packing structure: psi6, mechanical coordination, overlaps, porosity (SPEC section 9;
hetero-analysis `packing`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from pygranhet import _native
from pygranhet._convert import Periodic, as_box, as_points
from pygranhet.analysis._base import DEFAULTS, _Compute, _contact_arrays, _contacts_box, _radii

if TYPE_CHECKING:
    pass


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

    The parameters are checked by hetero-analysis when the object is made, and the
    error (:class:`pygranhet.AnalysisError`) names the bad one.
    """

    def __init__(
        self,
        n_neighbors: int = DEFAULTS["packing"]["n_neighbors"],
        margin_diameters: float = DEFAULTS["packing"]["margin_diameters"],
    ) -> None:
        _native.validate_analysis_params(
            "packing", n_neighbors=n_neighbors, margin_diameters=margin_diameters
        )
        self.n_neighbors, self.margin_diameters = int(n_neighbors), float(margin_diameters)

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
