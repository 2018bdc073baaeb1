//! The measurements of the speed–accuracy study (`docs/speed-accuracy.md`): each
//! numerical knob of a run against its error and its wall-clock cost. It prints one
//! JSON object per measurement on stdout; `benches/speed_accuracy.py` builds and runs
//! it, then writes the tables and plots. A benchmark, not a test: nothing here runs in
//! the test suite.
//!
//! ```sh
//! cargo run --release --example speed_accuracy -- [--repeats N] [--sections a,b,...]
//! ```
//!
//! Sections: `impact` (Hertz normal impact against the analytic solution), `energy`
//! (undamped periodic packings); on the quarter box (0.335 m x 0.5 m) `factor`, `skin`,
//! `threads`; on the paper-size specimen (0.67 m x 1.0 m, the size SPEC section 2 asks
//! the quasi-static criteria on) `noise` (rounding replicates), `rate`, `damping`,
//! `presets`. Every shearing record names its specimen and carries the wall-vs-interior
//! gap and its q(eps) curves. Every cost is the minimum wall clock of `N` runs (default
//! 3), whose results must agree bit for bit; the study's own sampling of the interior
//! stress is timed apart and left out of it.

#[path = "../crates/dem-core/tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::{R, dense_periodic, max_energy_error};
use dem_core::TimeStep;
use dem_core::protocol::{
    Accuracy, Biaxial, BiaxialConfig, COLUMNS, DampingFrame, Phase, ProtocolError, ProtocolState,
};
use hetero_analysis::{PeakParams, find_peaks};

/// Time-step factors of the sweep (fractions of the critical step).
const FACTORS: [f64; 10] = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5];
/// Inertial numbers of the loading-rate sweep (paper-size specimen): a decade in two
/// steps, so that a tenth of each rate from 3e-4 up is in the sweep.
const INERTIAL: [f64; 6] = [3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2];
/// Rates of the damping sweep: three times the `default` preset's and the `fast` one's
/// (the default's own rate is on the validation page, docs/validation.md).
const DAMPING_RATES: [f64; 2] = [3e-4, 1e-3];
/// Local damping coefficients of the damping sweep, in both frames (0 once).
const DAMPING: [f64; 3] = [0.1, 0.3, 0.7];
/// Viscous normal damping of the viscous-only row, 1/(m s) (its fraction of the
/// critical damping at the specimen's mean overlap is computed and recorded): 4e5, as
/// on the validation page, below the servo's loop-gain limit (5e6 is refused).
const VISCOUS: f64 = 4e5;
/// Rounding replicates (`test.replicate` = 1..=n) at each rate: the spread every
/// comparison of curves is read against. The default preset's rate comes first: its
/// spread sets the first-peak threshold of every record.
const REPLICATES: [(f64, u64); 4] = [(3e-4, 3), (1e-3, 3), (1e-4, 2), (3e-5, 1)];
/// Verlet skins of the skin sweep, in mean radii (the protocol's default is 0.2).
const SKINS: [f64; 6] = [0.02, 0.05, 0.1, 0.2, 0.4, 0.8];
/// The specimens: a quarter of the paper's (half its width and height) for the knobs
/// that do not depend on the height (time step, skin, threads), the paper's own for
/// those that do (rate, damping: the platen–interior gap grows with the height).
const QUARTER: (f64, f64) = (0.335, 0.5);
const PAPER: (f64, f64) = (0.67, 1.0);
const FINAL_STRAIN: f64 = 0.15;
/// Largest number of steps of a settling phase.
const MAX_PHASE_STEPS: u64 = 400_000;
/// q from the platens is sampled at the first step past every `FINE` of axial strain
/// (SPEC's row interval, 0.02 %), the interior Love–Weber deviator every `COARSE`.
const FINE: f64 = 2e-4;
const COARSE: f64 = 5e-4;
/// Shearing past this axial strain enters the medians (SPEC section 2: past 0.5 %).
const FROM_STRAIN: f64 = 5e-3;
/// The first-peak threshold is this multiple of the largest spread of the default
/// rate's replicates (the rule of benches/validation.py: above the spread).
const THRESHOLD_SPREAD: f64 = 1.0;

