//! Golden tests against LAMMPS `pair_style gran/hertz/history` (SPEC section 2: Eq. 2
//! is that law without damping). The data in `tests/data/lammps/` (see its README) were
//! written once by `benches/lammps_golden.py` and run by LAMMPS 29 Sep 2021 - Update 2:
//! two dense periodic packings of 224 disks with initial overlaps, velocities and
//! spins, 500 steps of 5e-6 s, frictionless (`xmu 0`) and frictional (`xmu 0.3`), the
//! dumps holding steps 0 and 500. Each test reads step 0 of the dump as its scene, runs
//! granhet on it with the coefficients of the LAMMPS input (no damping, the same fixed
//! step, the same masses and moments of inertia) and compares step 500.
//!
//! The measure of agreement is the largest error of a disk's displacement over the run
//! divided by the largest displacement, `max_i |u_i - u_i^L| / max_i |u_i^L|`: it
//! measures the error of the dynamics, whatever the coordinates' origin (an error
//! relative to the coordinates themselves, about 0.1 m here, would be 200 times
//! looser, the disks having moved at most 5e-4 m) and whatever the box. Velocities
//! and spins at step 500 are compared the same way, against their largest values.
//! Tolerance 1e-9: the two codes evaluate the same formulas with operations in other
//! orders (LAMMPS's normal is `del / r`, its masses `4/3 pi r^3 rho`, its force sums run
//! in its neighbour-list order), so they agree to rounding amplified by 500 steps of
//! contact dynamics: measured 2.9e-13 (frictionless) and 3.9e-13 (frictional, LAMMPS
//! convention) on the displacements, below 8e-13 on velocities and spins (each test
//! prints its figures).

use std::path::{Path, PathBuf};

use dem_core::io::lammps::{DumpFrame, read_dump};
use dem_core::{
    ContactConvention, Damping, Material, Periodic, Physics, Scene, Simulation, TimeStep,
};

/// Tolerance of every agreement with LAMMPS (see the module comment).
const TOLERANCE: f64 = 1e-9;
/// granhet's material of the data (the LAMMPS files carry it as ball densities).
const DENSITY: f64 = 2650.0;
const THICKNESS: f64 = 1.0;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/lammps")
        .join(name)
}

/// What the LAMMPS input of a case sets: `pair_style gran/hertz/history kn kt gamma_n
/// gamma_t xmu dampflag`, `timestep`, `run`.
struct Input {
    kn: f64,
    kt: f64,
    xmu: f64,
    dt: f64,
    steps: u64,
}

fn input(name: &str) -> Input {
    let text = std::fs::read_to_string(data(&format!("{name}.in"))).unwrap();
    let words = |key: &str| -> Vec<f64> {
        let line = text
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("{name}.in has no `{key}` line"));
        line[key.len()..]
            .split_whitespace()
            .map(|w| w.parse().unwrap())
            .collect()
    };
    let pair = words("pair_style gran/hertz/history");
    assert_eq!(pair.len(), 6);
    assert_eq!(
        [pair[2], pair[3]],
        [0.0, 0.0],
        "no damping: granhet's scene has none"
    );
    Input {
        kn: pair[0],
        kt: pair[1],
        xmu: pair[4],
        dt: words("timestep")[0],
        steps: words("run")[0] as u64,
    }
}

fn column<'a>(frame: &'a DumpFrame, name: &str) -> &'a [f64] {
    &frame
        .columns
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("the dump has no `{name}` column"))
        .1
}

/// The largest of |a_i - b_i| over the largest |b_i|.
fn relative(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let norm = |v: [f64; 2]| v[0].hypot(v[1]);
    let err = a
        .iter()
        .zip(b)
        .map(|(p, q)| norm([p[0] - q[0], p[1] - q[1]]))
        .fold(0.0, f64::max);
    err / b.iter().map(|&q| norm(q)).fold(0.0, f64::max)
}

/// Agreement of granhet with the LAMMPS dump of case `name` under `convention`:
/// displacements, velocities and spins at the last frame, each as in the module
/// comment.
struct Agreement {
    displacement: f64,
    velocity: f64,
    spin: f64,
    /// granhet's final positions, unwrapped, by id.
    positions: Vec<[f64; 2]>,
}

