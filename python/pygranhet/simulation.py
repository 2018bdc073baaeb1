"""The DEM simulation: a thin, validating wrapper over the native engine."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import Periodic, as_interval, as_pair, as_points

Wall = tuple[tuple[float, float], tuple[float, float]]

# The engine names its parameters by their scene keys; the Python arguments by theirs.
_ARGUMENTS = {
    "material.kn": "kn",
    "material.ks": "ks",
    "material.friction": "friction",
    "material.wall_friction": "wall_friction",
    "material.density": "density",
    "material.thickness": "thickness",
    "damping.local": "local_damping",
    "damping.viscous_normal": "viscous_damping",
    "damping.normal_ratio": "normal_damping_ratio",
    "damping.shear_ratio": "shear_damping_ratio",
    "material.rolling.stiffness": "rolling['stiffness']",
    "material.rolling.damping": "rolling['damping']",
    "material.rolling.friction": "rolling['friction']",
    "material.rolling": "rolling",
    "material.contact_convention": "contact_convention",
    "time_step.dt": "dt",
    "time_step.factor": "dt_factor",
}


#: The defaults of a :class:`Simulation` by argument name, from the engine's own
#: (``Material``, ``Damping``, ``TimeStep`` and ``Scene`` defaults): the one place
#: they are declared.
DEFAULTS: dict[str, Any] = _native.simulation_defaults()


def _python_terms(message: str) -> str:
    for key, arg in _ARGUMENTS.items():
        message = message.replace(f"`{key}`", f"`{arg}`")
    return message


_ROLLING_KEYS = ("stiffness", "friction", "damping")


def _rolling(rolling: object) -> tuple[float, float, float] | None:
    """``rolling`` as the engine's (stiffness, damping, friction), checked for keys."""
    if rolling is None:
        return None
    if not isinstance(rolling, Mapping):
        raise TypeError(
            "`rolling` must be a mapping with `stiffness` (N/m), `friction` and optionally "
            f"`damping` (N s/m), got {rolling!r}"
        )
    unknown = sorted(set(rolling) - set(_ROLLING_KEYS))
    missing = [k for k in ("stiffness", "friction") if k not in rolling]
    if unknown or missing:
        raise ValueError(
            f"`rolling` takes `stiffness`, `friction` and `damping`: unknown {unknown}, "
            f"missing {missing}"
        )
    return (
        float(rolling["stiffness"]),
        float(rolling.get("damping", 0.0)),
        float(rolling["friction"]),
    )


def _walls(walls: object) -> list[Wall] | None:
    if walls is None:
        return None
    if isinstance(walls, (str, bytes)) or not isinstance(walls, Sequence):
        raise TypeError(f"`walls` must be a sequence of ((x, y), (nx, ny)), got {walls!r}")
    out = []
    for i, w in enumerate(walls):
        if isinstance(w, (str, bytes)) or not isinstance(w, Sequence) or len(w) != 2:
            raise TypeError(
                f"`walls[{i}]` must be ((x, y), (nx, ny)): a point of the wall and its normal "
                f"into the domain, got {w!r}"
            )
        point, normal = as_pair(f"walls[{i}] point", w[0]), as_pair(f"walls[{i}] normal", w[1])
        if normal == (0.0, 0.0):
            raise ValueError(f"`walls[{i}]` has a zero normal")
        out.append((point, normal))
    return out


