//! The `granhet` command.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use granhet::biaxial::{
    Overrides, apply, default_output, given_specimen, load_scene, run_new, run_new_given,
    run_resume,
};
use granhet::dem::protocol::{Accuracy, BiaxialConfig};
use granhet::demo::{DemoParams, run_demo};

#[derive(Parser)]
#[command(
    name = "granhet",
    version,
    about = "2D DEM of granular assemblies and their heterogeneity"
)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The paper's biaxial test (1.0 m x 0.67 m, r 0.005 m, kn 5e9, ks 5e8, mu 0.3,
    /// 300 kPa, to 15 % axial strain) into an HDF5 file with an XDMF sidecar.
    Biaxial {
        #[command(flatten)]
        common: RunArgs,
    },
    /// A biaxial experiment described by a TOML scene (see examples/*.toml).
    Run {
        /// The scene file.
        scene: PathBuf,
        #[command(flatten)]
        common: RunArgs,
    },
    /// Continues an interrupted run from its last checkpoint (the `.h5` name or its
    /// `.h5.part` file); the result is bitwise identical to an uninterrupted run.
    Resume {
        /// The run's file.
        file: PathBuf,
    },
    /// Disks rain into a box and settle; prints throughput and checks that the floor
    /// carries the weight.
    Demo {
        /// Number of disks.
        #[arg(long, default_value_t = 3000)]
        particles: usize,
        /// Seed of the initial arrangement.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Largest number of steps.
        #[arg(long, default_value_t = 400_000)]
        max_steps: u64,
    },
}

/// Options shared by `biaxial` and `run`.
#[derive(clap::Args)]
struct RunArgs {
    /// Seed of the specimen (overrides the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Axial strain rate, 1/s (default: the accuracy preset's inertial number at the
    /// confining stress).
    #[arg(long)]
    rate: Option<f64>,
    /// Accuracy preset: fast, default or accurate (time-step factor and loading rate;
    /// see docs/speed-accuracy.md). Replaces the scene's `accuracy`; values the scene
    /// or --rate give explicitly win.
    #[arg(long, value_name = "PRESET")]
    accuracy: Option<Accuracy>,
    /// Sets a scene key, KEY=VALUE with KEY dotted as in a scene file (for instance
    /// `--set test.shear_damping=0.1 --set material.thickness=0.01`); repeatable,
    /// applied after the scene and the preset, before --seed and --rate.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// The specimen is the last frame of this LAMMPS dump (`dump custom` with `id`,
    /// `radius` or `diameter`, and `x y`) in the dump's box, instead of a generated
    /// one: settled, consolidated and sheared as the scene says (specimen kind
    /// `given`; the scene's generation keys are replaced by the packing's).
    #[arg(long, value_name = "DUMP")]
    specimen: Option<PathBuf>,
    /// Output HDF5 file (default biaxial-seed<seed>.h5).
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
}

