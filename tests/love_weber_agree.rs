//! The two Love–Weber stresses of a region agree when they weight the particles the
//! same way: the engine's (`Simulation::love_weber_stress`, the `interior_*` columns
//! of a run, area-weighted) and hetero-analysis's on the same contacts with
//! `Weighting::Area`; with the centre rule they differ by the particles the edges
//! cut.

use granhet::analysis::{
    Contacts, Region, Weighting, love_weber_stress, love_weber_stress_weighted,
};
use granhet::dem::Partner;
use granhet::dem::protocol::{Biaxial, BiaxialConfig, Phase};

#[test]
fn engine_and_analysis_love_weber_agree_with_area_weighting() {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.1;
    cfg.specimen.height = 0.15;
    let mut b = Biaxial::new(cfg).unwrap();
    while b.phase() != Phase::Shear {
        b.advance().unwrap();
    }
    let sim = b.simulation();
    let (pos, radii) = (sim.positions(), sim.radii());
    let contacts = sim.contacts();
    let (mut pairs, mut points, mut forces) = (vec![], vec![], vec![]);
    let (mut wp, mut wpts, mut wf) = (vec![], vec![], vec![]);
    for c in &contacts {
        match c.j {
            Partner::Particle(j) => {
                pairs.push([c.i as usize, j as usize]);
                points.push(c.point);
                forces.push(c.force);
            }
            Partner::Wall(_) => {
                wp.push(c.i as usize);
                wpts.push(c.point);
                wf.push(c.force);
            }
        }
    }
    let view = Contacts::new(&pairs, &points, &forces).with_walls(&wp, &wpts, &wf);
    // A rectangle that cuts disks on every side.
    let rect = [0.0213, 0.0317, 0.0789, 0.1166];
    let engine = sim.love_weber_stress(rect).unwrap();
    let region = Region::Rect {
        min: [rect[0], rect[1]],
        max: [rect[2], rect[3]],
    };
    let area = love_weber_stress_weighted(&pos, &radii, &view, &region, 1.0, Weighting::Area)
        .unwrap()
        .tensor;
    let scale = engine.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 1e4, "a loaded packing: {engine:?}");
    for a in 0..2 {
        for c in 0..2 {
            // The same sum in another order: round-off only.
            assert!(
                (engine[a][c] - area[a][c]).abs() <= 1e-12 * scale,
                "[{a}][{c}]: engine {} against {}",
                engine[a][c],
                area[a][c]
            );
        }
    }
    // The centre rule counts the cut disks whole or not at all: another answer, by
    // the share of the region's edges (0.4 % here on sigma_yy).
    let centre = love_weber_stress(&pos, &view, &region, 1.0).unwrap().tensor;
    let diff = (centre[1][1] - engine[1][1]).abs() / engine[1][1].abs();
    assert!(
        diff > 1e-3,
        "centre rule {} against {}",
        centre[1][1],
        engine[1][1]
    );
    let same = love_weber_stress_weighted(&pos, &radii, &view, &region, 1.0, Weighting::Centre)
        .unwrap()
        .tensor;
    assert_eq!(same, centre);
}
