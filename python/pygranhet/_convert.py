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


def as_periodic(name: str, value: object) -> Periodic | None:
    """A periodic box ``(x, y)``, each ``(lo, hi)`` floats with ``lo < hi`` or None
    (that axis is not periodic), as :attr:`pygranhet.Simulation.periodic` gives it;
    None passes through. ``TypeError`` for another shape, ``ValueError`` for bad
    numbers, both naming ``name``."""
    if value is None:
        return None
    shape = f"`{name}` must be a pair (x, y) of intervals (lo, hi) or None"
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{shape}, got {value!r}")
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
            raise TypeError(f"{shape}; its {axis} entry is {interval!r}")
        try:
            lo, hi = float(interval[0]), float(interval[1])
        except (TypeError, ValueError):
            raise TypeError(f"{shape}; its {axis} entry is {interval!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(
                f"`{name}`: the {axis} interval ({lo}, {hi}) must be finite with lo < hi"
            )
        axes.append((lo, hi))
    return (axes[0], axes[1])