fn run(name: &str, convention: ContactConvention, track_energy: bool) -> Agreement {
    let inp = input(name);
    let frames = read_dump(&data(&format!("{name}.dump"))).unwrap();
    assert_eq!(frames.len(), 2);
    let (start, end) = (&frames[0], &frames[1]);
    assert_eq!((start.timestep, end.timestep), (0, inp.steps));
    assert_eq!(start.ids, (1..=start.ids.len() as u64).collect::<Vec<_>>());
    assert_eq!(end.ids, start.ids);
    let material = Material {
        kn: inp.kn,
        ks: inp.kt,
        friction: inp.xmu,
        wall_friction: 0.0,
        density: DENSITY,
        thickness: THICKNESS,
        contact_convention: convention,
        ..Material::default()
    };
    // The same masses: LAMMPS's ball of the data file's density is the disk to rounding.
    for (m, &r) in column(start, "mass").iter().zip(&start.radii) {
        assert!(
            (m - material.mass(r)).abs() <= 4.0 * f64::EPSILON * m,
            "{m}"
        );
    }
    let [bx, by, _] = start.bounds;
    let scene = Scene {
        positions: start.positions.clone(),
        radii: start.radii.clone(),
        velocities: start.velocities.clone().unwrap(),
        spins: column(start, "omegaz").to_vec(),
        material,
        damping: Damping::none(),
        time_step: TimeStep::Fixed(inp.dt),
        periodic: Periodic {
            x: Some(bx),
            y: Some(by),
        },
        ..Scene::default()
    };
    let physics = Physics {
        track_energy,
        ..scene.physics()
    };
    let scene = Scene {
        physics: Some(physics),
        ..scene
    };
    let mut sim = Simulation::new(scene).unwrap();
    assert_eq!(sim.physics().friction, inp.xmu > 0.0);
    let x0 = sim.unwrapped_positions();
    let mut sliding = 0;
    for _ in 0..inp.steps {
        sim.step().unwrap();
        sliding = sliding.max(sim.stats().sliding);
    }
    let x1 = sim.unwrapped_positions();
    let contacts = sim.stats().contacts;
    // LAMMPS dumps v_500 and w_500; granhet holds the half steps around them, whose mean
    // they are at a constant step.
    let (v_before, w_before) = (sim.velocities(), sim.spins());
    sim.step().unwrap();
    let (v_after, w_after) = (sim.velocities(), sim.spins());
    let mean = |a: f64, b: f64| 0.5 * (a + b);
    let v: Vec<[f64; 2]> = v_before
        .iter()
        .zip(&v_after)
        .map(|(a, b)| [mean(a[0], b[0]), mean(a[1], b[1])])
        .collect();
    let w: Vec<[f64; 2]> = w_before
        .iter()
        .zip(&w_after)
        .map(|(a, b)| [mean(*a, *b), 0.0])
        .collect();
    // Displacements: granhet's unwrapped; LAMMPS's wrapped, so by the nearest image
    // (every disk moves far less than half the box).
    let len = [bx[1] - bx[0], by[1] - by[0]];
    let nearest = |d: f64, l: f64| d - l * (d / l).round();
    let u: Vec<[f64; 2]> = x0
        .iter()
        .zip(&x1)
        .map(|(a, b)| [b[0] - a[0], b[1] - a[1]])
        .collect();
    let u_lammps: Vec<[f64; 2]> = start
        .positions
        .iter()
        .zip(&end.positions)
        .map(|(a, b)| [nearest(b[0] - a[0], len[0]), nearest(b[1] - a[1], len[1])])
        .collect();
    let w_lammps: Vec<[f64; 2]> = column(end, "omegaz").iter().map(|&w| [w, 0.0]).collect();
    let agreement = Agreement {
        displacement: relative(&u, &u_lammps),
        velocity: relative(&v, end.velocities.as_deref().unwrap()),
        spin: relative(&w, &w_lammps),
        positions: x1,
    };
    eprintln!(
        "{name}, {convention:?} convention: displacement {:.2e}, velocity {:.2e}, spin {:.2e} \
         (relative to the largest of each); {contacts} contacts at the end, up to {sliding} \
         sliding at once",
        agreement.displacement, agreement.velocity, agreement.spin
    );
    agreement
}

fn assert_agrees(a: &Agreement) {
    assert!(
        a.displacement < TOLERANCE,
        "displacements {:e}",
        a.displacement
    );
    assert!(a.velocity < TOLERANCE, "velocities {:e}", a.velocity);
    assert!(a.spin < TOLERANCE, "spins {:e}", a.spin);
}

