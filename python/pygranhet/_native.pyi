"""Stubs of the native module; checked against the built module by mypy stubtest."""

from collections.abc import Callable
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "__version__",
    "_panic_for_tests",
    "PHASES",
    "GranhetError",
    "SceneError",
    "SimulationError",
    "AnalysisError",
    "FileError",
    "Simulation",
    "read_run",
    "read_snapshot",
    "read_lammps_dump",
    "write_lammps_data",
    "run_biaxial",
    "resume_biaxial",
    "resolve_scene",
    "generate_specimen",
    "heterogeneity",
    "particle_strain",
    "find_peaks",
    "replicate_spread",
    "replicate_peak_stats",
    "linear_fit",
    "love_weber_stress",
    "force_chains",
    "couple_stress_size_study",
    "shear_band",
    "band_evolution",
    "consistency",
    "packing_structure",
    "fabric",
    "analysis_defaults",
    "validate_analysis_params",
    "simulation_defaults",
]

__version__: str
PHASES: tuple[str, ...]

# A periodic box: the (lo, hi) interval of each periodic axis, None for an open one.
_Periodic = tuple[tuple[float, float] | None, tuple[float, float] | None]

class GranhetError(Exception): ...
class SceneError(GranhetError): ...
class SimulationError(GranhetError): ...
class AnalysisError(GranhetError, ValueError): ...  # a bad parameter is a ValueError too
class FileError(GranhetError): ...

