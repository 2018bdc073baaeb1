//! Roofline of the engine's step: this machine's memory bandwidth and peak
//! double-precision rates against the bytes and flops of one particle-step, and the
//! step's measured cost.
//!
//! ```text
//! cargo build --release -p dem-core --example roofline
//! target/release/examples/roofline                      # all of it (about a minute)
//! target/release/examples/roofline machine [MiB]        # bandwidth sweep and peaks
//! target/release/examples/roofline engine N STEPS       # the step, 1 and 2 threads
//! ```
//!
//! - Bandwidth: STREAM's copy (`c = a`, written `c = a + 0.0` so the compiler keeps
//!   its own loop instead of calling `memcpy`, which may use non-temporal stores) and
//!   triad (`a = b + s c`) over three arrays of `MiB` each (a sweep from 1 MiB to the
//!   largest, 1024 by default), best of 7, on 1 and 2 threads (rayon, one contiguous
//!   chunk per thread). Bytes are counted as STREAM counts them: 16 per element for
//!   copy, 24 for triad, without write-allocate (ordinary stores first read the line
//!   they write, so the memory traffic is 3/2 and 4/3 of the figure).
//! - Peaks: independent `f64::mul_add` chains, 16 vector registers of them, compiled
//!   for AVX-512 (or AVX2, 12 registers) when the processor has it, as the engine
//!   picks its contact kernel; an FMA counts 2 flops. Also the throughput of vector
//!   square roots and divisions, which the contact law needs 7 of per pair.
//! - The step: the frictional dense periodic packing of `benches/scaling.sh` (Eq. 2
//!   with rotation, fixed step 1e-6 s, no damping), each step timed; steps that
//!   rebuilt the lists are left out, and the cost is the best mean over windows of 10
//!   steps (each window holds one time-step check, as every run does).
//! - The count: bytes and flops per particle-step from the passes of `Engine::step`
//!   and `dt_scan` (crates/dem-core/src/engine.rs) and `pair_lanes`
//!   (contact/lanes.rs), as functions of the measured pairs per particle; see
//!   [`Count`] and docs/performance.md ("Roofline").

use std::hint::black_box;
use std::time::Instant;

use dem_core::{Simulation, dense_periodic_packing};
use rayon::prelude::*;

const MIB: usize = 1 << 20;
const REPS: usize = 7;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

// ---------------------------------------------------------------- bandwidth

#[inline(always)]
fn copy_kernel(c: &mut [f64], a: &[f64]) {
    for (c, a) in c.iter_mut().zip(a) {
        *c = *a + 0.0;
    }
}