/// Frictionless contacts are the same under both conventions: granhet's default
/// agrees with LAMMPS to rounding.
#[test]
fn frictionless_packing_matches_lammps() {
    let a = run("frictionless", ContactConvention::Granhet, false);
    assert_agrees(&a);
    let b = run("frictionless", ContactConvention::Lammps, false);
    assert_eq!(a.positions, b.positions);
}

/// With friction the LAMMPS convention (full radii as lever arms, no history
/// increment at the first evaluation) agrees with LAMMPS to rounding.
#[test]
fn frictional_packing_matches_lammps_under_its_convention() {
    assert_agrees(&run("frictional", ContactConvention::Lammps, false));
}

/// The scalar kernel (taken when energy is tracked) and the lanes implement the LAMMPS
/// convention to the same bits over the whole run.
#[test]
fn lammps_convention_gives_the_same_bits_in_the_scalar_and_lane_kernels() {
    let lanes = run("frictional", ContactConvention::Lammps, false);
    let scalar = run("frictional", ContactConvention::Lammps, true);
    assert_eq!(lanes.positions, scalar.positions);
}

/// granhet's default convention is another model of the lever arms (the contact
/// point, `r - delta/2`) and of the first evaluation's history (an increment of the
/// initial tangential velocities over one step), not an error: it departs from LAMMPS
/// by far more than rounding, measured 2.3e-2 of the largest displacement (6e-5 of the
/// box length), and stays a small departure, not a different run.
#[test]
fn frictional_packing_departs_from_lammps_under_the_default_convention() {
    let a = run("frictional", ContactConvention::Granhet, false);
    assert!(a.displacement > 1e-4, "{:e}", a.displacement);
    assert!(a.displacement < 1e-1, "{:e}", a.displacement);
}

/// The convention is part of a simulation's state: a run rebuilt from its state
/// (in memory, and through the named arrays of a checkpoint) continues under it to
/// the bits of an uninterrupted run. The default convention adds no dataset, so the
/// checkpoints of every other run are unchanged.
#[test]
fn lammps_convention_survives_a_checkpoint() {
    use dem_core::io::state::{from_arrays, to_arrays};
    let scene = |convention| {
        let inp = input("frictional");
        let start = &read_dump(&data("frictional.dump")).unwrap()[0];
        let [bx, by, _] = start.bounds;
        Scene {
            positions: start.positions.clone(),
            radii: start.radii.clone(),
            velocities: start.velocities.clone().unwrap(),
            spins: column(start, "omegaz").to_vec(),
            material: Material {
                kn: inp.kn,
                ks: inp.kt,
                friction: inp.xmu,
                contact_convention: convention,
                ..Material::default()
            },
            damping: Damping::none(),
            time_step: TimeStep::Fixed(inp.dt),
            periodic: Periodic {
                x: Some(bx),
                y: Some(by),
            },
            ..Scene::default()
        }
    };
    let mut whole = Simulation::new(scene(ContactConvention::Lammps)).unwrap();
    whole.run(300).unwrap();
    let mut first = Simulation::new(scene(ContactConvention::Lammps)).unwrap();
    first.run(100).unwrap();
    let state = first.state();
    assert_eq!(state.contact_convention, ContactConvention::Lammps);
    // Through a checkpoint's arrays (a protocol state carrying this simulation).
    let mut protocol = dem_core::protocol::Biaxial::new(Default::default())
        .unwrap()
        .state();
    protocol.sim = state;
    let arrays = to_arrays(&protocol);
    assert!(arrays.iter().any(|a| a.name == "contact_convention"));
    let map = arrays
        .into_iter()
        .map(|a| (a.name.to_string(), a.values))
        .collect();
    let back = from_arrays(map).unwrap().sim;
    assert_eq!(back, protocol.sim);
    let mut resumed = Simulation::from_state(back).unwrap();
    resumed.run(200).unwrap();
    assert_eq!(resumed.state(), whole.state());
    // The default writes no dataset for it and reads back as the default.
    let mut default = Simulation::new(scene(ContactConvention::Granhet)).unwrap();
    default.run(10).unwrap();
    protocol.sim = default.state();
    let arrays = to_arrays(&protocol);
    assert!(arrays.iter().all(|a| a.name != "contact_convention"));
    let map = arrays
        .into_iter()
        .map(|a| (a.name.to_string(), a.values))
        .collect();
    assert_eq!(
        from_arrays(map).unwrap().sim.contact_convention,
        ContactConvention::Granhet
    );
}
