//! Normal impact under SPEC Eq. 2 with `ks = 0` and no damping, disk–disk and
//! disk–wall, against the Hertz solution of SPEC section 7:
//! `K = kn sqrt(R*)`, `delta_max = (5 m* v0^2 / (4 K))^(2/5)`,
//! `t_c = 2.943275 delta_max / v0`, restitution 1.

mod common;

use common::R;
use dem_core::validation::{NormalImpact, normal_impact};

fn impact(wall: bool, factor: f64, offset: f64) -> NormalImpact {
    normal_impact(wall, factor, offset, R).unwrap()
}

fn check(wall: bool) {
    let r = impact(wall, 0.2, 0.0);
    let e_delta = (r.delta_max - r.expected_delta).abs() / r.expected_delta;
    let e_time = (r.contact_time - r.expected_time).abs() / r.expected_time;
    eprintln!(
        "wall={wall}: delta_max error {e_delta:.2e}, contact time error {e_time:.2e}, e = {:.6}, {} steps in contact",
        r.restitution, r.steps_in_contact
    );
    // Tolerances of the DEM-core issue at the default time-step factor.
    assert!(
        e_delta < 5e-3,
        "delta_max {} vs {}",
        r.delta_max,
        r.expected_delta
    );
    assert!(
        e_time < 5e-3,
        "t_c {} vs {}",
        r.contact_time,
        r.expected_time
    );
    assert!(
        (r.restitution - 1.0).abs() < 1e-3,
        "restitution {}",
        r.restitution
    );
}

#[test]
fn disk_disk_impact_matches_hertz() {
    check(false);
}

#[test]
fn disk_wall_impact_matches_hertz() {
    check(true);
}

#[test]
fn impact_errors_shrink_with_the_time_step() {
    let coarse = impact(false, 0.4, 0.0);
    let fine = impact(false, 0.1, 0.0);
    let err = |r: &NormalImpact| (r.contact_time - r.expected_time).abs() / r.expected_time;
    assert!(
        err(&fine) < err(&coarse),
        "{} !< {}",
        err(&fine),
        err(&coarse)
    );
}

#[test]
fn impact_far_from_the_origin_matches_impact_at_the_origin() {
    // Coordinates of 1e6 m keep ~1e-10 m of absolute precision (f64 spacing at 1e6 is
    // 1.2e-10); against an overlap of 2e-4 m that is 1e-6 relative per operation, and a
    // few hundred steps accumulate well under 1e-4.
    for wall in [false, true] {
        let near = impact(wall, 0.2, 0.0);
        let far = impact(wall, 0.2, 1e6);
        assert!((far.delta_max - near.delta_max).abs() < 1e-4 * near.delta_max);
        assert!((far.contact_time - near.contact_time).abs() < 1e-4 * near.contact_time);
        assert!((far.restitution - near.restitution).abs() < 1e-4);
    }
}
