//! 2D disk DEM engine: Hertzian contacts with tangential history after SPEC Eq. 2
//! (the LAMMPS `gran/hertz/history` form), rigid walls and periodic sides, a Verlet
//! list built with parry's `Bvh`, and deterministic parallel stepping with rayon.
//!
//! ```
//! use dem_core::{Scene, Simulation, Wall, Damping};
//! let mut scene = Scene::new(vec![[0.0, 0.0049]], vec![0.005]);
//! scene.walls.push(Wall::new([0.0, 0.0], [0.0, 1.0]));
//! scene.damping = Damping::none();
//! let mut sim = Simulation::new(scene).unwrap();
//! sim.run(100).unwrap();
//! assert!(sim.velocities()[0][1] > 0.0); // pushed off the floor
//! ```

mod contact;
pub mod control;
mod engine;
mod error;
mod geometry;
pub mod io;
pub mod memory;
pub mod protocol;
pub mod rng;
pub mod scene;
mod sim;
mod state;
pub mod validation;

pub use engine::{Contact, ListState};
pub use error::{DemError, Partner, Result};
pub use scene::{
    ContactConvention, ContactModel, Damping, DampingKeys, Limits, Material, Neighbor, Periodic,
    Physics, RollingResistance, Scene, TimeStep, Wall, dense_periodic_packing, hexagonal_lattice,
    periodic_hex_packing, perturb,
};
pub use sim::{ContactLaw, PackingSummary, SimState, Simulation};
pub use state::{EnergyBalance, StepStats, WallState};