fn run_experiment(cfg: BiaxialConfig, a: RunArgs) -> std::process::ExitCode {
    let cfg = match granhet::dem::io::apply_sets(cfg, &a.set) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let cfg = apply(
        cfg,
        &Overrides {
            seed: a.seed,
            rate: a.rate,
        },
    );
    let output = a.output.unwrap_or_else(|| default_output(&cfg));
    let result = match &a.specimen {
        None => run_new(cfg, &output, a.force),
        Some(dump) => match given_specimen(cfg, dump) {
            Ok((cfg, placed)) => run_new_given(cfg, placed, &output, a.force),
            Err(message) => {
                eprintln!("error: --specimen {}: {message}", dump.display());
                return std::process::ExitCode::FAILURE;
            }
        },
    };
    match result {
        Ok(_) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// Most worker threads of `--threads` [choice]: far more than any node's cores, far
/// fewer than the system's limit on threads.
const MAX_THREADS: usize = 1024;

fn main() -> std::process::ExitCode {
    // Freed per-pair arrays go back to the system instead of staying resident in
    // the allocator's heap (see `dem_core::memory`).
    // SAFETY: first thing in main, before the thread pool or any other thread.
    #[allow(unsafe_code)]
    unsafe {
        dem_core::memory::map_large_blocks();
    }
    let cli = Cli::parse();
    // This thread steps the simulation and is one of the pool's threads: the
    // engine's parallel passes are then joined by work stealing, not each handed to
    // a sleeping pool and waited for (3x faster for 1000 disks on one thread, 1.45x
    // for the preset's 7166; results are the same bits either way).
    let threads = cli.threads.unwrap_or(0);
    if threads > MAX_THREADS {
        eprintln!(
            "error: --threads {threads}: at most {MAX_THREADS} (the results are the same bits for any count; more threads than cores only wait)"
        );
        return std::process::ExitCode::FAILURE;
    }
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .use_current_thread()
        .build_global()
    {
        eprintln!("error: cannot start {threads} threads: {e}");
        return std::process::ExitCode::FAILURE;
    }
    match cli.command {
        Command::Biaxial { common } => {
            let cfg = common
                .accuracy
                .map_or_else(BiaxialConfig::default, BiaxialConfig::with_accuracy);
            run_experiment(cfg, common)
        }
        Command::Run { scene, common } => match load_scene(&scene, common.accuracy) {
            Ok(cfg) => run_experiment(cfg, common),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::ExitCode::FAILURE
            }
        },
        Command::Resume { file } => match run_resume(&file) {
            Ok(_) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::ExitCode::FAILURE
            }
        },
        Command::Demo {
            particles,
            seed,
            max_steps,
        } => {
            let limit = dem_core::protocol::SpecimenConfig::default().max_particles as usize;
            if particles == 0 || particles > limit {
                eprintln!(
                    "error: --particles {particles}: must be 1 to {limit} (about {:.1} GB at {} bytes per disk)",
                    limit as f64 * dem_core::protocol::BYTES_PER_PARTICLE / 1e9,
                    dem_core::protocol::BYTES_PER_PARTICLE
                );
                return std::process::ExitCode::FAILURE;
            }
            let p = DemoParams {
                particles,
                seed,
                max_steps,
            };
            println!("granhet demo: {particles} disks settling in a box (seed {seed})");
            let result = run_demo(&p, |sim| {
                if sim.step_count() % 20_000 == 0 {
                    let st = sim.stats();
                    println!(
                        "  step {:>7}  t = {:.4} s  unbalanced ratio {:.2e}  contacts {}",
                        sim.step_count(),
                        sim.time(),
                        st.unbalanced_force_ratio(sim.len()),
                        st.contacts + st.wall_contacts
                    );
                }
            });
            match result {
                Ok(r) => {
                    println!(
                        "steps {}  simulated {:.4} s  wall clock {:.2} s",
                        r.steps, r.time, r.wall_seconds
                    );
                    println!("throughput {:.3e} particle-steps/s", r.throughput);
                    println!(
                        "floor force {:.4} N vs weight {:.4} N ({:+.3} %)",
                        r.floor_force,
                        r.weight,
                        100.0 * (r.floor_force / r.weight - 1.0)
                    );
                    println!(
                        "unbalanced ratio {:.2e}, coordination {:.3}",
                        r.unbalanced_ratio, r.coordination
                    );
                    let e = r.energy;
                    println!(
                        "energy: kinetic {:.3e} J, elastic {:.3e} J, dissipated {:.3e} J, gravity work {:.3e} J, balance drift {:.2e} of the work",
                        e.kinetic_translation + e.kinetic_rotation,
                        e.elastic_normal + e.elastic_tangential,
                        e.dissipated_friction + e.dissipated_local_damping + e.dissipated_viscous,
                        e.external_work,
                        r.balance_error
                    );
                    std::process::ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::ExitCode::FAILURE
                }
            }
        }
    }
}
