//! The `granhet biaxial`, `granhet run` and `granhet resume` commands: run an
//! experiment into its HDF5 file with a progress bar, then print a summary.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use dem_core::io::{self, IoError, RunSummary, Tick};
use dem_core::protocol::{Accuracy, Biaxial, BiaxialConfig, Phase, Placement, take_given};
use indicatif::{ProgressBar, ProgressStyle};

/// Overrides given on the command line.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// Seed.
    pub seed: Option<u64>,
    /// Axial strain rate, 1/s.
    pub rate: Option<f64>,
}

/// Applies the overrides (validated with the rest of the configuration).
pub fn apply(mut cfg: BiaxialConfig, o: &Overrides) -> BiaxialConfig {
    if let Some(s) = o.seed {
        cfg.seed = s;
    }
    if let Some(r) = o.rate {
        cfg.test.strain_rate = Some(r);
    }
    cfg
}

/// Reads a scene file (`granhet run`); `accuracy`, when given, replaces the preset the
/// scene names, and the keys the scene gives explicitly still win over it.
pub fn load_scene(path: &Path, accuracy: Option<Accuracy>) -> Result<BiaxialConfig, IoError> {
    // The scene as written, validated, with its errors' keys and lines.
    let cfg = io::load_scene(path)?;
    let Some(a) = accuracy else {
        return Ok(cfg);
    };
    let failed = |message: String| IoError::Scene {
        source_name: path.display().to_string(),
        line: None,
        key: Some("accuracy".to_string()),
        message,
    };
    let text = io::read_scene_text(path)?;
    let cfg = BiaxialConfig::from_scene_with_accuracy(&text, a)
        .map_err(|e| failed(e.message().to_string()))?;
    cfg.validate().map_err(|e| failed(e.to_string()))?;
    Ok(cfg)
}

/// The default output name of a configuration: `biaxial-seed<seed>.h5`.
pub fn default_output(cfg: &BiaxialConfig) -> PathBuf {
    PathBuf::from(format!("biaxial-seed{}.h5", cfg.seed))
}

/// Starts a new run and drives it to the end.
pub fn run_new(cfg: BiaxialConfig, output: &Path, force: bool) -> Result<RunSummary, IoError> {
    let start = Instant::now();
    let (b, w) = io::start(cfg, output, force)?;
    describe(&b, output);
    let summary = drive(b, w)?;
    report(&summary, start.elapsed().as_secs_f64(), 0);
    Ok(summary)
}

/// Starts a new run of the caller's packing (see [`given_specimen`]) and drives it
/// to the end.
pub fn run_new_given(
    cfg: BiaxialConfig,
    placed: Placement,
    output: &Path,
    force: bool,
) -> Result<RunSummary, IoError> {
    let start = Instant::now();
    let (b, w) = io::start_given(cfg, placed, output, force)?;
    describe(&b, output);
    let summary = drive(b, w)?;
    report(&summary, start.elapsed().as_secs_f64(), 0);
    Ok(summary)
}

/// The last frame of the LAMMPS dump `path` as the specimen of `cfg`, in the dump's
/// box (x and y bounds); the error says what is wrong with the file or the packing.
pub fn given_specimen(
    mut cfg: BiaxialConfig,
    path: &Path,
) -> Result<(BiaxialConfig, Placement), String> {
    let frames = io::lammps::read_dump(path).map_err(|e| e.to_string())?;
    let Some(f) = frames.last() else {
        return Err("the dump has no frame".into());
    };
    let bounds = [
        [f.bounds[0][0], f.bounds[1][0]],
        [f.bounds[0][1], f.bounds[1][1]],
    ];
    let limit = dem_core::scene::Limits::default().max_overlap_ratio;
    let placed = take_given(
        &mut cfg.specimen,
        &f.positions,
        &f.radii,
        Some(bounds),
        limit,
    )
    .map_err(|e| format!("{e} (frame at timestep {})", f.timestep))?;
    Ok((cfg, placed))
}

/// Resumes an interrupted run and drives it to the end.
pub fn run_resume(file: &Path) -> Result<RunSummary, IoError> {
    let start = Instant::now();
    let (b, w) = io::reopen(file)?;
    let from = b.simulation().step_count();
    eprintln!(
        "resuming {} at step {from} (phase {})",
        w.partial().display(),
        b.phase().name()
    );
    for note in w.notes() {
        eprintln!("  {note}");
    }
    let summary = drive(b, w)?;
    report(&summary, start.elapsed().as_secs_f64(), from);
    Ok(summary)
}

/// A stress in kPa as written: whole kPa from 1 kPa up, every digit below (300 Pa is
/// `0.3`, not `0`).
fn kpa(p: f64) -> String {
    if p >= 1e3 {
        format!("{:.0}", p / 1e3)
    } else {
        format!("{}", p / 1e3)
    }
}