#[inline(always)]
fn triad_kernel(a: &mut [f64], b: &[f64], c: &[f64], s: f64) {
    for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
        *a = *b + s * *c;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn copy_avx512(c: &mut [f64], a: &[f64]) {
    copy_kernel(c, a)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn triad_avx512(a: &mut [f64], b: &[f64], c: &[f64], s: f64) {
    triad_kernel(a, b, c, s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn copy_avx2(c: &mut [f64], a: &[f64]) {
    copy_kernel(c, a)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn triad_avx2(a: &mut [f64], b: &[f64], c: &[f64], s: f64) {
    triad_kernel(a, b, c, s)
}

/// `unsafe` only calls functions compiled for instructions the processor may lack,
/// right after asking it whether it has them (as the engine's kernels do).
#[allow(unsafe_code)]
fn copy(c: &mut [f64], a: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked on the line above.
            return unsafe { copy_avx512(c, a) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked on the line above.
            return unsafe { copy_avx2(c, a) };
        }
    }
    copy_kernel(c, a)
}

#[allow(unsafe_code)]
fn triad(a: &mut [f64], b: &[f64], c: &[f64], s: f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked on the line above.
            return unsafe { triad_avx512(a, b, c, s) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked on the line above.
            return unsafe { triad_avx2(a, b, c, s) };
        }
    }
    triad_kernel(a, b, c, s)
}

/// Best copy and triad rates, GB/s (1e9 bytes), STREAM's byte counts, over three
/// arrays of `mib` MiB on `threads` threads. Small arrays repeat the kernel inside
/// each thread's chunk so that a timing lasts about 0.1 s or more.
fn stream(mib: usize, threads: usize) -> (f64, f64) {
    let n = mib * MIB / 8;
    let p = pool(threads);
    let chunk = n.div_ceil(threads);
    let (mut a, mut b, mut c) = (vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]);
    // Touch every page on the threads that will stream it.
    p.install(|| {
        a.par_chunks_mut(chunk).for_each(|x| x.fill(1.0));
        b.par_chunks_mut(chunk).for_each(|x| x.fill(2.0));
        c.par_chunks_mut(chunk).for_each(|x| x.fill(0.5));
    });
    let inner = (1024 / mib).max(1);
    let (mut best_copy, mut best_triad) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..REPS {
        let t = Instant::now();
        p.install(|| {
            c.par_chunks_mut(chunk)
                .zip(a.par_chunks(chunk))
                .for_each(|(c, a)| {
                    for _ in 0..inner {
                        copy(black_box(&mut *c), black_box(a));
                    }
                })
        });
        best_copy = best_copy.min(t.elapsed().as_secs_f64() / inner as f64);
        let t = Instant::now();
        p.install(|| {
            a.par_chunks_mut(chunk)
                .zip(b.par_chunks(chunk))
                .zip(c.par_chunks(chunk))
                .for_each(|((a, b), c)| {
                    for _ in 0..inner {
                        triad(black_box(&mut *a), black_box(b), black_box(c), 3.0);
                    }
                })
        });
        best_triad = best_triad.min(t.elapsed().as_secs_f64() / inner as f64);
    }
    black_box((&a, &b, &c));
    (
        16.0 * n as f64 / best_copy * 1e-9,
        24.0 * n as f64 / best_triad * 1e-9,
    )
}

// ---------------------------------------------------------------- peaks

/// `iters` rounds of one `mul_add` on each of `N` independent accumulators; the
/// values converge to `a / (1 - m)` and never overflow or go subnormal.
#[inline(always)]
fn fma_chains<const N: usize>(iters: u64, m: f64, a: f64) -> f64 {
    let mut acc = [0.0f64; N];
    for (k, x) in acc.iter_mut().enumerate() {
        *x = black_box(k as f64 * 1e-3);
    }
    for _ in 0..iters {
        for x in acc.iter_mut() {
            *x = x.mul_add(m, a);
        }
    }
    acc.iter().sum()
}

/// `iters` rounds of a square root (after one multiplication) on each of `N`
/// accumulators: `x -> sqrt(c x)` converges to `c`.
#[inline(always)]
fn sqrt_chains<const N: usize>(iters: u64, c: f64) -> f64 {
    let mut acc = [0.0f64; N];
    for (k, x) in acc.iter_mut().enumerate() {
        *x = black_box(1.0 + k as f64 * 1e-3);
    }
    for _ in 0..iters {
        for x in acc.iter_mut() {
            *x = (*x * c).sqrt();
        }
    }
    acc.iter().sum()
}

/// `iters` rounds of a division on each of `N` accumulators: `x -> c / x` alternates
/// between two values.
#[inline(always)]
fn div_chains<const N: usize>(iters: u64, c: f64) -> f64 {
    let mut acc = [0.0f64; N];
    for (k, x) in acc.iter_mut().enumerate() {
        *x = black_box(1.0 + k as f64 * 1e-3);
    }
    for _ in 0..iters {
        for x in acc.iter_mut() {
            *x = c / *x;
        }
    }
    acc.iter().sum()
}

/// Accumulators per kernel: 16 registers of 8 lanes (AVX-512 has 32), 8 of 4 (AVX2
/// has 16), 12 of 2 otherwise; FMA latency is 4 cycles on two ports, so 8 suffice.
/// With 12 registers of 4 the compiler spilled and reshuffled the accumulators every
/// round (12 FMAs among some 150 instructions, 6.7 GFLOP/s on a Zen 3); with 8 the
/// loop is the 8 FMAs alone.
#[cfg(target_arch = "x86_64")]
const N512: usize = 128;
const N256: usize = 32;
const N128: usize = 24;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn fma_avx512(iters: u64, m: f64, a: f64) -> f64 {
    fma_chains::<N512>(iters, m, a)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_avx2(iters: u64, m: f64, a: f64) -> f64 {
    fma_chains::<N256>(iters, m, a)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn sqrt_avx512(iters: u64, c: f64) -> f64 {
    sqrt_chains::<N512>(iters, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn div_avx512(iters: u64, c: f64) -> f64 {
    div_chains::<N512>(iters, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sqrt_avx2(iters: u64, c: f64) -> f64 {
    sqrt_chains::<N256>(iters, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn div_avx2(iters: u64, c: f64) -> f64 {
    div_chains::<N256>(iters, c)
}

#[derive(Clone, Copy, PartialEq)]
enum Op {
    Fma,
    Sqrt,
    Div,
}

/// Runs `op` over `iters` rounds at the widest vector width the processor has;
/// returns the operations done (an FMA counts once here) and the width's name.
#[allow(unsafe_code)]
fn chains(op: Op, iters: u64) -> (f64, &'static str) {
    let (m, a) = (black_box(0.999_999), black_box(1e-6));
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F (which implies FMA), checked above.
            let r = unsafe {
                match op {
                    Op::Fma => fma_avx512(iters, m, a),
                    Op::Sqrt => sqrt_avx512(iters, a + 1.0),
                    Op::Div => div_avx512(iters, a + 1.0),
                }
            };
            black_box(r);
            return ((iters * N512 as u64) as f64, "AVX-512");
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor has AVX2 and FMA, checked on the line above.
            let r = unsafe {
                match op {
                    Op::Fma => fma_avx2(iters, m, a),
                    Op::Sqrt => sqrt_avx2(iters, a + 1.0),
                    Op::Div => div_avx2(iters, a + 1.0),
                }
            };
            black_box(r);
            return ((iters * N256 as u64) as f64, "AVX2");
        }
    }
    let r = match op {
        Op::Fma => fma_chains::<N128>(iters, m, a),
        Op::Sqrt => sqrt_chains::<N128>(iters, a + 1.0),
        Op::Div => div_chains::<N128>(iters, a + 1.0),
    };
    black_box(r);
    ((iters * N128 as u64) as f64, "SSE2")
}

/// Best rate of `op` on `threads` threads, in 1e9 operations per second (each thread
/// runs its own chains), best of 7 timings of about 0.2 s.
fn peak(op: Op, threads: usize) -> (f64, &'static str) {
    let iters: u64 = match op {
        Op::Fma => 4_000_000,
        Op::Sqrt | Op::Div => 200_000,
    };
    let p = pool(threads);
    let mut best = 0.0f64;
    let mut width = "";
    for _ in 0..REPS {
        let t = Instant::now();
        let done: Vec<(f64, &'static str)> = p.install(|| {
            (0..threads)
                .into_par_iter()
                .map(|_| chains(op, iters))
                .collect()
        });
        let secs = t.elapsed().as_secs_f64();
        width = done[0].1;
        best = best.max(done.iter().map(|d| d.0).sum::<f64>() / secs * 1e-9);
    }
    (best, width)
}

// ---------------------------------------------------------------- the count

/// Bytes and flops of one particle-step of the frictional scene (`FrictionSpin`, no
/// viscous damping, lane kernel, fixed step, no walls, no damping flow), counted from
/// the source for `p` pairs per particle. Bytes: every array a pass touches is read
/// (and written) from memory once per pass, nothing kept in cache between passes,
/// and within a pass each particle's data moves once (the Morton order keeps a
/// pair's two disks near each other); STREAM's convention, no write-allocate. Flops:
/// +, -, *, / and sqrt as written in the source (one each; the compiler's common
/// subexpressions, e.g. `0.5 * delta` twice, are counted twice), comparisons,
/// selects, min, max, abs and negation not counted.
struct Count {
    p: f64,
}

impl Count {
    /// Pair pass (`pair_chunk_generic`): per particle, the gathered pos 16, vel 16,
    /// radius 8, spin 8 read; per pair, ij 8, shift 1, history 16 read, the pair's
    /// force and torques 32 and its history 16 written.
    fn pair_bytes(&self) -> (f64, f64) {
        (48.0 + 25.0 * self.p, 48.0 * self.p)
    }
    /// Gather and integration: per particle the gather's offsets 4 and ranges 4,
    /// inv_mass 8, inv_inertia 8, ref_pos 16 read, pos 16, vel 16, spin 8, angle 8
    /// read and written; per pair its one gather entry 4 (its j side; its i side is a
    /// range) and its force slot 32 read.
    fn integration_bytes(&self) -> (f64, f64) {
        (88.0 + 36.0 * self.p, 48.0)
    }
    /// The time-step check of `dt_scan`, every 10th step: per particle inv_mass 8,
    /// the gather's offsets 4 and ranges 4, vel 16, the gathered pos 16 and radius 8;
    /// per pair its gather entry 4, ij 8, shift 1; all read, divided by 10.
    fn scan_bytes(&self) -> (f64, f64) {
        ((56.0 + 13.0 * self.p) / 10.0, 0.0)
    }
    /// `pair_lanes`: 74 per pair (3 sqrt, 4 divisions, 42 multiplications, 25 +/-),
    /// the four scaled products of the Coulomb cap computed in every lane; the lane
    /// fill adds 4 (`x + 0.0`, `x + s`) and the chunk's normal-force sum 1.
    fn pair_flops(&self) -> f64 {
        79.0 * self.p
    }
    /// `net_force` 3 per gather entry (2 per pair) and 5; the integration 37
    /// translational and 22 rotational (4 divisions, 1 sqrt in all).
    fn integration_flops(&self) -> f64 {
        64.0 + 6.0 * self.p
    }
    /// `dt_scan`: 24 per pair (each pair's stiffness computed once in its chunk; the
    /// few pairs across two chunks twice, not counted), 8 per particle, divided by 10.
    fn scan_flops(&self) -> f64 {
        (8.0 + 24.0 * self.p) / 10.0
    }
    fn bytes(&self) -> f64 {
        let t = [
            self.pair_bytes(),
            self.integration_bytes(),
            self.scan_bytes(),
        ];
        t.iter().map(|(r, w)| r + w).sum()
    }
    fn flops(&self) -> f64 {
        self.pair_flops() + self.integration_flops() + self.scan_flops()
    }
}

// ---------------------------------------------------------------- the step

struct StepRun {
    n: usize,
    pairs_per_particle: f64,
    state_bytes: usize,
    /// Best mean over windows of 10 steps without a rebuild, ns per particle-step.
    best_ns: f64,
    /// Mean over all timed steps without a rebuild.
    mean_ns: f64,
    timed: usize,
}

/// Times `steps` steps (after one, which builds the lists) of the frictional dense
/// packing of about `n` disks on `threads` threads.
fn engine(n: usize, steps: usize, threads: usize) -> StepRun {
    let side = (n as f64).sqrt().round() as usize;
    let side = side + side % 2;
    let p = pool(threads);
    p.install(|| {
        let scene = dense_periodic_packing(side, side, 0.0, true);
        let n = scene.positions.len();
        let mut sim = Simulation::new(scene).expect("valid scene");
        sim.step().expect("first step");
        // Per step: seconds, and whether it rebuilt the lists.
        let mut times = Vec::with_capacity(steps);
        for _ in 0..steps {
            let before = sim.rebuilds();
            let t = Instant::now();
            sim.step().expect("stable step");
            times.push((t.elapsed().as_secs_f64(), sim.rebuilds() != before));
        }
        let clean: Vec<f64> = times.iter().filter(|t| !t.1).map(|t| t.0).collect();
        // Windows of 10 steps aligned with the time-step checks (steps 10, 20, ...);
        // the first timed step is step 1.
        let mut best = f64::INFINITY;
        for w in times[9.min(times.len())..].chunks_exact(10) {
            if w.iter().all(|t| !t.1) {
                best = best.min(w.iter().map(|t| t.0).sum::<f64>() / 10.0);
            }
        }
        let per = |s: f64| s / n as f64 * 1e9;
        StepRun {
            n,
            pairs_per_particle: sim.pair_count() as f64 / n as f64,
            state_bytes: sim.heap_bytes(),
            best_ns: per(best),
            mean_ns: per(clean.iter().sum::<f64>() / clean.len().max(1) as f64),
            timed: clean.len(),
        }
    })
}

// ---------------------------------------------------------------- main

struct Machine {
    /// (MiB per array, threads, copy GB/s, triad GB/s)
    sweep: Vec<(usize, usize, f64, f64)>,
    /// FMA GFLOP/s (2 per FMA), sqrt and division G/s, for 1 and 2 threads.
    fma: [f64; 2],
    sqrt: [f64; 2],
    div: [f64; 2],
}

impl Machine {
    /// Triad GB/s over the smallest swept arrays whose three together hold at least
    /// `bytes` (the largest if none does).
    fn triad_for(&self, bytes: f64, threads: usize) -> (usize, f64) {
        let rows: Vec<_> = self.sweep.iter().filter(|r| r.1 == threads).collect();
        let row = rows
            .iter()
            .find(|r| 3.0 * (r.0 * MIB) as f64 >= bytes)
            .or(rows.last())
            .expect("a sweep");
        (row.0, row.3)
    }
}

fn machine(largest_mib: usize) -> Machine {
    println!("== memory bandwidth (STREAM byte counts, no write-allocate), best of {REPS}");
    println!(
        "{:>10} {:>8} {:>10} {:>10}",
        "MiB/array", "threads", "copy GB/s", "triad GB/s"
    );
    let mut sizes: Vec<usize> = [1, 4, 16, 64, 256]
        .into_iter()
        .filter(|&s| s < largest_mib)
        .collect();
    sizes.push(largest_mib);
    let mut sweep = Vec::new();
    for &mib in &sizes {
        for threads in [1, 2] {
            let (c, t) = stream(mib, threads);
            println!("{mib:>10} {threads:>8} {c:>10.1} {t:>10.1}");
            sweep.push((mib, threads, c, t));
        }
    }
    println!("== peak rates, best of {REPS}");
    let mut m = Machine {
        sweep,
        fma: [0.0; 2],
        sqrt: [0.0; 2],
        div: [0.0; 2],
    };
    for (k, threads) in [1usize, 2].into_iter().enumerate() {
        let (fma, width) = peak(Op::Fma, threads);
        let (sq, _) = peak(Op::Sqrt, threads);
        let (dv, _) = peak(Op::Div, threads);
        m.fma[k] = 2.0 * fma;
        m.sqrt[k] = sq;
        m.div[k] = dv;
        println!(
            "threads {threads} ({width}): FMA {:.1} GFLOP/s, sqrt {sq:.2} G/s, division {dv:.2} G/s",
            2.0 * fma
        );
    }
    m
}

fn roofline(m: &Machine, runs: &[(usize, StepRun)]) {
    println!("== roofline");
    for (threads, r) in runs {
        let c = Count {
            p: r.pairs_per_particle,
        };
        let (bytes, flops) = (c.bytes(), c.flops());
        let t = threads - 1;
        let (mib, bw) = m.triad_for(r.state_bytes as f64, *threads);
        let (_, bw_dram) = m.triad_for(f64::INFINITY, *threads);
        let bound_mem = bytes / bw; // ns, as B / (GB/s)
        let bound_flops = flops / m.fma[t];
        let bound = bound_mem.max(bound_flops);
        println!(
            "n {} threads {threads}: {:.2} pairs/particle, state {:.0} MB; per particle-step \
             pair pass {:.0}+{:.0} B, integration {:.0}+{:.0} B, dt check {:.1} B: {bytes:.0} B; \
             flops {:.0}+{:.0}+{:.1} = {flops:.0}; intensity {:.3} flop/B",
            r.n,
            r.pairs_per_particle,
            r.state_bytes as f64 * 1e-6,
            c.pair_bytes().0,
            c.pair_bytes().1,
            c.integration_bytes().0,
            c.integration_bytes().1,
            c.scan_bytes().0,
            c.pair_flops(),
            c.integration_flops(),
            c.scan_flops(),
            flops / bytes,
        );
        println!(
            "  measured {:.1} ns/particle-step (best 10-step window; mean {:.1} over {} steps): \
             {:.1} GB/s, {:.2} GFLOP/s",
            r.best_ns,
            r.mean_ns,
            r.timed,
            bytes / r.best_ns,
            flops / r.best_ns
        );
        println!(
            "  bound: memory {bound_mem:.1} ns (triad {bw:.1} GB/s at 3 x {mib} MiB; \
             {:.1} ns at the largest arrays), flops {bound_flops:.2} ns ({:.1} GFLOP/s): \
             the step runs at {:.0} % of its roofline",
            bytes / bw_dram,
            m.fma[t],
            100.0 * bound / r.best_ns
        );
    }
}

fn main() {
    // As the `granhet` command and the benchmarks do (the step's per-chunk result
    // vectors of a large scene are mapped blocks then).
    // SAFETY: called once from main, before any other thread exists.
    #[allow(unsafe_code)]
    unsafe {
        dem_core::memory::map_large_blocks();
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg =
        |k: usize, default: usize| args.get(k).and_then(|s| s.parse().ok()).unwrap_or(default);
    let mode = args.first().map_or("all", |s| s.as_str());
    let m = match mode {
        "machine" | "all" => Some(machine(arg(1, 1024))),
        _ => None,
    };
    let sizes: Vec<(usize, usize)> = match mode {
        "engine" => vec![(arg(1, 1_000_000), arg(2, 60))],
        "all" => vec![(100_000, 600), (1_000_000, 60)],
        _ => Vec::new(),
    };
    let mut runs = Vec::new();
    for (n, steps) in sizes {
        println!("== step, frictional dense periodic packing, about {n} disks, {steps} steps");
        for threads in [1, 2] {
            let r = engine(n, steps, threads);
            println!(
                "threads {threads}: n {}, {:.2} pairs/particle, best {:.1} ns/particle-step, \
                 mean {:.1} over {} steps without a rebuild",
                r.n, r.pairs_per_particle, r.best_ns, r.mean_ns, r.timed
            );
            runs.push((threads, r));
        }
    }
    match &m {
        Some(m) => roofline(m, &runs),
        None => {
            for (threads, r) in &runs {
                let c = Count {
                    p: r.pairs_per_particle,
                };
                println!(
                    "threads {threads}: {:.0} B and {:.0} flops per particle-step counted: \
                     {:.1} GB/s, {:.2} GFLOP/s achieved",
                    c.bytes(),
                    c.flops(),
                    c.bytes() / r.best_ns,
                    c.flops() / r.best_ns
                );
            }
        }
    }
}
