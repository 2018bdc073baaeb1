//! `Simulation`: a dem-core simulation behind a Python class. Arrays come in as
//! read-only float64 views and go out as new NumPy arrays that own Rust buffers (no
//! second copy). Long runs release the GIL and check for Ctrl-C between batches.

use dem_core::{
    ContactConvention, ContactModel, Damping, Material, Periodic, Physics, RollingResistance,
    Scene, TimeStep, Wall,
};
use ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::biaxial::io_to_py;
use crate::convert::{PyPeriodic, rows2, to_array2};
use crate::errors::{SimulationError, check_interrupt, guarded, interrupts, to_py};
use dem_core::control::{Load, Span, WallControl, WallServo, run_controlled};

/// A wall as Python passes it: a point and the inward normal.
type PyWall = ((f64, f64), (f64, f64));

/// Steps run between two checks for Ctrl-C.
const SIGNAL_BATCH: u64 = 500;

/// A 2D disk DEM simulation (see `pygranhet.Simulation` for the documented API).
#[pyclass(module = "pygranhet._native")]
pub struct Simulation {
    inner: dem_core::Simulation,
    /// The servo-controlled walls, applied before each step in this order.
    controls: Vec<WallControl>,
    /// Set when a step panicked (a bug): the state may be half updated, so the
    /// simulation refuses to step on.
    panicked: Option<String>,
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (
        positions, radii, *, velocities=None, kn=5e9, ks=5e8, friction=0.3,
        wall_friction=0.0, density=2650.0, thickness=1.0, local_damping=0.7,
        viscous_damping=0.0, dt=None, dt_factor=0.2, gravity=(0.0, 0.0),
        periodic_x=None, periodic_y=None, walls=None, rotation=true,
        track_energy=false, seed=1, contact_convention="granhet", contact_model="hertz",
        normal_damping_ratio=0.0, shear_damping_ratio=0.0, rolling=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        positions: PyReadonlyArray2<'_, f64>,
        radii: PyReadonlyArray1<'_, f64>,
        velocities: Option<PyReadonlyArray2<'_, f64>>,
        kn: f64,
        ks: f64,
        friction: f64,
        wall_friction: f64,
        density: f64,
        thickness: f64,
        local_damping: f64,
        viscous_damping: f64,
        dt: Option<f64>,
        dt_factor: f64,
        gravity: (f64, f64),
        periodic_x: Option<(f64, f64)>,
        periodic_y: Option<(f64, f64)>,
        walls: Option<Vec<PyWall>>,
        rotation: bool,
        track_energy: bool,
        seed: u64,
        contact_convention: &str,
        contact_model: &str,
        normal_damping_ratio: f64,
        shear_damping_ratio: f64,
        rolling: Option<(f64, f64, f64)>,
    ) -> PyResult<Self> {
        let model = match contact_model {
            "hertz" => ContactModel::Hertz,
            "linear" => ContactModel::Linear,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "`contact_model` must be \"hertz\" or \"linear\", got {other:?}"
                )));
            }
        };
        let contact_convention = match contact_convention {
            "granhet" => ContactConvention::Granhet,
            "lammps" => ContactConvention::Lammps,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "`contact_convention` must be \"granhet\" or \"lammps\", got {other:?}"
                )));
            }
        };
        let mut scene = Scene::new(rows2("positions", &positions)?, radii.as_array().to_vec());
        if let Some(v) = velocities {
            scene.velocities = rows2("velocities", &v)?;
        }
        scene.material = Material {
            kn,
            ks,
            friction,
            wall_friction,
            density,
            thickness,
            contact_convention,
            model,
            rolling: rolling.map(|(stiffness, damping, friction)| RollingResistance {
                stiffness,
                damping,
                friction,
            }),
        };
        scene.damping = Damping {
            local: local_damping,
            viscous_normal: viscous_damping,
            normal_ratio: normal_damping_ratio,
            shear_ratio: shear_damping_ratio,
        };
        scene.time_step = match dt {
            Some(dt) => TimeStep::Fixed(dt),
            None => TimeStep::auto(dt_factor),
        };
        scene.gravity = [gravity.0, gravity.1];
        scene.periodic = Periodic {
            x: periodic_x.map(|(a, b)| [a, b]),
            y: periodic_y.map(|(a, b)| [a, b]),
        };
        scene.walls = walls
            .unwrap_or_default()
            .into_iter()
            .map(|(p, n)| Wall::new([p.0, p.1], [n.0, n.1]))
            .collect();
        let mut physics = Physics::required_by(&scene);
        physics.rotation = rotation;
        physics.track_energy = track_energy;
        scene.physics = Some(physics);
        scene.seed = seed;
        let inner = dem_core::Simulation::new(scene).map_err(to_py)?;
        Ok(Simulation {
            inner,
            controls: Vec::new(),
            panicked: None,
        })
    }

    /// Runs `steps` steps with the GIL released; Ctrl-C stops at the next batch
    /// boundary with the state of the steps done so far kept, in the main thread or
    /// in any other.
    fn run(&mut self, py: Python<'_>, steps: u64) -> PyResult<()> {
        if let Some(p) = &self.panicked {
            return Err(SimulationError::new_err(format!(
                "this Simulation stopped on an internal error ({p}); its state may be half updated: build a new one"
            )));
        }
        let since = interrupts();
        let mut left = steps;
        while left > 0 {
            let batch = left.min(SIGNAL_BATCH);
            let (sim, controls) = (&mut self.inner, &mut self.controls);
            match guarded(|| py.detach(|| run_controlled(sim, controls, batch))) {
                Ok(r) => r.map_err(to_py)?,
                Err(e) => {
                    self.panicked = Some(e.to_string());
                    return Err(e);
                }
            }
            left -= batch;
            check_interrupt(py, since)?;
        }
        Ok(())
    }

    /// Runs until the first of the given conditions holds, checked every
    /// `check_every` steps: the unbalanced-force ratio at most `unbalanced_ratio` (with
    /// at least one contact: a packing without contacts is not in equilibrium), the
    /// kinetic energy at most `kinetic_energy` J, the simulated time at least `time` s;
    /// `max_steps` caps the steps of this call. Returns `(reason, steps)`: which
    /// condition held (`"unbalanced_ratio"`, `"kinetic_energy"`, `"time"` or
    /// `"max_steps"`) and the steps taken. Ctrl-C stops it as it stops `run`.
    #[pyo3(signature = (*, unbalanced_ratio=None, kinetic_energy=None, time=None, max_steps, check_every=100))]
    fn run_until(
        &mut self,
        py: Python<'_>,
        unbalanced_ratio: Option<f64>,
        kinetic_energy: Option<f64>,
        time: Option<f64>,
        max_steps: u64,
        check_every: u64,
    ) -> PyResult<(&'static str, u64)> {
        if let Some(p) = &self.panicked {
            return Err(SimulationError::new_err(format!(
                "this Simulation stopped on an internal error ({p}); its state may be half updated: build a new one"
            )));
        }
        let n = self.inner.len();
        let held = |sim: &dem_core::Simulation| -> Option<&'static str> {
            // The figures of a step exist once a step was taken.
            let stepped = sim.step_count() > 0;
            let st = sim.stats();
            if let Some(r) = unbalanced_ratio
                && stepped
                && st.contacts + st.wall_contacts > 0
                && st.unbalanced_force_ratio(n) <= r
            {
                return Some("unbalanced_ratio");
            }
            if let Some(k) = kinetic_energy
                && stepped
                && st.kinetic_energy <= k
            {
                return Some("kinetic_energy");
            }
            if let Some(t) = time
                && sim.time() >= t
            {
                return Some("time");
            }
            None
        };
        let since = interrupts();
        let start = self.inner.step_count();
        let every = check_every.max(1);
        loop {
            let done = self.inner.step_count() - start;
            if let Some(reason) = held(&self.inner) {
                return Ok((reason, done));
            }
            if done >= max_steps {
                return Ok(("max_steps", done));
            }
            // Batches of checks without the GIL, then a look for Ctrl-C.
            let batch_end = (done + SIGNAL_BATCH.max(every)).min(max_steps);
            let (sim, controls) = (&mut self.inner, &mut self.controls);
            let r = guarded(|| {
                py.detach(|| -> dem_core::Result<()> {
                    loop {
                        let done = sim.step_count() - start;
                        if done >= batch_end {
                            return Ok(());
                        }
                        run_controlled(sim, controls, every.min(batch_end - done))?;
                        if held(sim).is_some() {
                            return Ok(());
                        }
                    }
                })
            });
            match r {
                Ok(r) => r.map_err(to_py)?,
                Err(e) => {
                    self.panicked = Some(e.to_string());
                    return Err(e);
                }
            }
            check_interrupt(py, since)?;
        }
    }

    /// Sets the velocity `(vx, vy)` (m/s) of wall `index` (in the order the walls
    /// were given); the wall moves with it from the next step.
    fn set_wall_velocity(&mut self, index: usize, velocity: (f64, f64)) -> PyResult<()> {
        if self.controls.iter().any(|c| c.wall == index) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "wall {index} is servo-controlled: its servo sets its velocity before every step; clear_wall_servo({index}) first"
            )));
        }
        self.inner
            .set_wall_velocity(index, [velocity.0, velocity.1])
            .map_err(to_py)
    }

    /// Puts wall `index` under a stress servo (replacing its servo if it has one):
    /// before each step its velocity along its normal is set from the force the
    /// particles exert on it, `v = alpha (F - F_target) / (k dt)` outward (`k` the sum
    /// of its contact stiffnesses), capped at `max_speed`, plus an integral term over
    /// `integral_steps` steps (0: none). The target is `force` (N), or `stress` (Pa)
    /// over the loaded length `length` (m), or over the current distance between the
    /// facing walls `between = (a, b)`, times the thickness; compression positive.
    #[pyo3(signature = (index, *, max_speed, stress=None, force=None, length=None, between=None, alpha=0.5, integral_steps=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn set_wall_servo(
        &mut self,
        index: usize,
        max_speed: f64,
        stress: Option<f64>,
        force: Option<f64>,
        length: Option<f64>,
        between: Option<(usize, usize)>,
        alpha: f64,
        integral_steps: f64,
    ) -> PyResult<()> {
        let value_error = |m: &str| Err(pyo3::exceptions::PyValueError::new_err(m.to_string()));
        let load = match (stress, force, length, between) {
            (Some(_), Some(_), _, _) | (None, None, _, _) => {
                return value_error("give exactly one of `stress` (Pa) and `force` (N)");
            }
            (None, Some(f), None, None) => Load::Force(f),
            (None, Some(_), _, _) => {
                return value_error(
                    "`length` and `between` turn a `stress` into a force; a `force` target needs neither",
                );
            }
            (Some(st), None, Some(l), None) => Load::Stress {
                stress: st,
                span: Span::Fixed(l),
            },
            (Some(st), None, None, Some((a, b))) => Load::Stress {
                stress: st,
                span: Span::Between(a, b),
            },
            (Some(_), None, _, _) => {
                return value_error(
                    "a `stress` target needs exactly one of `length` (m) and `between` (two facing walls)",
                );
            }
        };
        let c = WallControl {
            wall: index,
            load,
            servo: WallServo {
                alpha,
                max_speed,
                integral_steps,
            },
            integral: 0.0,
        };
        c.check(&self.inner).map_err(to_py)?;
        match self.controls.iter_mut().find(|c| c.wall == index) {
            Some(old) => *old = c,
            None => self.controls.push(c),
        }
        Ok(())
    }

    /// Ends the servo of wall `index` (it keeps its last velocity); no servo is an
    /// error naming the servo-controlled walls.
    fn clear_wall_servo(&mut self, index: usize) -> PyResult<()> {
        let before = self.controls.len();
        self.controls.retain(|c| c.wall != index);
        if self.controls.len() == before {
            let have: Vec<usize> = self.controls.iter().map(|c| c.wall).collect();
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "wall {index} has no servo (servo-controlled walls: {have:?})"
            )));
        }
        Ok(())
    }

    /// The servo-controlled walls, each a dict: `wall`, `stress` or `force` (the
    /// target), `length` or `between`, `alpha`, `max_speed`, `integral_steps`, and now:
    /// `target_force` and `measured_force` (N, compression positive).
    fn wall_servos<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.controls
            .iter()
            .map(|c| {
                let d = PyDict::new(py);
                d.set_item("wall", c.wall)?;
                match c.load {
                    Load::Force(f) => d.set_item("force", f)?,
                    Load::Stress { stress, span } => {
                        d.set_item("stress", stress)?;
                        match span {
                            Span::Fixed(l) => d.set_item("length", l)?,
                            Span::Between(a, b) => d.set_item("between", (a, b))?,
                        }
                    }
                }
                d.set_item("alpha", c.servo.alpha)?;
                d.set_item("max_speed", c.servo.max_speed)?;
                d.set_item("integral_steps", c.servo.integral_steps)?;
                d.set_item("target_force", c.target_force(&self.inner))?;
                d.set_item("measured_force", c.measured_force(&self.inner))?;
                Ok(d)
            })
            .collect()
    }

    /// Writes the full state (particles, walls, contacts with their tangential
    /// history, clocks, servos) to `path`; an existing file is kept unless `force`.
    /// [`Simulation::load`] continues it bit for bit.
    #[pyo3(signature = (path, *, force=false))]
    fn save(&self, py: Python<'_>, path: &str, force: bool) -> PyResult<()> {
        let (sim, controls) = (&self.inner, &self.controls);
        py.detach(|| {
            dem_core::io::save_simulation(std::path::Path::new(path), sim, controls, force)
        })
        .map_err(io_to_py)
    }

    /// The simulation saved in `path` by `save`, with its servos; or the last state
    /// of a run's file (a biaxial run: its four walls, without servos).
    #[staticmethod]
    fn load(py: Python<'_>, path: &str) -> PyResult<Self> {
        let (inner, controls) = py
            .detach(|| dem_core::io::load_simulation(std::path::Path::new(path)))
            .map_err(io_to_py)?;
        Ok(Simulation {
            inner,
            controls,
            panicked: None,
        })
    }

    /// The walls: `point` and `normal` (into the domain) of each, its `velocity`
    /// (m/s) and the `force` the particles exert on it (N), each an (n_walls, 2) array.
    fn walls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let w = self.inner.walls();
        let d = PyDict::new(py);
        d.set_item("point", to_array2(py, w.iter().map(|w| w.point).collect()))?;
        d.set_item(
            "normal",
            to_array2(py, w.iter().map(|w| w.normal).collect()),
        )?;
        d.set_item(
            "velocity",
            to_array2(py, w.iter().map(|w| w.velocity).collect()),
        )?;
        d.set_item("force", to_array2(py, w.iter().map(|w| w.force).collect()))?;
        Ok(d)
    }

    /// Number of particles.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn step_count(&self) -> u64 {
        self.inner.step_count()
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, self.inner.positions())
    }

    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, self.inner.velocities())
    }

    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, self.inner.forces())
    }

    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.radii().into_pyarray(py)
    }

    #[getter]
    fn spins<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.spins().into_pyarray(py)
    }

    /// The periodic sides `(x interval or None, y interval or None)`, m.
    #[getter]
    fn periodic(&self) -> PyPeriodic {
        let p = self.inner.periodic();
        (p.x.map(|[a, b]| (a, b)), p.y.map(|[a, b]| (a, b)))
    }

    /// Figures of the last step.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let d = PyDict::new(py);
        d.set_item("contacts", s.contacts)?;
        d.set_item("wall_contacts", s.wall_contacts)?;
        d.set_item("sliding", s.sliding)?;
        d.set_item("sum_normal_force", s.sum_normal_force)?;
        d.set_item("max_overlap_ratio", s.max_overlap_ratio)?;
        d.set_item("kinetic_energy", s.kinetic_energy)?;
        let ratio = s.unbalanced_force_ratio(self.inner.len());
        // The time series' column name; the older key stays for existing scripts.
        d.set_item("unbalanced_ratio", ratio)?;
        d.set_item("unbalanced_force_ratio", ratio)?;
        Ok(d)
    }

    /// The energy balance, or None when the scene does not track energy.
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(e) = self.inner.energy() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("kinetic_translation", e.kinetic_translation)?;
        d.set_item("kinetic_rotation", e.kinetic_rotation)?;
        d.set_item("elastic_normal", e.elastic_normal)?;
        d.set_item("elastic_tangential", e.elastic_tangential)?;
        d.set_item("dissipated_friction", e.dissipated_friction)?;
        d.set_item("dissipated_local_damping", e.dissipated_local_damping)?;
        d.set_item("dissipated_viscous", e.dissipated_viscous)?;
        d.set_item("external_work", e.external_work)?;
        d.set_item("tangential_coupling", e.tangential_coupling)?;
        d.set_item("elastic_rolling", e.elastic_rolling)?;
        d.set_item("dissipated_rolling", e.dissipated_rolling)?;
        d.set_item("total", e.total())?;
        Ok(Some(d))
    }

    /// Forces the particles exert on each wall, N, shape (n_walls, 2).
    fn wall_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, self.inner.walls().iter().map(|w| w.force).collect())
    }

    /// Every touching contact, as arrays: disk–disk `pairs` (ids, force on the first),
    /// `points` (near the first particle), `forces`, `normal_force`, `overlap`, `images`
    /// (the periodic shift, in box lengths, of the second particle's image that the first
    /// touches); disk–wall `wall_particles`, `wall_index`, `wall_points`, `wall_forces`
    /// (force on the particle).
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (mut pairs, mut points, mut forces, mut fnm, mut overlap) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut images: Vec<i64> = Vec::new();
        let (mut wp, mut wi, mut wpts, mut wf) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for c in self.inner.contacts() {
            match c.j {
                dem_core::Partner::Particle(j) => {
                    pairs.push([c.i as i64, j as i64]);
                    points.push(c.point);
                    forces.push(c.force);
                    fnm.push(c.normal_force);
                    overlap.push(c.overlap);
                    images.extend([i64::from(c.image[0]), i64::from(c.image[1])]);
                }
                dem_core::Partner::Wall(w) => {
                    wp.push(c.i as i64);
                    wi.push(w as i64);
                    wpts.push(c.point);
                    wf.push(c.force);
                }
            }
        }
        let n = pairs.len();
        let flat: Vec<i64> = pairs.into_iter().flatten().collect();
        let d = PyDict::new(py);
        d.set_item(
            "pairs",
            Array2::from_shape_vec((n, 2), flat)
                .expect("n x 2 elements")
                .into_pyarray(py),
        )?;
        d.set_item("points", to_array2(py, points))?;
        d.set_item("forces", to_array2(py, forces))?;
        d.set_item("normal_force", fnm.into_pyarray(py))?;
        d.set_item("overlap", overlap.into_pyarray(py))?;
        d.set_item(
            "images",
            Array2::from_shape_vec((n, 2), images)
                .expect("n x 2 elements")
                .into_pyarray(py),
        )?;
        d.set_item("wall_particles", wp.into_pyarray(py))?;
        d.set_item("wall_index", wi.into_pyarray(py))?;
        d.set_item("wall_points", to_array2(py, wpts))?;
        d.set_item("wall_forces", to_array2(py, wf))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("{:?}", self.inner)
    }
}