// ---------------------------------------------------------------------------------
// JSON lines

enum V {
    F(f64),
    I(u64),
    S(String),
    A(Vec<f64>),
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:e}")
    } else {
        "null".to_string()
    }
}

fn emit(section: &str, fields: Vec<(&str, V)>) {
    let mut s = format!("{{\"section\": \"{section}\"");
    for (k, v) in fields {
        let v = match v {
            V::F(x) => num(x),
            V::I(x) => x.to_string(),
            V::S(x) => format!("\"{x}\""),
            V::A(xs) => format!(
                "[{}]",
                xs.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ")
            ),
        };
        s.push_str(&format!(", \"{k}\": {v}"));
    }
    s.push('}');
    println!("{s}");
}

/// Runs `f` `n` times; the results must be identical (the engine is deterministic;
/// compared through their `Debug` text, to which NaN is equal). Returns the result
/// and every wall-clock time, s.
fn timed<T: std::fmt::Debug>(n: usize, mut f: impl FnMut() -> T) -> (T, Vec<f64>) {
    let mut first: Option<T> = None;
    let mut times = Vec::with_capacity(n);
    for _ in 0..n.max(1) {
        let t0 = Instant::now();
        let r = f();
        times.push(t0.elapsed().as_secs_f64());
        match &first {
            None => first = Some(r),
            Some(a) => assert_eq!(
                format!("{a:?}"),
                format!("{r:?}"),
                "a repeated run gave a different result"
            ),
        }
    }
    (first.unwrap_or_else(|| unreachable!()), times)
}

fn min(xs: &[f64]) -> f64 {
    xs.iter().copied().fold(f64::INFINITY, f64::min)
}

fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap_or_else(|e| panic!("cannot start {threads} threads: {e}"))
        .install(f)
}

// ---------------------------------------------------------------------------------
// Normal impact (the setup of crates/dem-core/tests/impact.rs, disk–disk)

fn impact(factor: f64) -> dem_core::validation::NormalImpact {
    dem_core::validation::normal_impact(false, factor, 0.0, R).expect("impact scene")
}

fn section_impact() {
    for f in FACTORS {
        let r = impact(f);
        emit(
            "impact",
            vec![
                ("factor", V::F(f)),
                (
                    "time_error",
                    V::F((r.contact_time - r.expected_time) / r.expected_time),
                ),
                (
                    "overlap_error",
                    V::F((r.delta_max - r.expected_delta) / r.expected_delta),
                ),
                ("restitution", V::F(r.restitution)),
                ("steps_in_contact", V::I(r.steps_in_contact as u64)),
                ("contact_time", V::F(r.expected_time)),
                ("delta_max", V::F(r.expected_delta)),
            ],
        );
    }
}

// ---------------------------------------------------------------------------------
// Energy of undamped packings (the setups of crates/dem-core/tests/energy.rs)

fn section_energy(repeats: usize) {
    // The same simulated time at every factor: 1e4 steps at the default 0.2.
    for (name, jitter) in [("persistent", 5e-5), ("agitated", 2e-4)] {
        for f in FACTORS {
            let steps = (10_000.0 * 0.2 / f).round() as u64;
            let (err, times) = timed(repeats, || {
                let mut scene = dense_periodic(20, 20, 0.0099, jitter, 0.05, 11);
                scene.time_step = TimeStep::auto(f);
                max_energy_error(scene, steps).to_bits()
            });
            emit(
                "energy",
                vec![
                    ("packing", V::S(name.to_string())),
                    ("factor", V::F(f)),
                    ("particles", V::I(400)),
                    ("steps", V::I(steps)),
                    ("energy_error", V::F(f64::from_bits(err))),
                    ("seconds", V::F(min(&times))),
                    ("times", V::A(times)),
                ],
            );
        }
    }
}

