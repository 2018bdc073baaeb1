//! A kill during a checkpoint write leaves a group without its completion marker
//! (written last). Resume falls back to the last complete checkpoint, removes the cut
//! group, continues numbering from there, and ends bitwise equal to an uninterrupted
//! run; readers list only complete checkpoints.

mod common;

use common::bits;
use dem_core::io::{RunFile, RunWriter, partial_path, scene_to_toml};
use dem_core::protocol::{Biaxial, BiaxialConfig, Phase};

fn small() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.15;
    cfg.specimen.height = 0.225;
    cfg.test.final_strain = 0.01;
    cfg
}

#[test]
fn a_checkpoint_cut_short_is_skipped_on_resume() {
    let cfg = small();
    let dir = std::env::temp_dir().join(format!("granhet-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.h5");
    let mut run = Biaxial::new(cfg.clone()).unwrap();
    let mut w = RunWriter::create(&path, &scene_to_toml(&cfg), cfg.seed, true).unwrap();
    while run.phase() != Phase::Consolidate {
        run.advance().unwrap();
    }
    w.checkpoint(&run.state()).unwrap();
    for _ in 0..200 {
        run.advance().unwrap();
    }
    w.checkpoint(&run.state()).unwrap();
    let good = run.state();
    drop(w);
    // What a kill in the middle of the third checkpoint leaves: the group and its
    // first attribute and array, not the rest.
    {
        let f = hdf5::File::open_rw(partial_path(&path)).unwrap();
        let g = f
            .group("checkpoints")
            .unwrap()
            .create_group("000002")
            .unwrap();
        g.new_attr::<i64>()
            .create("step")
            .unwrap()
            .write_scalar(&(good.sim.step as i64 + 100))
            .unwrap();
        g.new_dataset::<f64>()
            .shape([3])
            .create("pos")
            .unwrap()
            .write_raw(&[1.0, 2.0, 3.0])
            .unwrap();
    }
    let before = RunFile::read(&partial_path(&path)).unwrap();
    assert_eq!(
        before.checkpoint_steps.len(),
        2,
        "the cut group is not listed"
    );
    let (mut w2, toml, state) = RunWriter::resume(&path).unwrap();
    assert_eq!(state.sim.step, good.sim.step);
    assert!(
        bits(&state) == bits(&good),
        "resumed from the last complete checkpoint"
    );
    assert_eq!(w2.checkpoints(), 2);
    let stored = dem_core::io::parse_scene(&toml, "stored").unwrap();
    let mut resumed = Biaxial::resume(stored, state).unwrap();
    for _ in 0..100 {
        resumed.advance().unwrap();
        run.advance().unwrap();
    }
    w2.checkpoint(&resumed.state()).unwrap();
    assert_eq!(
        resumed.state(),
        run.state(),
        "bitwise the uninterrupted run"
    );
    let after = RunFile::read(&partial_path(&path)).unwrap();
    assert_eq!(
        after.checkpoint_steps,
        vec![
            before.checkpoint_steps[0],
            before.checkpoint_steps[1],
            run.simulation().step_count()
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
