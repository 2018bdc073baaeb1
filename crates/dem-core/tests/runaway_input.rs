//! Scenes that would exhaust the memory or run for ever are refused before anything
//! is allocated or stepped, with an error naming the limit's key, what the scene
//! implies and what to change.

use dem_core::io::{IoError, parse_scene, read_scene_text};
use dem_core::protocol::{Biaxial, BiaxialConfig, ProtocolError, SpecimenKind};

fn limit_of(cfg: &BiaxialConfig) -> (&'static str, String) {
    match cfg.validate() {
        Err(e @ ProtocolError::Limit { field, .. }) => (field, e.to_string()),
        other => panic!("{other:?}"),
    }
}

#[test]
fn scenes_beyond_the_particle_limit_are_refused_before_allocation() {
    // The 1e9 m box: about 1e22 disks (it aborted on a 19 TB allocation).
    let mut c = BiaxialConfig::default();
    c.specimen.width = 1e9;
    c.specimen.height = 1e9;
    let (field, msg) = limit_of(&c);
    assert_eq!(field, "specimen.max_particles");
    assert!(msg.contains("1.070e22") && msg.contains("bytes"), "{msg}");
    // The same through a scene file: the error names the key.
    match parse_scene("[specimen]\nwidth = 1e9\nheight = 1e9\n", "big.toml") {
        Err(IoError::Scene { key, .. }) => {
            assert_eq!(key.as_deref(), Some("specimen.max_particles"))
        }
        other => panic!("{other:?}"),
    }
    // A hexagonal lattice whose site count would wrap `usize` arithmetic.
    let mut h = BiaxialConfig::default();
    h.specimen.kind = SpecimenKind::Hexagonal;
    h.specimen.width = 1e12;
    h.specimen.height = 1e12;
    assert_eq!(limit_of(&h).0, "specimen.max_particles");
    // A polydisperse fill whose smallest disk is tiny.
    let mut p = BiaxialConfig::default();
    p.specimen.radius_min = 1e-7;
    assert_eq!(limit_of(&p).0, "specimen.max_particles");
    // The limit is raisable: the paper's box passes at its default and is refused
    // below its 7,166 disks.
    let mut paper = BiaxialConfig::default();
    paper.validate().unwrap();
    paper.specimen.max_particles = 7000;
    assert_eq!(limit_of(&paper).0, "specimen.max_particles");
    // A placement grid of tiny cells.
    let mut g = BiaxialConfig::default();
    g.specimen.initial_radius_factor = 1e-6;
    assert_eq!(limit_of(&g).0, "specimen.initial_radius_factor");
}

#[test]
fn output_lists_and_intervals_are_bounded() {
    let mut c = BiaxialConfig::default();
    c.output.snapshot_strains = (0..10_001).map(|k| k as f64 * 1e-5).collect();
    assert_eq!(limit_of(&c).0, "output.snapshot_strains");
    let mut c = BiaxialConfig::default();
    c.output.checkpoint_interval = 1;
    match c.validate() {
        Err(ProtocolError::InvalidParameter { field, .. }) => {
            assert_eq!(field, "output.checkpoint_interval")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
#[cfg(unix)]
fn a_scene_file_of_unbounded_size_is_refused() {
    // /dev/zero never ends; the reader stops at its limit.
    match read_scene_text(std::path::Path::new("/dev/zero")) {
        Err(e @ IoError::Scene { .. }) => assert!(e.to_string().contains("MiB"), "{e}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_shearing_too_slow_to_end_is_refused_before_the_consolidation() {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.1;
    cfg.specimen.height = 0.15;
    cfg.test.strain_rate = Some(1e-12);
    cfg.validate().unwrap();
    let mut b = Biaxial::new(cfg).unwrap();
    let e = loop {
        match b.advance() {
            Ok(_) => assert!(!b.is_done()),
            Err(e) => break e,
        }
    };
    match &e {
        ProtocolError::Limit { field, message } => {
            assert_eq!(*field, "test.max_shear_steps");
            assert!(
                message.contains("needs about") && message.contains("1.000e-12"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    // It failed when the consolidation began, not after running into a budget.
    assert_eq!(b.phase(), dem_core::protocol::Phase::Consolidate);
}