class Simulation:
    """A 2D disk DEM simulation under SPEC Eq. 2 (Hertzian contacts with tangential
    history, the LAMMPS ``gran/hertz/history`` form), or under the linear
    spring–dashpot, with rolling resistance where asked.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Disk centres, m.
    radii : array_like, shape (N,)
        Disk radii, m.
    velocities : array_like, shape (N, 2), optional
        Velocities at t = 0, m/s.
    kn, ks : float
        Coefficients of Eq. 2, Pa (defaults 5e9 and 5e8, the paper's); under
        ``contact_model="linear"`` the normal and tangential spring stiffnesses, N/m.
    friction, wall_friction : float
        Coulomb coefficients disk–disk (0.3) and disk–wall (0).
    density, thickness : float
        kg/m^3 (2650) and m (1).
    local_damping : float
        Cundall local damping coefficient in [0, 1) (0.7).
    viscous_damping : float
        Hertz's viscous normal damping gamma_n, 1/(m s) (0: off).
    dt : float, optional
        A fixed time step, s; by default the step is ``dt_factor * min sqrt(m/k)``.
    dt_factor : float
        Fraction of the critical estimate, in (0, 1] (0.2).
    gravity : (float, float)
        m/s^2.
    periodic_x, periodic_y : (float, float), optional
        Periodic intervals.
    walls : sequence of ((x, y), (nx, ny)), optional
        Rigid walls: a point and the normal pointing into the domain.
    rotation : bool
        Whether disks spin.
    track_energy : bool
        Keep the energy balance (see :meth:`energy`).
    seed : int
        Seed of every random choice.
    contact_convention : {"granhet", "lammps"}
        ``"granhet"`` (the default): the lever arm of a contact is the distance from
        the centre to the contact point, ``r - overlap / 2``. ``"lammps"``: the full
        radii, and no tangential increment at the first force evaluation, as LAMMPS's
        ``gran/hertz/history`` does; frictional runs then agree with LAMMPS to
        round-off (crates/dem-core/tests/lammps_golden.rs). Hertz without rolling only.
    contact_model : {"hertz", "linear"}
        ``"hertz"`` (the default, Eq. 2) or ``"linear"``: PFC's linear model (LAMMPS
        ``gran/hooke/history``), normal force ``kn * overlap``, tangential stiffness
        ``ks``, both N/m.
    normal_damping_ratio, shear_damping_ratio : float
        The linear model's dashpots as critical damping ratios (PFC's ``dp_nratio``,
        ``dp_sratio``): ``c = 2 beta sqrt(m* k)``; 0: off.
    rolling : mapping, optional
        Rolling resistance (LAMMPS ``rolling sds``): ``{"stiffness": N/m,
        "friction": mu_r, "damping": N s/m}`` (damping optional, 0). The rolling
        torque is at most ``mu_r R* |F_n|``; it acts at disk–disk contacts and at
        walls with friction, and needs ``friction > 0``.

    Examples
    --------
    >>> import numpy as np
    >>> import pygranhet
    >>> sim = pygranhet.Simulation([[0.0, 0.0], [0.0099, 0.0]], [0.005, 0.005],
    ...                            friction=0.0, local_damping=0.0)
    >>> sim.run(200)
    >>> bool(sim.positions[1, 0] - sim.positions[0, 0] > 0.01)
    True
    """

    def __init__(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        *,
        velocities: ArrayLike | None = None,
        kn: float = DEFAULTS["kn"],
        ks: float = DEFAULTS["ks"],
        friction: float = DEFAULTS["friction"],
        wall_friction: float = DEFAULTS["wall_friction"],
        density: float = DEFAULTS["density"],
        thickness: float = DEFAULTS["thickness"],
        local_damping: float = DEFAULTS["local_damping"],
        viscous_damping: float = DEFAULTS["viscous_damping"],
        dt: float | None = None,
        dt_factor: float = DEFAULTS["dt_factor"],
        gravity: tuple[float, float] = DEFAULTS["gravity"],
        periodic_x: tuple[float, float] | None = None,
        periodic_y: tuple[float, float] | None = None,
        walls: Sequence[Wall] | None = None,
        rotation: bool = True,
        track_energy: bool = False,
        seed: int = DEFAULTS["seed"],
        contact_convention: str = "granhet",
        contact_model: str = "hertz",
        normal_damping_ratio: float = DEFAULTS["normal_damping_ratio"],
        shear_damping_ratio: float = DEFAULTS["shear_damping_ratio"],
        rolling: Mapping[str, float] | None = None,
    ) -> None:
        pos = as_points("positions", positions)
        rad = np.ascontiguousarray(np.asarray(radii, dtype=np.float64))
        if rad.ndim != 1 or rad.shape[0] != pos.shape[0]:
            raise ValueError(
                f"`radii` must have shape ({pos.shape[0]},) to match `positions`, got {rad.shape}"
            )
        vel = None if velocities is None else as_points("velocities", velocities)
        if vel is not None and vel.shape != pos.shape:
            raise ValueError(f"`velocities` must have shape {pos.shape}, got {vel.shape}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise TypeError(f"`seed` must be a non-negative int, got {seed!r}")
        if contact_convention not in ("granhet", "lammps"):
            raise ValueError(
                f'`contact_convention` must be "granhet" or "lammps", got {contact_convention!r}'
            )
        if contact_model not in ("hertz", "linear"):
            raise ValueError(f'`contact_model` must be "hertz" or "linear", got {contact_model!r}')
        roll = _rolling(rolling)
        self._params = {
            "kn": kn,
            "ks": ks,
            "friction": friction,
            "local_damping": local_damping,
            "dt": dt,
            "seed": seed,
        }
        grav = as_pair("gravity", gravity)
        px, py = as_interval("periodic_x", periodic_x), as_interval("periodic_y", periodic_y)
        wall_list = _walls(walls)
        try:
            self._native = _native.Simulation(
                pos,
                rad,
                velocities=vel,
                kn=float(kn),
                ks=float(ks),
                friction=float(friction),
                wall_friction=float(wall_friction),
                density=float(density),
                thickness=float(thickness),
                local_damping=float(local_damping),
                viscous_damping=float(viscous_damping),
                dt=None if dt is None else float(dt),
                dt_factor=float(dt_factor),
                gravity=grav,
                periodic_x=px,
                periodic_y=py,
                walls=wall_list,
                rotation=bool(rotation),
                track_energy=bool(track_energy),
                seed=seed,
                contact_convention=contact_convention,
                contact_model=contact_model,
                normal_damping_ratio=float(normal_damping_ratio),
                shear_damping_ratio=float(shear_damping_ratio),
                rolling=roll,
            )
        except _native.SceneError as e:
            raise type(e)(_python_terms(str(e))) from None

    def run(self, steps: int) -> None:
        """Advance ``steps`` steps with the GIL released; Ctrl-C stops the run within
        500 steps, keeping the state reached."""
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"`steps` must be a non-negative int, got {steps!r}")
        self._native.run(steps)

    def run_until(
        self,
        *,
        unbalanced_ratio: float | None = None,
        kinetic_energy: float | None = None,
        time: float | None = None,
        max_steps: int,
        check_every: int = 100,
    ) -> tuple[str, int]:
        """Run until the first condition given holds, checked every ``check_every``
        steps, as PFC's ``solve ratio`` does: the unbalanced-force ratio
        (``stats()['unbalanced_ratio']``, with at least one contact) at most
        ``unbalanced_ratio``, the kinetic energy at most ``kinetic_energy`` (J), the
        simulated time at least ``time`` (s); never more than ``max_steps`` steps.
        Returns ``(reason, steps)``: the condition that held (``"unbalanced_ratio"``,
        ``"kinetic_energy"``, ``"time"``, or ``"max_steps"`` when none did) and the
        steps taken. Ctrl-C stops it as it stops :meth:`run`.

        >>> import pygranhet
        >>> sim = pygranhet.Simulation([[0.0, 0.0], [0.0099, 0.0]], [0.005, 0.005])
        >>> reason, steps = sim.run_until(time=1e-4, max_steps=100_000, check_every=1)
        >>> reason, bool(sim.time >= 1e-4 > sim.time - sim.dt)
        ('time', True)
        """
        if all(c is None for c in (unbalanced_ratio, kinetic_energy, time)):
            raise ValueError(
                "give at least one of `unbalanced_ratio`, `kinetic_energy`, `time` "
                "(`max_steps` alone is `run(max_steps)`)"
            )
        for name, v in (
            ("unbalanced_ratio", unbalanced_ratio),
            ("kinetic_energy", kinetic_energy),
            ("time", time),
        ):
            if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool)
                                      and math.isfinite(v) and v >= 0):  # fmt: skip
                raise ValueError(f"`{name}` must be a finite number >= 0, got {v!r}")
        for name, n in (("max_steps", max_steps), ("check_every", check_every)):
            if (
                isinstance(n, bool)
                or not isinstance(n, int)
                or n < (0 if name == "max_steps" else 1)
            ):
                raise ValueError(
                    f"`{name}` must be an int >= {0 if name == 'max_steps' else 1}, got {n!r}"
                )
        return self._native.run_until(
            unbalanced_ratio=None if unbalanced_ratio is None else float(unbalanced_ratio),
            kinetic_energy=None if kinetic_energy is None else float(kinetic_energy),
            time=None if time is None else float(time),
            max_steps=max_steps,
            check_every=check_every,
        )

    def set_wall_velocity(self, index: int, velocity: tuple[float, float]) -> None:
        """Move wall ``index`` (in the order of ``walls``) at ``velocity`` (vx, vy), m/s,
        from the next step (a servo-controlled wall refuses: its servo sets it)."""
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise ValueError(f"`index` must be a wall index >= 0, got {index!r}")
        self._native.set_wall_velocity(index, as_pair("velocity", velocity))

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
    ) -> None:
        """Put wall ``index`` under a stress servo, as the biaxial test's walls are
        (PFC's servo, YADE's ``TriaxialStressController``): before each step its
        velocity along its normal is set to ``alpha (F - F_target) / (k dt)`` outward,
        ``F`` the compression-positive normal force the particles exert on it and ``k``
        the sum of its contact stiffnesses, capped at ``max_speed`` (m/s), plus an
        integral term over ``integral_steps`` steps (0: none) that removes the standing
        error of a wall following a steady drift. ``alpha`` in (0, 1] is the fraction of
        the error one step removes.

        The target is ``force`` (N), or ``stress`` (Pa) over a loaded area of the
        wall's length times the thickness: ``length`` (m) fixed, or ``between=(a, b)``,
        the current distance between the facing walls ``a`` and ``b`` (for a platen,
        the lateral walls), which follows the specimen as they move. A servo replaces
        the wall's earlier one; :meth:`clear_wall_servo` ends it. The servos are saved
        with :meth:`save`.

        >>> import numpy as np, pygranhet
        >>> box = [((0, 0), (0, 1)), ((0, 0.02), (0, -1)), ((0, 0), (1, 0)), ((0.02, 0), (-1, 0))]
        >>> sim = pygranhet.Simulation([[0.01, 0.005], [0.01, 0.0149]], [0.005, 0.005],
        ...                            walls=box, friction=0.0)
        >>> sim.set_wall_servo(1, stress=1e5, between=(2, 3), max_speed=0.05)
        >>> sim.run(20_000)
        >>> s = sim.wall_servos()[0]
        >>> bool(abs(s["measured_force"] / s["target_force"] - 1) < 1e-3)
        True
        """
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise ValueError(f"`index` must be a wall index >= 0, got {index!r}")
        if between is not None:
            try:
                a, b = between
                if any(isinstance(x, bool) or not isinstance(x, int) or x < 0 for x in (a, b)):
                    raise TypeError
            except (TypeError, ValueError):
                raise TypeError(
                    f"`between` must be two wall indices (a, b), got {between!r}"
                ) from None
            between = (a, b)
        num = {"max_speed": max_speed, "alpha": alpha, "integral_steps": integral_steps}
        num.update({k: v for k, v in (("stress", stress), ("force", force), ("length", length))
                    if v is not None})  # fmt: skip
        for name, v in num.items():
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"`{name}` must be a finite number, got {v!r}")
        try:
            self._native.set_wall_servo(
                index,
                max_speed=float(max_speed),
                stress=None if stress is None else float(stress),
                force=None if force is None else float(force),
                length=None if length is None else float(length),
                between=between,
                alpha=float(alpha),
                integral_steps=float(integral_steps),
            )
        except _native.SceneError as e:
            # The engine names the servo's fields `servo.<argument>`.
            raise type(e)(str(e).replace("servo.", "")) from None

    def clear_wall_servo(self, index: int) -> None:
        """End the servo of wall ``index``; the wall keeps its last velocity."""
        self._native.clear_wall_servo(index)

    def wall_servos(self) -> list[dict[str, Any]]:
        """The servo-controlled walls, in the order they act: ``wall``; ``stress``
        (Pa) with ``length`` or ``between``, or ``force`` (N); ``alpha``,
        ``max_speed``, ``integral_steps``; and now ``target_force`` and
        ``measured_force`` (N, compression positive)."""
        return self._native.wall_servos()

    def save(self, path: str | os.PathLike[str], *, force: bool = False) -> None:
        """Write the full state to ``path`` (HDF5, format ``granhet-simulation``: the
        datasets of a run's checkpoint, with the contact lists and their tangential
        history, the clocks and the servos), crash-safe: a kill leaves the old file
        or the new one. :meth:`load` continues it bit for bit. An existing file is
        kept unless ``force``."""
        self._native.save(os.fspath(path), force=bool(force))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Simulation:
        """The simulation :meth:`save` wrote to ``path``, with its servos, to carry
        on bit for bit as if never stopped; or the last state of a run's file
        (``pygranhet.biaxial``'s: its four walls, no servos), to continue a specimen
        from Python. Raises :class:`pygranhet.FileError` for any other file and
        :class:`pygranhet.SimulationError` for a stored state the engine refuses."""
        self = cls.__new__(cls)
        self._native = _native.Simulation.load(os.fspath(path))
        self._params = {"loaded": os.fspath(path)}
        return self

    def walls(self) -> dict[str, NDArray[np.float64]]:
        """The walls as (n_walls, 2) arrays: ``point``, ``normal`` (into the domain),
        ``velocity`` (m/s), ``force`` the particles exert on each (N)."""
        return self._native.walls()

    def __len__(self) -> int:
        return len(self._native)

    @property
    def step_count(self) -> int:
        """Steps taken."""
        return self._native.step_count

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._native.time

    @property
    def dt(self) -> float:
        """Time step of the next step, s."""
        return self._native.dt

    @property
    def positions(self) -> NDArray[np.float64]:
        """Disk centres by particle id, shape (N, 2), m."""
        return self._native.positions

    @property
    def velocities(self) -> NDArray[np.float64]:
        """Half-step velocities by id, shape (N, 2), m/s."""
        return self._native.velocities

    @property
    def forces(self) -> NDArray[np.float64]:
        """Net contact and body forces of the last step, shape (N, 2), N.

        Zero before the first step. They are summed from the contact list on each
        access (the same values the step integrated), so read them once per step.
        """
        return self._native.forces

    @property
    def radii(self) -> NDArray[np.float64]:
        """Radii by id, m."""
        return self._native.radii

    @property
    def spins(self) -> NDArray[np.float64]:
        """Half-step spins by id, rad/s."""
        return self._native.spins

    @property
    def periodic(self) -> Periodic:
        """The periodic sides ``(periodic_x, periodic_y)``, each ``(lo, hi)`` in m or
        None: the ``periodic=`` box of the analyses in :mod:`pygranhet.analysis`."""
        return self._native.periodic

    def stats(self) -> dict[str, float]:
        """Figures of the last step: ``contacts``, ``wall_contacts``, ``sliding``,
        ``sum_normal_force``, ``max_overlap_ratio``, ``kinetic_energy`` and
        ``unbalanced_ratio`` (the name of the run files' column; also under its older
        key ``unbalanced_force_ratio``)."""
        return self._native.stats()

    def energy(self) -> dict[str, float] | None:
        """The energy balance (J), or None unless ``track_energy`` was set."""
        return self._native.energy()

    def contacts(self) -> dict[str, NDArray]:
        """Every touching contact as arrays, by particle id: ``pairs`` (M, 2) with the
        force on the first particle, ``points``, ``forces``, ``normal_force``,
        ``overlap``, ``images``; wall contacts ``wall_particles``, ``wall_index``,
        ``wall_points``, ``wall_forces`` (force on the particle). The mapping feeds the
        contact-based analyses of :mod:`pygranhet.analysis` directly (with
        ``periodic=self.periodic`` when the contacts cross periodic sides).

        ``forces`` are those the last step computed, before it moved the particles;
        a disk pair's ``normal_force`` is their component along the unit normal from
        the first particle to the second at the current positions, compression
        positive (it differs from the contact law's value at the earlier positions by
        the force's turn over one step, some 1e-7 relative).

        Across a periodic side, ``images[c]`` (M, 2 ints) is the shift in box lengths
        ``L`` of the image of ``pairs[c, 1]`` that ``pairs[c, 0]`` touches, and
        ``points[c]`` lies near the first particle (it may be just outside the box):
        the branch vectors are ``points - x_i``, ``points - images * L - x_j`` and
        ``x_j + images * L - x_i``."""
        return self._native.contacts()

    def wall_forces(self) -> NDArray[np.float64]:
        """Forces the particles exert on each wall, shape (n_walls, 2), N."""
        return self._native.wall_forces()

    def __repr__(self) -> str:
        p = ", ".join(f"{k}={v!r}" for k, v in self._params.items())
        return f"Simulation(n={len(self)}, {p})"
