//! Memory footprint and throughput of the engine on the dense periodic packing of the
//! step bench: bytes per particle held by the state and contact lists, peak resident
//! memory per particle (VmHWM of this process, Linux), the peak of the bytes allocated
//! on the heap (counted by this example's allocator: what RSS holds beyond it is the
//! process itself and the allocator's free lists), pairs per particle, and
//! particle-steps per second over a run.
//!
//! `cargo run --release -p dem-core --example footprint -- 100000 frictional 200`

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use dem_core::{Simulation, dense_periodic_packing};

fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let frictional = args.get(2).is_none_or(|s| s != "frictionless");
    let steps: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(200);
    let side = (n as f64).sqrt().round() as usize;
    let side = side + side % 2;
    // This thread steps the simulation: as one of the pool's threads its parallel
    // passes are joined by work stealing instead of each waking the pool.
    // As the `granhet` command does: freed large blocks go back to the system.
    // SAFETY: called once from main, before the thread pool or any other thread.
    #[allow(unsafe_code)]
    unsafe {
        dem_core::memory::map_large_blocks();
    }
    rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global()
        .expect("one global pool");
    let rss_before = peak_rss_bytes().unwrap_or(0);
    let heap_before = counting_alloc::reset_peak();
    let scene = dense_periodic_packing(side, side, 0.0, frictional);
    let n = scene.positions.len();
    let mut sim = Simulation::new(scene).expect("valid scene");
    let start = std::time::Instant::now();
    sim.run(steps).expect("stable run");
    let secs = start.elapsed().as_secs_f64();
    let rss = peak_rss_bytes().unwrap_or(0);
    println!(
        "n {n}  {}  threads {}",
        if frictional {
            "frictional"
        } else {
            "frictionless"
        },
        rayon::current_num_threads()
    );
    println!(
        "pairs/particle {:.2}  contacts/particle {:.2}  list builds {}",
        sim.pair_count() as f64 / n as f64,
        2.0 * sim.stats().contacts as f64 / n as f64,
        sim.rebuilds()
    );
    println!(
        "state+lists {:.0} B/particle  peak RSS {:.0} B/particle (process total {:.1} MiB, before the scene {:.1} MiB)",
        sim.heap_bytes() as f64 / n as f64,
        rss as f64 / n as f64,
        rss as f64 / 1048576.0,
        rss_before as f64 / 1048576.0
    );
    println!(
        "peak heap {:.0} B/particle (allocated from the scene's construction on)",
        (counting_alloc::peak() - heap_before) as f64 / n as f64
    );
    println!(
        "{steps} steps in {secs:.3} s: {:.3e} particle-steps/s",
        n as f64 * steps as f64 / secs
    );
}
