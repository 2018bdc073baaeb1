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
