"""The contact fabric tensor and its anisotropy (hetero-analysis `fabric`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from pygranhet import _native
from pygranhet._convert import Periodic, as_points
from pygranhet.analysis._base import _Compute, _contact_arrays, _contacts_box

if TYPE_CHECKING:
    pass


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
