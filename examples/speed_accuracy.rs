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
//! (undamped periodic packings), and on one shared biaxial specimen `factor`, `noise`,
//! `rate`, `damping`, `skin`, `threads`, `presets`; `scatter` runs whole default
//! experiments of other seeds. Every cost is the minimum wall clock of `N` runs
//! (default 3), whose results must agree bit for bit.

#[path = "../crates/dem-core/tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::{R, dense_periodic, max_energy_error};
use dem_core::TimeStep;
use dem_core::protocol::{
    Accuracy, BOTTOM, Biaxial, BiaxialConfig, Phase, ProtocolError, ProtocolState, TOP,
};
use hetero_analysis::{PeakParams, find_peaks};

/// Time-step factors of the sweep (fractions of the critical step).
const FACTORS: [f64; 10] = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5];
/// Inertial numbers of the loading-rate sweep.
const INERTIAL: [f64; 10] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 1e-1];
/// Local damping coefficients of the damping sweep.
const DAMPING: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];
/// Verlet skins of the skin sweep, in mean radii (the protocol's default is 0.2).
const SKINS: [f64; 6] = [0.02, 0.05, 0.1, 0.2, 0.4, 0.8];
/// The shared specimen: a quarter of the paper's (half its width and height), the
/// paper's material and confining stress, sheared to the paper's 15 % axial strain.
const WIDTH: f64 = 0.335;
const HEIGHT: f64 = 0.5;
const FINAL_STRAIN: f64 = 0.15;
/// Largest number of steps of a settling phase (preparation with little damping
/// settles slowly); a run that needs more is reported as not settling.
const MAX_PHASE_STEPS: u64 = 400_000;
/// The first peak is searched on q sampled every `GRID` of axial strain (0.1 %: the
/// same resolution at every rate), smoothed over `SMOOTHING` samples, with a
/// prominence of at least `PROMINENCE` of the largest q up to the final strain, and the
/// detector's other defaults (at least 10 grid rows, 1 % strain, before a first peak).
/// With every sample and 2 % the detector took the wiggle of the platens' start at
/// 0.03-0.05 % strain as the first peak; on this grid it is gone, and 5 % (15-20 kPa)
/// is above the spread of q between trajectories that differ only by rounding.
const GRID: f64 = 1e-3;
const SMOOTHING: usize = 3;
const PROMINENCE: f64 = 0.05;
/// Points of a q(eps) curve kept in the output for the plots.
const CURVE_POINTS: usize = 250;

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
// The biaxial specimen and its shearing

fn base_config() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = WIDTH;
    cfg.specimen.height = HEIGHT;
    cfg.test.final_strain = FINAL_STRAIN;
    cfg.test.max_phase_steps = MAX_PHASE_STEPS;
    cfg.output.snapshot_strains = Vec::new();
    cfg
}

/// Generation, consolidation and re-equilibration: the state at the start of shearing.
struct Specimen {
    cfg: BiaxialConfig,
    state: ProtocolState,
    particles: usize,
}

fn prepare(cfg: BiaxialConfig) -> Result<(Biaxial, u64), ProtocolError> {
    let mut b = Biaxial::new(cfg)?;
    while b.phase() != Phase::Shear {
        b.advance()?;
    }
    let steps = b.simulation().step_count();
    Ok((b, steps))
}

/// The knobs of one shearing run.
#[derive(Clone, Copy)]
struct Knobs {
    factor: f64,
    inertial: f64,
    damping: f64,
    /// Verlet skin in mean radii; `None` keeps the specimen's.
    skin: Option<f64>,
    threads: usize,
    /// Relative change of the time step (the chaotic-sensitivity probe).
    perturb: f64,
}

impl Default for Knobs {
    fn default() -> Self {
        let d = BiaxialConfig::default();
        Knobs {
            factor: d.material.time_step_factor,
            inertial: d.test.inertial_number,
            damping: d.material.local_damping,
            skin: None,
            threads: 2,
            perturb: 0.0,
        }
    }
}

/// What a shearing run gives.
#[derive(Debug)]
struct Shear {
    first_peak: f64,
    first_strain: f64,
    global_peak: f64,
    mean_q: f64,
    steps: u64,
    rebuilds: u64,
    pairs: usize,
    curve: Vec<(f64, f64)>,
}