// ---------------------------------------------------------------------------------
// The biaxial specimens and their shearing

/// `--smoke`: every specimen a tenth of its size, sheared to 2 % (a check of the
/// program, not a measurement).
static SMOKE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn smoke() -> bool {
    SMOKE.load(std::sync::atomic::Ordering::Relaxed)
}

fn base_config(size: (f64, f64)) -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    let scale = if smoke() { 0.15 } else { 1.0 };
    cfg.specimen.width = size.0 * scale;
    cfg.specimen.height = size.1 * scale;
    cfg.test.final_strain = if smoke() { 0.02 } else { FINAL_STRAIN };
    cfg.test.max_phase_steps = MAX_PHASE_STEPS;
    cfg.output.snapshot_strains = Vec::new();
    cfg
}

/// A specimen made once: its state one step before the shearing starts (the last step
/// of the re-equilibration, whose check starts the shearing), so that every run resumed
/// from it goes through `start_shear` with its own test settings (damping, rate,
/// replicate perturbation).
struct Specimen {
    name: &'static str,
    cfg: BiaxialConfig,
    state: ProtocolState,
    particles: usize,
}

/// Generation, consolidation and re-equilibration with `cfg`; returns the state just
/// before the step that starts the shearing, the Biaxial at the start of the shearing
/// and the preparation steps.
fn prepare(cfg: BiaxialConfig) -> Result<(ProtocolState, Biaxial, u64), ProtocolError> {
    let every = cfg.test.check_interval.max(1);
    let mut b = Biaxial::new(cfg)?;
    let mut before = None;
    let mut n = 0u64;
    while b.phase() != Phase::Shear {
        // The protocol checks the consolidation every `check_interval` steps of the
        // re-equilibration: keep the state before each step that ends with a check.
        if b.phase() == Phase::Equilibrate && (n + 1).is_multiple_of(every) {
            before = Some(b.state());
        }
        let p = b.advance()?;
        if b.phase() == Phase::Equilibrate {
            n = if p.phase_changed { 0 } else { n + 1 };
        }
    }
    let steps = b.simulation().step_count();
    let before = before.expect("the shearing starts after a re-equilibration");
    Ok((before, b, steps))
}

