"""Force chains after Peters et al. (2005) (SPEC section 4; hetero-analysis `force_chains`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import Periodic, as_points
from pygranhet.analysis._base import (
    DEFAULTS,
    LABELS,
    _Compute,
    _contact_arrays,
    _contacts_box,
    _nearest,
    _radii,
    _unwrapped,
)

if TYPE_CHECKING:
    pass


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
    the ``periodic`` box, chains run on across the periodic sides.

    Parameters
    ----------
    max_angle_deg : float
        Largest angle between a contact's branch vector and the major direction, in
        (0, 90) degrees. Default 45 (Peters et al.).
    min_particles : int
        Shortest chain kept (>= 2). Default 3.
    thickness : float
        Out-of-plane thickness, m (> 0). Default 1.
    """

    def __init__(
        self,
        max_angle_deg: float = DEFAULTS["force_chains"]["max_angle_deg"],
        min_particles: int = DEFAULTS["force_chains"]["min_particles"],
        thickness: float = DEFAULTS["force_chains"]["thickness"],
    ) -> None:
        _native.validate_analysis_params(
            "force_chains",
            max_angle_deg=max_angle_deg,
            min_particles=min_particles,
            thickness=thickness,
        )
        self.max_angle_deg, self.min_particles = float(max_angle_deg), int(min_particles)
        self.thickness = float(thickness)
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
            thickness=self.thickness,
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