/// The defaults of a `Simulation` from the engine's own (`Material`, `Damping`,
/// `TimeStep` and `Scene` defaults: the one place they are declared), by argument
/// name; `pygranhet.Simulation` takes its signature's defaults from here.
#[pyfunction]
pub fn simulation_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let m = Material::default();
    let dmp = Damping::default();
    let scene = Scene::default();
    let d = PyDict::new(py);
    d.set_item("kn", m.kn)?;
    d.set_item("ks", m.ks)?;
    d.set_item("friction", m.friction)?;
    d.set_item("wall_friction", m.wall_friction)?;
    d.set_item("density", m.density)?;
    d.set_item("thickness", m.thickness)?;
    d.set_item("local_damping", dmp.local)?;
    d.set_item("viscous_damping", dmp.viscous_normal)?;
    d.set_item("normal_damping_ratio", dmp.normal_ratio)?;
    d.set_item("shear_damping_ratio", dmp.shear_ratio)?;
    // The engine's default step is automatic: its factor is `dt_factor`.
    if let TimeStep::Auto { factor, .. } = scene.time_step {
        d.set_item("dt_factor", factor)?;
    }
    d.set_item("gravity", (scene.gravity[0], scene.gravity[1]))?;
    d.set_item("seed", scene.seed)?;
    Ok(d)
}
