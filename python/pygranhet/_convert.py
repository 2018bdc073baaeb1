"""Input checks shared by the package: each converts once and names the argument."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_points(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """An ``(N, 2)`` C-contiguous float64 array, or ``TypeError``/``ValueError``."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"`{name}` must be numeric, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"`{name}` must have shape (N, 2), got {arr.shape}")
    return arr


Interval = tuple[float, float]
Periodic = tuple[Interval | None, Interval | None]


def _short(value: object) -> str:
    """``value`` for an error message: an array by its shape and type, anything else
    by a repr cut to 80 characters (a message must not print a whole array)."""
    shape = getattr(value, "shape", None)
    if shape is not None and getattr(value, "dtype", None) is not None:
        return f"an array of shape {tuple(shape)} ({value.dtype})"  # type: ignore[attr-defined]
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def as_periodic(name: str, value: object) -> Periodic | None:
    """A periodic box ``(x, y)``, each ``(lo, hi)`` floats with ``lo < hi`` or None
    (that axis is not periodic), as :attr:`pygranhet.Simulation.periodic` gives it;
    None passes through. ``TypeError`` for another shape, ``ValueError`` for bad
    numbers, both naming ``name``."""
    if value is None:
        return None
    shape = f"`{name}` must be a pair (x, y) of intervals (lo, hi) or None"
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{shape}, got {_short(value)}")
    axes: list[Interval | None] = []
    for axis, interval in zip("xy", value, strict=True):
        if interval is None:
            axes.append(None)
            continue
        if (
            isinstance(interval, (str, bytes))
            or not isinstance(interval, (tuple, list, np.ndarray))
            or len(interval) != 2
        ):
            raise TypeError(f"{shape}; its {axis} entry is {_short(interval)}")
        try:
            lo, hi = float(interval[0]), float(interval[1])
        except (TypeError, ValueError):
            raise TypeError(f"{shape}; its {axis} entry is {_short(interval)}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(
                f"`{name}`: the {axis} interval ({lo}, {hi}) must be finite with lo < hi"
            )
        axes.append((lo, hi))
    return (axes[0], axes[1])


Box = tuple[tuple[float, float], tuple[float, float]]


def as_pair(name: str, value: object) -> tuple[float, float]:
    """Two finite floats ``(x, y)``, or ``TypeError``/``ValueError`` naming ``name``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list, np.ndarray)):
        raise TypeError(f"`{name}` must be a pair (x, y) of numbers, got {_short(value)}")
    if len(value) != 2:
        raise TypeError(
            f"`{name}` must be a pair (x, y) of numbers, got {len(value)}: {_short(value)}"
        )
    try:
        x, y = float(value[0]), float(value[1])
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a pair (x, y) of numbers, got {_short(value)}") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ValueError(f"`{name}` must be finite, got {_short(value)}")
    return x, y


def as_interval(name: str, value: object) -> tuple[float, float] | None:
    """``(lo, hi)`` finite with ``lo < hi``, or None."""
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list, np.ndarray)):
        raise TypeError(f"`{name}` must be an interval (lo, hi) or None, got {_short(value)}")
    if len(value) != 2:
        raise TypeError(f"`{name}` must be an interval (lo, hi) or None, got {_short(value)}")
    lo, hi = as_pair(name, value)
    if not lo < hi:
        raise ValueError(f"`{name}` = ({lo}, {hi}) must have lo < hi")
    return lo, hi


def as_box(name: str, value: object, positions: NDArray[np.float64] | None = None) -> Box | None:
    """The walls' box ``((xmin, ymin), (xmax, ymax))`` with ``max > min``, or None.
    With ``positions``, every centre must lie inside it (a box of the walls holds
    its particles; a box in other units or of another snapshot would not)."""
    if value is None:
        return None
    shape = f"`{name}` must be ((xmin, ymin), (xmax, ymax))"
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list, np.ndarray)):
        raise TypeError(f"{shape}, got {_short(value)}")
    if len(value) != 2 or any(
        isinstance(c, (str, bytes)) or not isinstance(c, (tuple, list, np.ndarray)) for c in value
    ):
        raise TypeError(f"{shape}, got {_short(value)}")
    lo, hi = as_pair(f"{name}[0]", value[0]), as_pair(f"{name}[1]", value[1])
    if not (hi[0] > lo[0] and hi[1] > lo[1]):
        raise ValueError(f"{shape} with max > min, got {_short(value)}")
    if positions is not None and positions.size:
        x, y = positions[:, 0], positions[:, 1]
        outside = int(np.sum((x < lo[0]) | (x > hi[0]) | (y < lo[1]) | (y > hi[1])))
        if outside:
            raise ValueError(
                f"`{name}` {(lo, hi)} leaves {outside} of {len(positions)} particle centres "
                "outside: pass the box of the walls that hold these particles, in metres "
                f"(the centres span x {x.min():.4g}..{x.max():.4g}, y {y.min():.4g}..{y.max():.4g})"
            )
    return (lo, hi)
