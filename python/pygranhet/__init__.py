"""granhet: 2D DEM simulation of granular assemblies and the micromechanics of
their heterogeneity.

The physics lives in Rust (``pygranhet._native``); this package validates inputs,
converts them once and hands them over.
"""

from pygranhet._native import (
    AnalysisError,
    GranhetError,
    SceneError,
    SimulationError,
    __version__,
)
from pygranhet.simulation import Simulation

__all__ = [
    "AnalysisError",
    "GranhetError",
    "SceneError",
    "Simulation",
    "SimulationError",
    "__version__",
]
