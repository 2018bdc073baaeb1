//! The README's Rust example: a small biaxial test through the engine, then the
//! heterogeneous degrees of its specimen at the start of shearing.
//!
//! ```sh
//! cargo run --release --example quick_biaxial
//! ```

use granhet::analysis::{Boundary, HeterogeneityParams, heterogeneity};
use granhet::dem::protocol::{BOTTOM, Biaxial, BiaxialConfig, LEFT, Phase, RIGHT, TOP};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg = BiaxialConfig::default(); // the paper's preset
    cfg.specimen.width = 0.15;
    cfg.specimen.height = 0.225;
    cfg.test.final_strain = 0.05;
    let mut test = Biaxial::new(cfg)?;
    let mut peak = 0.0f64;
    loop {
        let step = test.advance()?;
        if step.phase_changed && test.phase() == Phase::Shear {
            let sim = test.simulation();
            let w = sim.walls();
            let box_ = Boundary::Box {
                min: [w[LEFT].point[0], w[BOTTOM].point[1]],
                max: [w[RIGHT].point[0], w[TOP].point[1]],
            };
            let het = heterogeneity(
                &sim.positions(),
                &sim.radii(),
                &box_,
                &HeterogeneityParams::default(),
            )?;
            println!(
                "{} disks, mean h_r {:.3}, h_t {:.3}",
                sim.len(),
                het.mean_h_r,
                het.mean_h_t
            );
        }
        if test.phase() == Phase::Shear {
            peak = peak.max(test.deviator());
        }
        if step.done {
            break;
        }
    }
    println!(
        "peak q {:.1} kPa by {:.1} % axial strain",
        peak / 1e3,
        100.0 * test.axial_strain()
    );
    Ok(())
}