@final
class Simulation:
    def __new__(
        cls,
        positions: NDArray[np.float64],
        radii: NDArray[np.float64],
        *,
        velocities: NDArray[np.float64] | None = None,
        kn: float = 5e9,
        ks: float = 5e8,
        friction: float = 0.3,
        wall_friction: float = 0.0,
        density: float = 2650.0,
        thickness: float = 1.0,
        local_damping: float = 0.7,
        viscous_damping: float = 0.0,
        dt: float | None = None,
        dt_factor: float = 0.2,
        # (0.0, 0.0); pyo3 shows a tuple default as `...` in the runtime signature.
        gravity: tuple[float, float] = ...,
        periodic_x: tuple[float, float] | None = None,
        periodic_y: tuple[float, float] | None = None,
        walls: list[tuple[tuple[float, float], tuple[float, float]]] | None = None,
        rotation: bool = True,
        track_energy: bool = False,
        seed: int = 1,
        contact_convention: str = "granhet",
        contact_model: str = "hertz",
        normal_damping_ratio: float = 0.0,
        shear_damping_ratio: float = 0.0,
        rolling: tuple[float, float, float] | None = None,
    ) -> Simulation: ...
    def run(self, steps: int) -> None: ...
    def run_until(
        self,
        *,
        unbalanced_ratio: float | None = None,
        kinetic_energy: float | None = None,
        time: float | None = None,
        max_steps: int,
        check_every: int = 100,
    ) -> tuple[str, int]: ...
    def set_wall_velocity(self, index: int, velocity: tuple[float, float]) -> None: ...
    def set_wall_servo(
        self,
        index: int,
        *,
        max_speed: float,
        stress: float | None = None,
        force: float | None = None,
        length: float | None = None,
        between: tuple[int, int] | None = None,
        alpha: float = 0.5,
        integral_steps: float = 0.0,
    ) -> None: ...
    def clear_wall_servo(self, index: int) -> None: ...
    def wall_servos(self) -> list[dict[str, Any]]: ...
    def save(self, path: str, *, force: bool = False) -> None: ...
    @staticmethod
    def load(path: str) -> Simulation: ...
    def walls(self) -> dict[str, NDArray[np.float64]]: ...
    def __len__(self) -> int: ...
    @property
    def step_count(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def positions(self) -> NDArray[np.float64]: ...
    @property
    def velocities(self) -> NDArray[np.float64]: ...
    @property
    def forces(self) -> NDArray[np.float64]: ...
    @property
    def radii(self) -> NDArray[np.float64]: ...
    @property
    def spins(self) -> NDArray[np.float64]: ...
    @property
    def periodic(self) -> tuple[tuple[float, float] | None, tuple[float, float] | None]: ...
    def stats(self) -> dict[str, float]: ...
    def energy(self) -> dict[str, float] | None: ...
    def wall_forces(self) -> NDArray[np.float64]: ...
    def contacts(self) -> dict[str, NDArray[Any]]: ...

def heterogeneity(
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    *,
    n_neighbors: int = 6,
    margin_diameters: float = 2.0,
    box_: tuple[tuple[float, float], tuple[float, float]] | None = None,
    periodic: _Periodic | None = None,
) -> dict[str, Any]: ...
def particle_strain(
    reference: NDArray[np.float64],
    current: NDArray[np.float64],
    *,
    n_neighbors: int = 6,
    degeneracy_tolerance: float = 1e-10,
    periodic: _Periodic | None = None,
    current_periodic: _Periodic | None = None,
) -> dict[str, Any]: ...
def find_peaks(
    strain: NDArray[np.float64],
    q: NDArray[np.float64],
    *,
    volumetric: NDArray[np.float64] | None = None,
    sliding: NDArray[np.float64] | None = None,
    smoothing_window: int = 1,
    prominence_fraction: float = 0.02,
    min_prominence: float | None = None,
    min_rows_before: int = 10,
    marker_window: int = 5,
) -> dict[str, Any]: ...
def replicate_spread(
    curves: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
) -> dict[str, Any]: ...
def replicate_peak_stats(peaks: NDArray[np.float64]) -> dict[str, Any]: ...
def linear_fit(x: NDArray[np.float64], y: NDArray[np.float64]) -> dict[str, Any]: ...
def love_weber_stress(
    positions: NDArray[np.float64],
    pairs: NDArray[np.int64],
    points: NDArray[np.float64],
    forces: NDArray[np.float64],
    wall_particles: NDArray[np.int64],
    wall_points: NDArray[np.float64],
    wall_forces: NDArray[np.float64],
    *,
    rect: tuple[tuple[float, float], tuple[float, float]] | None = None,
    area: float | None = None,
    thickness: float = 1.0,
    periodic: _Periodic | None = None,
    radii: NDArray[np.float64] | None = None,
    weighting: str = "centre",
) -> dict[str, Any]: ...
def force_chains(
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    pairs: NDArray[np.int64],
    points: NDArray[np.float64],
    forces: NDArray[np.float64],
    wall_particles: NDArray[np.int64],
    wall_points: NDArray[np.float64],
    wall_forces: NDArray[np.float64],
    *,
    max_angle_deg: float = 45.0,
    min_particles: int = 3,
    thickness: float = 1.0,
    periodic: _Periodic | None = None,
) -> dict[str, Any]: ...
def couple_stress_size_study(
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    pairs: NDArray[np.int64],
    points: NDArray[np.float64],
    forces: NDArray[np.float64],
    wall_particles: NDArray[np.int64],
    wall_points: NDArray[np.float64],
    wall_forces: NDArray[np.float64],
    box_: tuple[tuple[float, float], tuple[float, float]] | None = None,
    *,
    n_radii: int = 50,
    n_centres: int = 100,
    threshold: float = 0.05,
    seed: int = 0,
    thickness: float = 1.0,
    periodic: _Periodic | None = None,
    centres: NDArray[np.float64] | None = None,
) -> dict[str, Any]: ...
def packing_structure(
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    pairs: NDArray[np.int64],
    points: NDArray[np.float64],
    forces: NDArray[np.float64],
    wall_particles: NDArray[np.int64],
    wall_points: NDArray[np.float64],
    wall_forces: NDArray[np.float64],
    box_: tuple[tuple[float, float], tuple[float, float]] | None = None,
    *,
    n_neighbors: int = 6,
    margin_diameters: float = 2.0,
    periodic: _Periodic | None = None,
) -> dict[str, Any]: ...
def fabric(
    positions: NDArray[np.float64],
    pairs: NDArray[np.int64],
    points: NDArray[np.float64],
    forces: NDArray[np.float64],
    wall_particles: NDArray[np.int64],
    wall_points: NDArray[np.float64],
    wall_forces: NDArray[np.float64],
    *,
    force_weighted: bool = False,
    periodic: _Periodic | None = None,
) -> dict[str, Any]: ...
def read_run(path: str) -> dict[str, Any]: ...
def read_snapshot(path: str, name: str) -> dict[str, Any]: ...
def read_lammps_dump(path: str) -> list[dict[str, Any]]: ...
def write_lammps_data(
    path: str,
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    box_: tuple[tuple[float, float], tuple[float, float]],
    density: NDArray[np.float64],
    *,
    velocities: NDArray[np.float64] | None = None,
    spins: NDArray[np.float64] | None = None,
    title: str = "granhet packing",
) -> None: ...
def generate_specimen(
    *,
    scene: str | None = None,
    seed: int | None = None,
    accuracy: str | None = None,
    overrides: list[str] | None = None,
    until: str = "generated",
) -> dict[str, Any]: ...
def resolve_scene(
    *,
    scene: str | None = None,
    seed: int | None = None,
    rate: float | None = None,
    accuracy: str | None = None,
    overrides: list[str] | None = None,
) -> str: ...
def resume_biaxial(
    path: str,
    *,
    progress: Callable[[int, str, float, float], object] | None = None,
    every: int = 1000,
) -> dict[str, Any]: ...
def run_biaxial(
    output: str,
    *,
    scene: str | None = None,
    seed: int | None = None,
    rate: float | None = None,
    accuracy: str | None = None,
    overrides: list[str] | None = None,
    force: bool = False,
    progress: Callable[[int, str, float, float], object] | None = None,
    every: int = 1000,
    specimen: tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        tuple[tuple[float, float], tuple[float, float]] | None,
    ]
    | None = None,
) -> dict[str, Any]: ...
def shear_band(
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    max_shear: NDArray[np.float64],
    *,
    k_std: float | None = None,
    threshold: float | None = None,
) -> dict[str, Any]: ...
def band_evolution(
    positions: list[NDArray[np.float64]],
    radii: list[NDArray[np.float64]],
    max_shear: list[NDArray[np.float64]],
    *,
    k_std: float | None = None,
    threshold: float | None = None,
) -> list[dict[str, Any]]: ...
def consistency(
    positions: NDArray[np.float64],
    heterogeneity: NDArray[np.float64],
    strain: NDArray[np.float64],
    box_: tuple[tuple[float, float], tuple[float, float]],
    *,
    nx: int = 10,
    ny: int = 15,
    min_count: int = 3,
) -> dict[str, Any]: ...
def _panic_for_tests(message: str) -> None: ...
def analysis_defaults() -> dict[str, dict[str, Any]]: ...
def validate_analysis_params(analysis: str, **params: Any) -> None: ...
def simulation_defaults() -> dict[str, Any]: ...
