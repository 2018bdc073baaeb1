//! Energy conservation and bookkeeping on a dense periodic packing (SPEC section 7).

mod common;

use common::{dense_periodic, max_energy_error};
use dem_core::{Damping, Material, Simulation, TimeStep};

/// 20 x 20 disks at spacing 0.0099 m (1e-4 m overlaps, every disk with six
/// contacts), random displacements up to 5e-5 m and speeds up to 0.05 m/s: a dense
/// packing vibrating about its lattice, its contacts persistent.
fn packing() -> dem_core::Scene {
    dense_periodic(20, 20, 0.0099, 5e-5, 0.05, 11)
}

/// The same lattice with displacements up to 2e-4 m, larger than the overlaps:
/// contacts open and close all the time, and many slide when there is friction.
fn agitated_packing() -> dem_core::Scene {
    dense_periodic(20, 20, 0.0099, 2e-4, 0.05, 11)
}

#[test]
fn undamped_frictionless_energy_is_conserved_to_second_order() {
    let steps = 10_000;
    let mut coarse = packing();
    coarse.time_step = TimeStep::auto(0.2);
    let e_coarse = max_energy_error(coarse, steps);
    let mut fine = packing();
    fine.time_step = TimeStep::auto(0.1);
    // Twice the steps: the same simulated time at half the step.
    let e_fine = max_energy_error(fine, 2 * steps);
    let ratio = e_coarse / e_fine;
    eprintln!("max |dE|/E: {e_coarse:.3e} at factor 0.2, {e_fine:.3e} at 0.1, ratio {ratio:.2}");
    assert!(
        e_coarse < 1e-3,
        "energy error {e_coarse} at the default factor"
    );
    // Second order: halving dt divides the error by 4; 3..5 allows for the step
    // sequence not halving exactly (it adapts to the overlaps it meets).
    assert!((3.0..5.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn frictional_damped_balance_closes() {
    let mut scene = agitated_packing();
    scene.material = Material::default(); // mu = 0.3, ks = 5e8
    scene.damping = Damping {
        local: 0.7,
        viscous_normal: 0.0,
        ..Damping::default()
    };
    common::track_energy(&mut scene, true);
    let mut sim = Simulation::new(scene).unwrap();
    sim.step().unwrap();
    let e0 = sim.energy().unwrap().total();
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        sim.step().unwrap();
        worst = worst.max((sim.energy().unwrap().total() - e0).abs() / e0);
    }
    let e = sim.energy().unwrap();
    eprintln!("balance error {worst:.3e}; {e:?}");
    // The balance must hold while most of the energy has gone: that is what makes it a
    // test of the dissipation terms.
    assert!(e.dissipated_local_damping > 0.5 * e0, "{e:?}");
    assert!(e.dissipated_friction > 0.0, "{e:?}");
    assert!(
        worst < 1e-3,
        "kinetic + elastic + dissipated drifted by {worst}"
    );
}

/// Balance error of the agitated packing with viscous normal damping only.
fn viscous_balance_error(factor: f64, steps: u64) -> f64 {
    let mut scene = agitated_packing();
    scene.damping = Damping {
        local: 0.0,
        viscous_normal: 2e3,
        ..Damping::default()
    };
    scene.time_step = TimeStep::auto(factor);
    max_energy_error(scene, steps)
}

#[test]
fn viscous_damping_balance_closes_to_second_order() {
    let coarse = viscous_balance_error(0.2, 10_000);
    let fine = viscous_balance_error(0.1, 20_000);
    eprintln!("viscous balance error {coarse:.3e} at 0.2, {fine:.3e} at 0.1");
    // The viscous work uses the velocity the force is computed from; measured here it
    // converges at second order, and contacts opening and closing cost accuracy (the
    // undamped agitated packing alone errs by 9.7e-4 at factor 0.2), hence 2e-3.
    assert!(coarse < 2e-3, "{coarse}");
    assert!((3.0..5.0).contains(&(coarse / fine)), "{coarse} / {fine}");
}

#[test]
fn long_run_energy_drift_stays_bounded() {
    // 5e4 steps: Verlet's energy error oscillates instead of growing.
    let e = max_energy_error(packing(), 50_000);
    eprintln!("max |dE|/E over 5e4 steps: {e:.3e}");
    assert!(e < 1e-3, "{e}");
}
