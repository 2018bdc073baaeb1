"""granhet: 2D DEM simulation of granular assemblies and the micromechanics of
their heterogeneity.

The physics lives in Rust (``pygranhet._native``); this package validates inputs,
converts them once and hands them over.
"""

from pygranhet._native import (
    AnalysisError,
    FileError,
    GranhetError,
    SceneError,
    SimulationError,
    __version__,
)
from pygranhet.experiments import biaxial, resume
from pygranhet.files import RunFile, Snapshot, open_run
from pygranhet.lammps import read_lammps_dump, write_lammps_data
from pygranhet.simulation import Simulation

open = open_run  # noqa: A001 - `pygranhet.open(path)` is the documented entry point

__all__ = [
    "AnalysisError",
    "biaxial",
    "FileError",
    "RunFile",
    "Snapshot",
    "open",
    "open_run",
    "read_lammps_dump",
    "resume",
    "GranhetError",
    "SceneError",
    "Simulation",
    "SimulationError",
    "write_lammps_data",
    "__version__",
]
