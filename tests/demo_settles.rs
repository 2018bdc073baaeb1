//! The demo scene settles: after the disks have landed and come to rest the floor
//! carries their whole weight (the side walls are smooth), and the energy balance
//! closes against the work of gravity.

use granhet::demo::{DemoParams, run_demo};

#[test]
fn floor_carries_the_weight_once_the_packing_is_at_rest() {
    let p = DemoParams {
        particles: 300,
        seed: 3,
        max_steps: 200_000,
    };
    let r = run_demo(&p, |_| {}).unwrap();
    assert!(r.unbalanced_ratio < 1e-3, "not at rest: {r:?}");
    // At an unbalanced-force ratio of 1e-3 the residual accelerations are a fraction
    // of a percent of the contact forces; 1 % bounds their effect on the floor.
    assert!(
        (r.floor_force / r.weight - 1.0).abs() < 1e-2,
        "floor {} N vs weight {} N",
        r.floor_force,
        r.weight
    );
    // The balance holds through the impacts and the settling (measured 3.4e-4 of the
    // work of gravity over the first 2e4 steps, shrinking 3.4x at half the step).
    assert!(r.balance_error.abs() < 1e-3, "{:?}", r.energy);
    assert!(
        r.coordination > 3.0,
        "a settled 2D packing has z > 3: {}",
        r.coordination
    );
}