fn column(name: &str) -> usize {
    COLUMNS
        .iter()
        .position(|c| *c == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn make_specimen(name: &'static str, size: (f64, f64)) -> Specimen {
    let cfg = base_config(size);
    let t0 = Instant::now();
    let (state, b, prepare_steps) = prepare(cfg.clone()).expect("the shared specimen");
    let seconds = t0.elapsed().as_secs_f64();
    // The state kept resumes to the very same start of shearing.
    let mut again = Biaxial::resume(cfg.clone(), state.clone()).expect("resume");
    while again.phase() != Phase::Shear {
        again.advance().expect("step");
    }
    assert_eq!(
        again.simulation().step_count(),
        prepare_steps,
        "the kept state does not lead to the same start of shearing"
    );
    let row = b.row().expect("row");
    let particles = b.simulation().len();
    // Fraction of the critical damping that VISCOUS gives a disk pair at the mean
    // overlap: c = sqrt(delta R*) m_eff gamma_n against 2 sqrt(k m_eff), k the Hertz
    // tangent stiffness 1.5 kn sqrt(R* delta) (the thickness cancels).
    let r = cfg.mean_radius();
    let delta = row[column("overlap_mean")] * 2.0 * r;
    let rs = 0.5 * r;
    let meff = 0.5 * cfg.material.solid.density * std::f64::consts::PI * r * r;
    let k = 1.5 * cfg.material.solid.kn * (rs * delta).sqrt();
    let viscous_ratio = (delta * rs).sqrt() * meff * VISCOUS / (2.0 * (k * meff).sqrt());
    emit(
        "specimen",
        vec![
            ("specimen", V::S(name.to_string())),
            ("width", V::F(cfg.specimen.width)),
            ("height", V::F(cfg.specimen.height)),
            ("particles", V::I(particles as u64)),
            ("prepare_steps", V::I(prepare_steps)),
            ("seconds", V::F(seconds)),
            ("dt", V::F(b.simulation().dt())),
            ("overlap_mean", V::F(row[column("overlap_mean")])),
            ("overlap_max", V::F(row[column("overlap_max")])),
            ("porosity", V::F(row[column("porosity")])),
            ("q_start", V::F(row[column("q")])),
            ("viscous", V::F(VISCOUS)),
            ("viscous_ratio", V::F(viscous_ratio)),
        ],
    );
    Specimen {
        name,
        cfg,
        state,
        particles,
    }
}

/// The knobs of one shearing run.
#[derive(Clone, Copy, PartialEq, Debug)]
struct Knobs {
    factor: f64,
    inertial: f64,
    /// Local damping while shearing (`test.shear_damping`) and its frame.
    damping: f64,
    frame: DampingFrame,
    /// Viscous normal damping while shearing (`test.shear_viscous_damping`).
    viscous: f64,
    /// Verlet skin in mean radii; `None` keeps the specimen's.
    skin: Option<f64>,
    threads: usize,
    /// `test.replicate`: 0 none, k > 0 the rounding-size perturbation k.
    replicate: u64,
}

impl Default for Knobs {
    fn default() -> Self {
        let d = BiaxialConfig::default();
        Knobs {
            factor: d.material.time_step_factor,
            inertial: d.test.inertial_number,
            damping: d.test.shear_damping,
            frame: d.test.shear_damping_frame,
            viscous: d.test.shear_viscous_damping,
            skin: None,
            threads: 2,
            replicate: 0,
        }
    }
}

fn frame_name(f: DampingFrame) -> &'static str {
    match f {
        DampingFrame::MeanFlow => "mean_flow",
        DampingFrame::Absolute => "absolute",
    }
}

/// What a shearing run gives: the curves (q from the platens every [`FINE`] of strain,
/// the interior deviator every [`COARSE`]) and its costs.
#[derive(Debug)]
struct Shear {
    strain: Vec<f64>,
    q: Vec<f64>,
    strain_interior: Vec<f64>,
    q_wall: Vec<f64>,
    q_interior: Vec<f64>,
    steps: u64,
    rebuilds: u64,
    pairs: usize,
}

/// Advances `b` (at the start of the shearing) to the final strain, sampling the
/// curves; returns them and the seconds spent sampling the interior.
fn run_shear(b: &mut Biaxial) -> Result<(Shear, f64), ProtocolError> {
    let (s0, r0) = (b.simulation().step_count(), b.simulation().rebuilds());
    let mut sh = Shear {
        strain: Vec::new(),
        q: Vec::new(),
        strain_interior: Vec::new(),
        q_wall: Vec::new(),
        q_interior: Vec::new(),
        steps: 0,
        rebuilds: 0,
        pairs: 0,
    };
    let mut sampling = 0.0;
    let (mut next_fine, mut next_coarse) = (0.0, 0.0);
    loop {
        let e = b.axial_strain();
        if e >= next_fine {
            sh.strain.push(e);
            sh.q.push(b.deviator());
            next_fine = ((e / FINE).floor() + 1.0) * FINE;
        }
        if e >= next_coarse {
            let t0 = Instant::now();
            let qi = b.interior_deviator()?;
            sh.strain_interior.push(e);
            sh.q_wall.push(b.deviator());
            sh.q_interior.push(qi);
            next_coarse = ((e / COARSE).floor() + 1.0) * COARSE;
            sampling += t0.elapsed().as_secs_f64();
        }
        if b.advance()?.done {
            break;
        }
        sh.pairs = sh.pairs.max(b.simulation().pair_count());
    }
    sh.strain.push(b.axial_strain());
    sh.q.push(b.deviator());
    sh.steps = b.simulation().step_count() - s0;
    sh.rebuilds = b.simulation().rebuilds() - r0;
    Ok((sh, sampling))
}

/// Shears the specimen from its state before shearing with the knobs changed.
fn shear(sp: &Specimen, k: Knobs) -> Result<(Shear, f64), ProtocolError> {
    let mut cfg = sp.cfg.clone();
    let old_factor = cfg.material.time_step_factor;
    cfg.material.time_step_factor = k.factor;
    cfg.test.inertial_number = k.inertial;
    cfg.test.shear_damping = k.damping;
    cfg.test.shear_damping_frame = k.frame;
    cfg.test.shear_viscous_damping = k.viscous;
    cfg.test.replicate = k.replicate;
    let mut st = sp.state.clone();
    if let TimeStep::Auto { factor, .. } = &mut st.sim.time_step {
        *factor = k.factor;
    }
    st.sim.dt *= k.factor / old_factor;
    if k.viscous > 0.0 {
        // The contact kernel with the viscous term; the state is otherwise the same
        // specimen (its forces do not depend on the kernel at rest).
        st.sim.physics.viscous_damping = true;
    }
    if let Some(s) = k.skin {
        let skin = s * cfg.mean_radius();
        st.sim.skin = skin;
        st.sim.neighbor.skin = Some(skin);
        st.sim.needs_rebuild = true;
    }
    with_threads(k.threads, || {
        let mut b = Biaxial::resume(cfg, st)?;
        while b.phase() != Phase::Shear {
            b.advance()?;
        }
        run_shear(&mut b)
    })
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.retain(|x| x.is_finite());
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

/// Median over the samples past [`FROM_STRAIN`] of `(q - q_interior) / q_interior`, and
/// the same at the 90th percentile of its magnitude.
fn gap(sh: &Shear) -> (f64, f64) {
    let g: Vec<f64> = sh
        .strain_interior
        .iter()
        .zip(sh.q_wall.iter().zip(&sh.q_interior))
        .filter(|(e, _)| **e > FROM_STRAIN)
        .map(|(_, (q, qi))| (q - qi) / qi)
        .collect();
    let mut a: Vec<f64> = g.iter().map(|x| x.abs()).collect();
    a.sort_by(f64::total_cmp);
    let p90 = if a.is_empty() {
        f64::NAN
    } else {
        a[((a.len() - 1) as f64 * 0.9).round() as usize]
    };
    (median(g), p90)
}

/// Mean of q over the axial strain (trapezoids), Pa.
fn mean_q(strain: &[f64], q: &[f64]) -> f64 {
    let mut area = 0.0;
    for k in 1..strain.len() {
        area += 0.5 * (q[k] + q[k - 1]) * (strain[k] - strain[k - 1]);
    }
    area / (strain[strain.len() - 1] - strain[0])
}

/// `y(x)` by linear interpolation of the non-decreasing `e` (clamped at the ends).
fn interp(e: &[f64], y: &[f64], x: f64) -> f64 {
    let j = e.partition_point(|&s| s < x);
    if j == 0 {
        return y[0];
    }
    if j >= e.len() {
        return y[e.len() - 1];
    }
    if e[j] == e[j - 1] {
        return y[j];
    }
    let t = (x - e[j - 1]) / (e[j] - e[j - 1]);
    y[j - 1] + t * (y[j] - y[j - 1])
}

/// The largest spread (max - min) of the curves' q on the comparison grid (every
/// [`COARSE`] from [`FROM_STRAIN`] to the final strain), Pa.
fn max_spread(curves: &[&Shear]) -> f64 {
    let last = curves
        .iter()
        .map(|s| s.strain[s.strain.len() - 1])
        .fold(FINAL_STRAIN, f64::min);
    let n = ((last - FROM_STRAIN) / COARSE).floor() as usize;
    (0..=n)
        .map(|i| {
            let x = FROM_STRAIN + i as f64 * COARSE;
            let v: Vec<f64> = curves.iter().map(|s| interp(&s.strain, &s.q, x)).collect();
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().copied().fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// The first and global peaks of the platen q (SPEC section 5's detector with its
/// defaults and `min_prominence`): (first stress, first strain, global stress, global
/// strain, threshold).
fn peaks(sh: &Shear, min_prominence: Option<f64>) -> [f64; 5] {
    let params = PeakParams {
        min_prominence,
        ..PeakParams::default()
    };
    match find_peaks(&sh.strain, &sh.q, &params) {
        Ok(p) => {
            let (fs, fe) = p
                .first
                .map_or((f64::NAN, f64::NAN), |f| (f.stress, f.strain));
            [fs, fe, p.global.stress, p.global.strain, p.threshold]
        }
        Err(_) => [f64::NAN; 5],
    }
}

/// The fields of a shearing run's record.
fn shear_fields(sh: &Shear, threshold: Option<f64>) -> Vec<(&'static str, V)> {
    let [fp, fe, gp, ge, thr] = peaks(sh, threshold);
    let (g, g90) = gap(sh);
    vec![
        ("first_peak", V::F(fp)),
        ("first_strain", V::F(fe)),
        ("global_peak", V::F(gp)),
        ("global_strain", V::F(ge)),
        ("peak_threshold", V::F(thr)),
        ("mean_q", V::F(mean_q(&sh.strain, &sh.q))),
        ("gap_median", V::F(g)),
        ("gap_p90", V::F(g90)),
        ("steps", V::I(sh.steps)),
        ("rebuilds", V::I(sh.rebuilds)),
        ("pairs", V::I(sh.pairs as u64)),
        ("curve_strain", V::A(sh.strain.clone())),
        ("curve_q", V::A(sh.q.clone())),
        ("curve_strain_interior", V::A(sh.strain_interior.clone())),
        ("curve_q_interior", V::A(sh.q_interior.clone())),
    ]
}

/// A shearing run done: its specimen, knobs, result and costs (s).
type Done = (&'static str, Knobs, Result<Shear, String>, Vec<f64>);

/// The study's state: shearing runs done (the engine is deterministic, so a run with
/// the same knobs on the same specimen is not repeated) and the first-peak threshold.
struct Study {
    repeats: usize,
    done: Vec<Done>,
    threshold: Option<f64>,
}

impl Study {
    /// Runs (or finds) the shearing of `sp` with `k`; returns its index in `done`.
    fn run(&mut self, sp: &Specimen, k: Knobs, repeats: usize) -> usize {
        if let Some(i) = self
            .done
            .iter()
            .position(|(n, kk, _, _)| *n == sp.name && *kk == k)
        {
            return i;
        }
        let mut sampling = Vec::new();
        let (r, times) = timed(repeats, || match shear(sp, k) {
            Ok((s, t)) => {
                sampling.push(t);
                Ok(s)
            }
            Err(e) => Err(e.to_string().replace('"', "'")),
        });
        // The cost of the run without the study's interior sampling.
        let times = times
            .iter()
            .zip(sampling.iter().chain(std::iter::repeat(&0.0)))
            .map(|(t, s)| t - s)
            .collect();
        self.done.push((sp.name, k, r, times));
        self.done.len() - 1
    }

    fn emit(&mut self, section: &str, sp: &Specimen, k: Knobs, extra: Vec<(&str, V)>) {
        let i = self.run(sp, k, self.repeats);
        self.emit_done(section, sp, i, extra);
    }

    fn emit_done(&self, section: &str, sp: &Specimen, i: usize, extra: Vec<(&str, V)>) {
        let (_, k, r, times) = &self.done[i];
        let mut fields = vec![
            ("specimen", V::S(sp.name.to_string())),
            ("particles", V::I(sp.particles as u64)),
            ("factor", V::F(k.factor)),
            ("inertial_number", V::F(k.inertial)),
            ("shear_damping", V::F(k.damping)),
            ("frame", V::S(frame_name(k.frame).to_string())),
            ("viscous", V::F(k.viscous)),
            ("skin", V::F(k.skin.unwrap_or(0.2))),
            ("threads", V::I(k.threads as u64)),
            ("replicate", V::I(k.replicate)),
        ];
        match r {
            Ok(s) => {
                fields.push(("seconds", V::F(min(times))));
                fields.push(("times", V::A(times.clone())));
                fields.extend(shear_fields(s, self.threshold));
            }
            Err(e) => fields.push(("error", V::S(e.clone()))),
        }
        fields.extend(extra);
        emit(section, fields);
    }
}

/// A whole experiment (generation to the final strain) with `cfg`.
#[derive(Debug)]
struct Full {
    prepare_steps: u64,
    shear: Shear,
}

fn full(cfg: BiaxialConfig) -> Result<(Full, f64, f64), ProtocolError> {
    let t0 = Instant::now();
    let (_, mut b, prepare_steps) = prepare(cfg)?;
    let prep = t0.elapsed().as_secs_f64();
    let (shear, sampling) = run_shear(&mut b)?;
    Ok((
        Full {
            prepare_steps,
            shear,
        },
        prep,
        sampling,
    ))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut repeats = 3;
    let mut sections: Vec<String> = [
        "impact", "energy", "factor", "skin", "threads", "noise", "rate", "damping", "presets",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--repeats" => {
                repeats = args[i + 1].parse().expect("--repeats N");
                i += 1;
            }
            "--sections" => {
                sections = args[i + 1].split(',').map(str::to_string).collect();
                i += 1;
            }
            "--smoke" => SMOKE.store(true, std::sync::atomic::Ordering::Relaxed),
            a => panic!("unknown argument {a}"),
        }
        i += 1;
    }
    let on = |s: &str| sections.iter().any(|x| x == s);
    let d = Knobs::default();
    emit(
        "setup",
        vec![
            ("repeats", V::I(repeats as u64)),
            ("smoke", V::I(smoke() as u64)),
            ("threads", V::I(rayon::current_num_threads() as u64)),
            ("quarter_width", V::F(QUARTER.0)),
            ("quarter_height", V::F(QUARTER.1)),
            ("paper_width", V::F(PAPER.0)),
            ("paper_height", V::F(PAPER.1)),
            ("final_strain", V::F(FINAL_STRAIN)),
            ("fine", V::F(FINE)),
            ("coarse", V::F(COARSE)),
            ("from_strain", V::F(FROM_STRAIN)),
            ("threshold_spread", V::F(THRESHOLD_SPREAD)),
            (
                "prominence_fraction",
                V::F(PeakParams::default().prominence_fraction),
            ),
            (
                "min_rows_before",
                V::I(PeakParams::default().min_rows_before as u64),
            ),
            ("max_phase_steps", V::I(MAX_PHASE_STEPS)),
            ("default_factor", V::F(d.factor)),
            ("default_inertial", V::F(d.inertial)),
            ("default_damping", V::F(d.damping)),
            ("default_frame", V::S(frame_name(d.frame).to_string())),
            (
                "ramp_strain",
                V::F(BiaxialConfig::default().test.ramp_strain),
            ),
            (
                "interior_margin_diameters",
                V::F(BiaxialConfig::default().test.interior_margin_diameters),
            ),
        ],
    );
    if on("impact") {
        section_impact();
    }
    if on("energy") {
        section_energy(repeats);
    }
    let mut study = Study {
        repeats,
        done: Vec::new(),
        threshold: None,
    };
    // Paper-size specimen first: its replicates set the first-peak threshold.
    if ["noise", "rate", "damping", "presets"]
        .iter()
        .any(|s| on(s))
    {
        let sp = make_specimen("paper", PAPER);
        if on("noise") {
            for &(rate, count) in REPLICATES.iter() {
                let base = Knobs {
                    inertial: rate,
                    ..d
                };
                let ids: Vec<usize> = (0..=count)
                    .map(|r| {
                        // Replicates run once: their results, not their costs, matter.
                        let reps = if r == 0 { repeats } else { 1 };
                        study.run(
                            &sp,
                            Knobs {
                                replicate: r,
                                ..base
                            },
                            reps,
                        )
                    })
                    .collect();
                let curves: Vec<&Shear> = ids
                    .iter()
                    .filter_map(|&i| study.done[i].2.as_ref().ok())
                    .collect();
                let spread = if curves.len() > 1 {
                    max_spread(&curves)
                } else {
                    f64::NAN
                };
                // The threshold is the default preset's own replicates' spread.
                if rate == Accuracy::Default.inertial_number() && spread.is_finite() {
                    study.threshold = Some(THRESHOLD_SPREAD * spread);
                }
                for &i in &ids[1..] {
                    study.emit_done("noise", &sp, i, vec![("max_spread", V::F(spread))]);
                }
            }
        }
        if on("rate") {
            for i in INERTIAL {
                study.emit("rate", &sp, Knobs { inertial: i, ..d }, vec![]);
            }
        }
        if on("damping") {
            for rate in DAMPING_RATES {
                let base = Knobs {
                    inertial: rate,
                    ..d
                };
                let mut rows = vec![(
                    "none",
                    Knobs {
                        damping: 0.0,
                        ..base
                    },
                )];
                for frame in [DampingFrame::MeanFlow, DampingFrame::Absolute] {
                    for a in DAMPING {
                        rows.push((
                            frame_name(frame),
                            Knobs {
                                damping: a,
                                frame,
                                ..base
                            },
                        ));
                    }
                }
                rows.push((
                    "viscous",
                    Knobs {
                        damping: 0.0,
                        viscous: VISCOUS,
                        ..base
                    },
                ));
                for (kind, k) in rows {
                    study.emit("damping", &sp, k, vec![("kind", V::S(kind.to_string()))]);
                }
            }
        }
        if on("presets") {
            for a in Accuracy::ALL {
                let k = Knobs {
                    factor: a.time_step_factor(),
                    inertial: a.inertial_number(),
                    ..d
                };
                study.emit(
                    "preset_shear",
                    &sp,
                    k,
                    vec![("preset", V::S(a.name().to_string()))],
                );
                // The whole run, on the specimen its own time step makes.
                let mut cfg = base_config(PAPER);
                cfg.material.time_step_factor = a.time_step_factor();
                cfg.test.inertial_number = a.inertial_number();
                let mut parts = Vec::new();
                let (r, times) = timed(repeats.min(2), || match full(cfg.clone()) {
                    Ok((f, prep, sampling)) => {
                        parts.push((prep, sampling));
                        Ok(f)
                    }
                    Err(e) => Err(e.to_string().replace('"', "'")),
                });
                let mut fields = vec![
                    ("preset", V::S(a.name().to_string())),
                    ("specimen", V::S("paper".to_string())),
                    ("factor", V::F(a.time_step_factor())),
                    ("inertial_number", V::F(a.inertial_number())),
                ];
                match r {
                    Ok(f) => {
                        let times: Vec<f64> =
                            times.iter().zip(&parts).map(|(t, p)| t - p.1).collect();
                        let prep = parts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
                        fields.push(("prepare_steps", V::I(f.prepare_steps)));
                        fields.push(("prepare_seconds", V::F(prep)));
                        fields.push(("seconds", V::F(min(&times))));
                        fields.push(("times", V::A(times)));
                        fields.extend(shear_fields(&f.shear, study.threshold));
                    }
                    Err(e) => fields.push(("error", V::S(e))),
                }
                emit("preset_full", fields);
            }
        }
    }
    if ["factor", "skin", "threads"].iter().any(|s| on(s)) {
        let sp = make_specimen("quarter", QUARTER);
        if on("factor") {
            for f in FACTORS {
                study.emit("factor", &sp, Knobs { factor: f, ..d }, vec![]);
            }
        }
        if on("skin") {
            for s in SKINS {
                study.emit("skin", &sp, Knobs { skin: Some(s), ..d }, vec![]);
            }
        }
        if on("threads") {
            for t in [1, 2] {
                study.emit("threads", &sp, Knobs { threads: t, ..d }, vec![]);
            }
        }
    }
}
