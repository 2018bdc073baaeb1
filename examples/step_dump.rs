//! The engine stepping a packing read from a LAMMPS dump, timed: the Rust side of
//! `benches/python_speed.py`, which steps the same packing with
//! `pygranhet.Simulation.run` and checks that both end on the same bits. The scene is
//! the one `pygranhet.Simulation(positions, radii, walls=<the dump's box>, dt=DT)`
//! builds, with the binding's defaults (SPEC's material, local damping 0.7).
//!
//! ```sh
//! cargo run --release --example step_dump -- DUMP STEPS DT
//! ```
//!
//! Prints the seconds of the steps and an FNV-1a hash of the final positions' bits.
//! Threads: `RAYON_NUM_THREADS` (the stepping thread is one of the pool's, as in the
//! `granhet` command).

use dem_core::{Damping, Material, Physics, Scene, TimeStep, Wall};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, dump, steps, dt] = args.as_slice() else {
        return Err("usage: step_dump DUMP STEPS DT".into());
    };
    let steps: u64 = steps.parse()?;
    let dt: f64 = dt.parse()?;
    rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global()?;
    let frames = dem_core::io::lammps::read_dump(std::path::Path::new(dump))?;
    let f = frames.last().ok_or("the dump has no frame")?;
    let mut scene = Scene::new(f.positions.clone(), f.radii.clone());
    // The binding's defaults are the engine's: SPEC's material, local damping 0.7.
    scene.material = Material::default();
    scene.damping = Damping::default();
    scene.time_step = TimeStep::Fixed(dt);
    let [[x0, x1], [y0, y1], _] = f.bounds;
    scene.walls = vec![
        Wall::new([x0, 0.0], [1.0, 0.0]),
        Wall::new([x1, 0.0], [-1.0, 0.0]),
        Wall::new([0.0, y0], [0.0, 1.0]),
        Wall::new([0.0, y1], [0.0, -1.0]),
    ];
    let mut physics = Physics::required_by(&scene);
    physics.rotation = true;
    physics.track_energy = false;
    scene.physics = Some(physics);
    scene.seed = 1;
    let mut sim = dem_core::Simulation::new(scene)?;
    let start = std::time::Instant::now();
    sim.run(steps)?;
    let secs = start.elapsed().as_secs_f64();
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for p in sim.positions() {
        for v in p {
            for b in v.to_bits().to_le_bytes() {
                hash ^= u64::from(b);
                hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    println!("seconds {secs:.6}");
    println!("hash {hash:016x}");
    println!("threads {}", rayon::current_num_threads());
    Ok(())
}
