"""What the analyses share: the compute-object base, array checks, the contact arrays,
the typeset labels and the disk drawing."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import Periodic, as_periodic, as_points

if TYPE_CHECKING:
    pass


#: The analyses' default parameters, ``{analysis: {parameter: value}}``, from
#: hetero-analysis's own ``Default``s and constants. Every analysis class with
#: parameters takes its signature's defaults from here; the binding's signatures
#: repeat them, held equal by tests/python/test_analysis.py. The same names check
#: parameters: ``_native.validate_analysis_params(analysis, **params)``, which each
#: constructor calls, raises the :class:`pygranhet.AnalysisError` that the analysis
#: itself raises on a bad value.
DEFAULTS: dict[str, dict[str, Any]] = _native.analysis_defaults()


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
