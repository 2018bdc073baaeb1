//! Specimens that cannot be made are errors before any step, naming the parameter.

use dem_core::protocol::{Biaxial, BiaxialConfig, ProtocolError, SpecimenKind};

#[test]
fn a_hexagonal_box_that_holds_no_site_is_an_error() {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.kind = SpecimenKind::Hexagonal;
    cfg.specimen.perturbation = 0.5;
    // Wide enough for one disk (2 r = 0.01 m) but not for a perturbed site, which
    // needs 2 (r + 0.5 r) = 0.015 m.
    cfg.specimen.width = 0.012;
    cfg.specimen.height = 0.5;
    match Biaxial::new(cfg) {
        Err(ProtocolError::InvalidParameter { field, reason, .. }) => {
            assert_eq!(field, "specimen.width");
            assert!(reason.contains("no hexagonal site"), "{reason}");
        }
        Err(other) => panic!("expected an invalid width, got {other}"),
        Ok(_) => panic!("a specimen without disks was accepted"),
    }
}

#[test]
fn a_fully_vacant_lattice_is_an_error() {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.kind = SpecimenKind::Hexagonal;
    // One site fits (2 r = 0.01 m across), left vacant with probability one half.
    cfg.specimen.width = 0.012;
    cfg.specimen.height = 0.012;
    cfg.specimen.vacancies = 0.5;
    let (mut placed, mut refused) = (0, 0);
    for seed in 0..20 {
        cfg.seed = seed;
        match Biaxial::new(cfg.clone()) {
            Ok(b) => {
                assert_eq!(b.simulation().len(), 1);
                placed += 1;
            }
            Err(ProtocolError::InvalidParameter { field, .. }) => {
                assert_eq!(field, "specimen.width");
                refused += 1;
            }
            Err(other) => panic!("seed {seed}: {other}"),
        }
    }
    // The seeds are fixed, so these counts are too; both cases must occur.
    assert!(
        placed > 0 && refused > 0,
        "placed {placed}, refused {refused}"
    );
}