/// First peak (stress, strain) and global peak of q(eps) (see [`GRID`]).
fn peaks(strain: &[f64], q: &[f64]) -> (f64, f64, f64) {
    let mut gs = Vec::new();
    let mut gq = Vec::new();
    let mut next = 0.0;
    for (&e, &v) in strain.iter().zip(q) {
        if e >= next {
            gs.push(e);
            gq.push(v);
            next = (e / GRID).floor() * GRID + GRID;
        }
    }
    let params = PeakParams {
        smoothing_window: SMOOTHING,
        prominence_fraction: PROMINENCE,
        ..PeakParams::default()
    };
    let global = q.iter().copied().fold(f64::NAN, f64::max);
    match find_peaks(&gs, &gq, &params) {
        Ok(p) => match p.first {
            Some(f) => (f.stress, f.strain, global),
            None => (f64::NAN, f64::NAN, global),
        },
        Err(_) => (f64::NAN, f64::NAN, global),
    }
}

/// Mean of q over the axial strain (trapezoids), Pa: the level of the whole curve, far
/// less sensitive to the chaos of the trajectory than one peak.
fn mean_q(strain: &[f64], q: &[f64]) -> f64 {
    let mut area = 0.0;
    for k in 1..strain.len() {
        area += 0.5 * (q[k] + q[k - 1]) * (strain[k] - strain[k - 1]);
    }
    area / (strain[strain.len() - 1] - strain[0])
}

fn downsample(strain: &[f64], q: &[f64]) -> Vec<(f64, f64)> {
    let stride = strain.len().div_ceil(CURVE_POINTS).max(1);
    strain
        .iter()
        .zip(q)
        .step_by(stride)
        .map(|(&e, &q)| (e, q))
        .collect()
}

/// Shears the specimen from its reference state with the knobs changed.
fn shear(sp: &Specimen, k: Knobs) -> Result<Shear, ProtocolError> {
    let mut cfg = sp.cfg.clone();
    let old_factor = cfg.material.time_step_factor;
    cfg.material.time_step_factor = k.factor;
    cfg.test.inertial_number = k.inertial;
    cfg.material.local_damping = k.damping;
    let mut st = sp.state.clone();
    if let TimeStep::Auto { factor, .. } = &mut st.sim.time_step {
        *factor = k.factor;
    }
    st.sim.dt *= k.factor / old_factor * (1.0 + k.perturb);
    st.sim.local_damping = k.damping;
    if let Some(s) = k.skin {
        let skin = s * cfg.mean_radius();
        st.sim.skin = skin;
        st.sim.neighbor.skin = Some(skin);
        st.sim.needs_rebuild = true;
    }
    let h = st.reference.map_or(cfg.specimen.height, |r| r.height);
    let v = 0.5 * cfg.strain_rate() * h;
    st.sim.walls[BOTTOM].velocity = [0.0, v];
    st.sim.walls[TOP].velocity = [0.0, -v];
    with_threads(k.threads, || {
        let mut b = Biaxial::resume(cfg, st)?;
        let (s0, r0) = (b.simulation().step_count(), b.simulation().rebuilds());
        let mut strain = vec![b.axial_strain()];
        let mut q = vec![b.deviator()];
        let mut pairs = 0;
        loop {
            let p = b.advance()?;
            strain.push(b.axial_strain());
            q.push(b.deviator());
            pairs = pairs.max(b.simulation().pair_count());
            if p.done {
                break;
            }
        }
        let (first_peak, first_strain, global_peak) = peaks(&strain, &q);
        Ok(Shear {
            first_peak,
            first_strain,
            global_peak,
            mean_q: mean_q(&strain, &q),
            steps: b.simulation().step_count() - s0,
            rebuilds: b.simulation().rebuilds() - r0,
            pairs,
            curve: downsample(&strain, &q),
        })
    })
}