fn describe(b: &Biaxial, output: &Path) {
    let c = b.config();
    for w in c.warnings() {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "granhet biaxial: {} disks, {:.3} m x {:.3} m, seed {}, confining {} kPa, rate {:.4} 1/s, to {:.1} % axial strain -> {}",
        b.simulation().len(),
        c.specimen.width,
        c.specimen.height,
        c.seed,
        kpa(c.test.confining_stress),
        b.strain_rate(),
        100.0 * c.test.final_strain,
        output.display()
    );
}

fn drive(b: Biaxial, w: io::RunWriter) -> Result<RunSummary, IoError> {
    let final_strain = b.config().test.final_strain;
    let tty = std::io::stderr().is_terminal();
    let bar = if tty {
        let bar = ProgressBar::new(10_000);
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {percent:>3}% {elapsed_precise} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let summary = io::drive(b, w, |b, tick: Tick| {
        if let Some(k) = tick.checkpoint
            && !tty
        {
            // One line per checkpoint when nobody watches a bar (logs, tests).
            eprintln!(
                "checkpoint {k} at step {} (phase {})",
                b.simulation().step_count(),
                b.phase().name()
            );
        }
        let step = b.simulation().step_count();
        if tty && step.is_multiple_of(200) {
            let n = b.simulation().len();
            let msg = match b.phase() {
                Phase::Shear | Phase::Done => format!(
                    "shear: axial strain {:.2} %  q {:.1} kPa  step {step}",
                    100.0 * b.axial_strain(),
                    b.deviator() / 1e3
                ),
                p => format!(
                    "{}: unbalanced ratio {:.2e}  step {step}",
                    p.name(),
                    b.simulation().stats().unbalanced_force_ratio(n)
                ),
            };
            if b.phase() == Phase::Shear {
                bar.set_position(
                    (10_000.0 * b.axial_strain() / final_strain).clamp(0.0, 1e4) as u64
                );
            }
            bar.set_message(msg);
        }
        std::ops::ControlFlow::Continue(())
    });
    bar.finish_and_clear();
    summary
}

fn report(s: &RunSummary, seconds: f64, from_step: u64) {
    let steps = s.steps - from_step;
    println!(
        "peak deviator q     {:.1} kPa at axial strain {:.2} %",
        s.peak_q / 1e3,
        100.0 * s.peak_strain
    );
    println!("final axial strain  {:.2} %", 100.0 * s.final_axial_strain);
    println!(
        "wall vs interior    {:+.2} % (median of (q - q_interior) / q_interior past 0.5 %)",
        100.0 * s.wall_interior_gap
    );
    println!(
        "overlap / d         {:.2} % mean, {:.2} % max, at the start of shearing",
        100.0 * s.overlap[0],
        100.0 * s.overlap[1]
    );
    println!(
        "final volumetric    {:.3} % (compression positive)",
        100.0 * s.final_volumetric_strain
    );
    println!(
        "steps               {} ({} in this session), {} disks",
        s.steps, steps, s.particles
    );
    println!(
        "wall clock          {seconds:.1} s ({:.3e} particle-steps/s)",
        (steps as f64 * s.particles as f64) / seconds.max(1e-9)
    );
    println!("file                {}", s.path.display());
    println!("sidecar             {}", s.sidecar.display());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accuracy_replaces_the_scenes_preset_but_not_its_explicit_values() {
        let dir = std::env::temp_dir().join(format!("granhet-accuracy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.toml");
        std::fs::write(
            &path,
            "accuracy = \"fast\"\n[material]\ntime_step_factor = 0.25\n",
        )
        .unwrap();
        let as_written = load_scene(&path, None).unwrap();
        assert_eq!(as_written.accuracy, Some(Accuracy::Fast));
        assert_eq!(as_written.material.time_step_factor, 0.25);
        assert_eq!(
            as_written.test.inertial_number,
            Accuracy::Fast.inertial_number()
        );
        let accurate = load_scene(&path, Some(Accuracy::Accurate)).unwrap();
        assert_eq!(accurate.accuracy, Some(Accuracy::Accurate));
        assert_eq!(accurate.material.time_step_factor, 0.25);
        assert_eq!(
            accurate.test.inertial_number,
            Accuracy::Accurate.inertial_number()
        );
        // --rate wins over the preset's inertial number.
        let fast = apply(
            BiaxialConfig::with_accuracy(Accuracy::Fast),
            &Overrides {
                seed: None,
                rate: Some(0.5),
            },
        );
        assert_eq!(fast.strain_rate(), 0.5);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
