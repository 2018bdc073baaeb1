//! The scene of the LAMMPS comparison (`benches/lammps_compare.sh`): a periodic
//! hexagonal packing of 232 x 200 = 46,400 disks of diameter 0.01 m at spacing
//! 0.0099 m, each moved by up to 2e-4 m along each axis (seed 1), density 2650,
//! `kn = 5e9`, `ks = 5e8`, `mu = 0.3`, no damping, dt 1e-6 s. Every disk starts with
//! six overlapping neighbours.
//!
//! `vs_lammps data FILE` writes the scene as a LAMMPS data file (`atom_style
//! sphere`, by `dem_core::io::lammps`; positions printed exactly, so LAMMPS reads the
//! same bits). LAMMPS gives a `sphere` atom the mass of a ball, `4/3 pi r^3 rho`, also
//! in 2D (checked on LAMMPS 20220106 with `variable m equal mass[1]`), while a disk
//! here has `pi r^2 rho t` (`t` = 1 m): the data file carries the density
//! `rho_L = 3 rho t / (4 r)` that gives the same masses. The moments of inertia differ
//! in the comparison bench: its `fix nve/sphere` uses a ball's `2/5 m r^2`, a disk here
//! has `1/2 m r^2` (`fix nve/sphere disc` gives the disk's, as the golden tests'
//! `benches/lammps_golden.py` does);
//! `vs_lammps run THREADS [STEPS] [frictionless]` runs it here and prints the loop
//! time, particle-steps per second, the peak resident memory of this process and the
//! peak of the bytes it allocated from the scene's construction on.
//!
//! `VS_LAMMPS_GRID=COLUMNSxROWS` (an even number of rows) sets another size of the
//! same packing for both commands, e.g. `1000x1000` for the bench's 1e6-disk variant.

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use dem_core::{Scene, Simulation, dense_periodic_packing};

/// The packing's columns and rows: 232 x 200, or `VS_LAMMPS_GRID`.
fn grid() -> (usize, usize) {
    let Ok(g) = std::env::var("VS_LAMMPS_GRID") else {
        return (232, 200);
    };
    let parsed = g
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)));
    match parsed {
        Some((nx, ny)) if nx > 0 && ny > 0 && ny % 2 == 0 => (nx, ny),
        _ => panic!("VS_LAMMPS_GRID={g:?}: expected COLUMNSxROWS with an even number of rows"),
    }
}

fn scene(frictional: bool) -> Scene {
    let (nx, ny) = grid();
    dense_periodic_packing(nx, ny, 0.0, frictional)
}

fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn write_data(path: &str) -> Result<(), dem_core::io::lammps::LammpsError> {
    use dem_core::io::lammps::{DataFile, Density};
    let s = scene(true);
    let [x0, x1] = s.periodic.x.expect("periodic in x");
    let [y0, y1] = s.periodic.y.expect("periodic in y");
    // The density of a ball of each disk's mass.
    let rho: Vec<f64> = s
        .radii
        .iter()
        .map(|r| 0.75 * s.material.density * s.material.thickness / r)
        .collect();
    let (nx, ny) = grid();
    let title = format!("granhet vs_lammps scene: {nx} x {ny} periodic hexagonal disks");
    DataFile {
        title: &title,
        positions: &s.positions,
        radii: &s.radii,
        density: Density::PerAtom(&rho),
        bounds: [[x0, x1], [y0, y1]],
        velocities: None,
        spins: None,
    }
    .write(std::path::Path::new(path))
}

fn run(threads: usize, steps: u64, frictional: bool) {
    // This thread steps the simulation as one of the pool's threads (as the granhet
    // command does), so parallel passes are joined by work stealing.
    // As the `granhet` command does: freed large blocks go back to the system.
    // SAFETY: called once from main, before the thread pool or any other thread.
    #[allow(unsafe_code)]
    unsafe {
        dem_core::memory::map_large_blocks();
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .use_current_thread()
        .build_global()
        .expect("one global pool");
    let baseline = peak_rss_bytes().unwrap_or(0);
    let heap_before = counting_alloc::reset_peak();
    let mut sim = Simulation::new(scene(frictional)).expect("valid scene");
    let n = sim.len();
    let start = std::time::Instant::now();
    sim.run(steps).expect("stable run");
    let secs = start.elapsed().as_secs_f64();
    let rss = peak_rss_bytes().unwrap_or(0);
    let heap = counting_alloc::peak() - heap_before;
    let st = sim.stats();
    // Translational kinetic energy, J, with the mean of the two half-step velocities
    // around the last step approximated by the last half step (as LAMMPS's `ke`).
    let ke: f64 = sim
        .velocities()
        .iter()
        .zip(sim.masses())
        .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1]))
        .sum();
    println!(
        "granhet threads={threads} n={n} steps={steps} loop_s={secs:.4} \
         particle_steps_per_s={:.4e} peak_rss_bytes={rss} baseline_rss_bytes={baseline} \
         peak_heap_bytes={heap} \
         contacts_per_particle={:.3} sliding_fraction={:.4} rebuilds={} kinetic_energy_j={ke:.6e}",
        n as f64 * steps as f64 / secs,
        2.0 * st.contacts as f64 / n as f64,
        st.sliding as f64 / st.contacts.max(1) as f64,
        sim.rebuilds()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("data") => {
            let path = args.get(2).expect("usage: vs_lammps data FILE");
            write_data(path).expect("data file written");
        }
        Some("run") => {
            let threads = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
            let steps = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
            let frictional = args.get(4).is_none_or(|s| s != "frictionless");
            run(threads, steps, frictional);
        }
        _ => {
            eprintln!("usage: vs_lammps data FILE | vs_lammps run THREADS [STEPS] [frictionless]");
            std::process::exit(2);
        }
    }
}