fn emit_shear(section: &str, sp: &Specimen, k: Knobs, repeats: usize, extra: Vec<(&str, V)>) {
    let (r, times) = timed(repeats, || shear(sp, k));
    let mut fields = vec![
        ("factor", V::F(k.factor)),
        ("inertial_number", V::F(k.inertial)),
        ("local_damping", V::F(k.damping)),
        ("skin", V::F(k.skin.unwrap_or(0.2))),
        ("threads", V::I(k.threads as u64)),
        ("perturb", V::F(k.perturb)),
        ("particles", V::I(sp.particles as u64)),
    ];
    match r {
        Ok(s) => {
            fields.extend([
                ("first_peak", V::F(s.first_peak)),
                ("first_strain", V::F(s.first_strain)),
                ("global_peak", V::F(s.global_peak)),
                ("mean_q", V::F(s.mean_q)),
                ("steps", V::I(s.steps)),
                ("rebuilds", V::I(s.rebuilds)),
                ("pairs", V::I(s.pairs as u64)),
                ("seconds", V::F(min(&times))),
                ("times", V::A(times)),
                ("curve_strain", V::A(s.curve.iter().map(|c| c.0).collect())),
                ("curve_q", V::A(s.curve.iter().map(|c| c.1).collect())),
            ]);
        }
        Err(e) => fields.push(("error", V::S(e.to_string().replace('"', "'")))),
    }
    fields.extend(extra);
    emit(section, fields);
}

/// A whole experiment (generation to the final strain) with `cfg`: total and
/// preparation steps and the first peak on its own specimen.
#[derive(Debug)]
struct Full {
    prepare_steps: u64,
    steps: u64,
    first_peak: f64,
    first_strain: f64,
    mean_q: f64,
}

fn full(cfg: BiaxialConfig) -> Result<Full, ProtocolError> {
    let (mut b, prepare_steps) = prepare(cfg)?;
    let mut strain = vec![b.axial_strain()];
    let mut q = vec![b.deviator()];
    while !b.advance()?.done {
        strain.push(b.axial_strain());
        q.push(b.deviator());
    }
    let (first_peak, first_strain, _) = peaks(&strain, &q);
    Ok(Full {
        prepare_steps,
        steps: b.simulation().step_count(),
        first_peak,
        first_strain,
        mean_q: mean_q(&strain, &q),
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut repeats = 3;
    let mut sections: Vec<String> = [
        "impact", "energy", "factor", "noise", "rate", "damping", "skin", "threads", "presets",
        "scatter",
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
            a => panic!("unknown argument {a}"),
        }
        i += 1;
    }
    let on = |s: &str| sections.iter().any(|x| x == s);
    emit(
        "setup",
        vec![
            ("repeats", V::I(repeats as u64)),
            ("threads", V::I(rayon::current_num_threads() as u64)),
            ("width", V::F(WIDTH)),
            ("height", V::F(HEIGHT)),
            ("final_strain", V::F(FINAL_STRAIN)),
            ("prominence", V::F(PROMINENCE)),
            ("grid", V::F(GRID)),
            ("smoothing", V::I(SMOOTHING as u64)),
            (
                "min_rows_before",
                V::I(PeakParams::default().min_rows_before as u64),
            ),
            ("max_phase_steps", V::I(MAX_PHASE_STEPS)),
        ],
    );
    if on("impact") {
        section_impact();
    }
    if on("energy") {
        section_energy(repeats);
    }
    if on("scatter") {
        // Specimen-to-specimen scatter: whole default runs of other seeds (the paper's
        // specimens A-D differ only in their seeds), against which the whole runs of the
        // presets, each on the specimen its own time step makes, are read.
        for seed in 2..=5 {
            let mut cfg = base_config();
            cfg.seed = seed;
            let t0 = Instant::now();
            let mut fields = vec![("seed", V::I(seed))];
            match full(cfg) {
                Ok(f) => fields.extend([
                    ("prepare_steps", V::I(f.prepare_steps)),
                    ("steps", V::I(f.steps)),
                    ("first_peak", V::F(f.first_peak)),
                    ("first_strain", V::F(f.first_strain)),
                    ("mean_q", V::F(f.mean_q)),
                    ("seconds", V::F(t0.elapsed().as_secs_f64())),
                ]),
                Err(e) => fields.push(("error", V::S(e.to_string().replace('"', "'")))),
            }
            emit("scatter", fields);
        }
    }
    let biaxial = [
        "factor", "noise", "rate", "damping", "skin", "threads", "presets",
    ];
    if !biaxial.iter().any(|s| on(s)) {
        return;
    }
    let cfg = base_config();
    let t0 = Instant::now();
    let (b, prepare_steps) = prepare(cfg.clone()).expect("the shared specimen");
    let sp = Specimen {
        particles: b.simulation().len(),
        state: b.state(),
        cfg,
    };
    emit(
        "specimen",
        vec![
            ("particles", V::I(sp.particles as u64)),
            ("prepare_steps", V::I(prepare_steps)),
            ("seconds", V::F(t0.elapsed().as_secs_f64())),
            ("dt", V::F(sp.state.sim.dt)),
        ],
    );
    let d = Knobs::default();
    if on("factor") {
        for f in FACTORS {
            emit_shear("factor", &sp, Knobs { factor: f, ..d }, repeats, vec![]);
        }
    }
    if on("noise") {
        // Relative changes of 1e-9 .. 1e-6 of the time step: no numerical effect, but
        // a different trajectory of a chaotic system. The spread of these first peaks
        // is the resolution of every comparison of first peaks.
        for p in [1e-9, 1e-8, 1e-7, 1e-6, -1e-6] {
            emit_shear("noise", &sp, Knobs { perturb: p, ..d }, 1, vec![]);
        }
        // The same at the slowest rate, the reference of the rate sweep.
        for p in [1e-9, 1e-6] {
            let k = Knobs {
                perturb: p,
                inertial: INERTIAL[0],
                ..d
            };
            emit_shear("noise", &sp, k, 1, vec![]);
        }
    }
    if on("rate") {
        for i in INERTIAL {
            emit_shear("rate", &sp, Knobs { inertial: i, ..d }, repeats, vec![]);
        }
    }
    if on("damping") {
        for a in DAMPING {
            emit_shear("damping", &sp, Knobs { damping: a, ..d }, repeats, vec![]);
            // Preparation cost with this damping from the start.
            let mut cfg = base_config();
            cfg.material.local_damping = a;
            let (r, times) = timed(repeats.min(2), || {
                prepare(cfg.clone()).map(|(_, steps)| steps)
            });
            let mut fields = vec![("local_damping", V::F(a))];
            match r {
                Ok(steps) => fields.extend([
                    ("prepare_steps", V::I(steps)),
                    ("seconds", V::F(min(&times))),
                    ("times", V::A(times)),
                ]),
                Err(e) => fields.push(("error", V::S(e.to_string().replace('"', "'")))),
            }
            emit("damping_prepare", fields);
        }
    }
    if on("skin") {
        for s in SKINS {
            emit_shear("skin", &sp, Knobs { skin: Some(s), ..d }, repeats, vec![]);
        }
    }
    if on("threads") {
        for t in [1, 2] {
            emit_shear("threads", &sp, Knobs { threads: t, ..d }, repeats, vec![]);
        }
    }
    if on("presets") {
        // The reference: the smallest factor at the slowest rate.
        let reference = Knobs {
            factor: FACTORS[0],
            inertial: INERTIAL[0],
            ..d
        };
        emit_shear("reference", &sp, reference, 1, vec![]);
        for a in Accuracy::ALL {
            let k = Knobs {
                factor: a.time_step_factor(),
                inertial: a.inertial_number(),
                ..d
            };
            emit_shear(
                "preset_shear",
                &sp,
                k,
                repeats,
                vec![("preset", V::S(a.name().to_string()))],
            );
            let mut cfg = base_config();
            cfg.material.time_step_factor = a.time_step_factor();
            cfg.test.inertial_number = a.inertial_number();
            let (r, times) = timed(repeats, || full(cfg.clone()));
            let mut fields = vec![("preset", V::S(a.name().to_string()))];
            match r {
                Ok(f) => fields.extend([
                    ("prepare_steps", V::I(f.prepare_steps)),
                    ("steps", V::I(f.steps)),
                    ("first_peak", V::F(f.first_peak)),
                    ("first_strain", V::F(f.first_strain)),
                    ("mean_q", V::F(f.mean_q)),
                    ("seconds", V::F(min(&times))),
                    ("times", V::A(times)),
                ]),
                Err(e) => fields.push(("error", V::S(e.to_string().replace('"', "'")))),
            }
            emit("preset_full", fields);
        }
    }
}
