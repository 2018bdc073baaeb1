//! TOML scenes and output paths: bad input is a typed error naming the key and its
//! line, found before any work; the examples parse; nothing is overwritten without
//! `force`.

use dem_core::io::{self, IoError, RunWriter, parse_scene, scene_to_toml};
use dem_core::protocol::{BiaxialConfig, ProtocolError};

fn scene_err(text: &str) -> (Option<usize>, Option<String>, String) {
    match parse_scene(text, "test.toml") {
        Err(IoError::Scene {
            line, key, message, ..
        }) => (line, key, message),
        other => panic!("expected a scene error, got {other:?}"),
    }
}

#[test]
fn unknown_key_names_key_and_line() {
    let (line, _, msg) = scene_err("seed = 3\n\n[material]\nkn = 5e9\nfrcition = 0.3\n");
    assert_eq!(line, Some(5));
    assert!(msg.contains("frcition"), "{msg}");
}

#[test]
fn wrong_type_names_key_and_line() {
    let (line, key, msg) = scene_err("[test]\nconfining_stress = \"high\"\n");
    assert_eq!(line, Some(2));
    assert_eq!(key.as_deref(), Some("test.confining_stress"));
    assert!(msg.contains("invalid type"), "{msg}");
}

#[test]
fn malformed_toml_names_line() {
    let (line, _, _) = scene_err("seed = 1\n[specimen\nwidth = 1\n");
    assert_eq!(line, Some(2));
}

#[test]
fn out_of_range_values_name_key_and_line() {
    for (text, key, line) in [
        ("[material]\nkn = -5e9\n", "material.kn", 2),
        (
            "\n[test]\nconfining_stress = nan\n",
            "test.confining_stress",
            3,
        ),
        ("[specimen]\nporosity = 0.05\n", "specimen.porosity", 2),
        (
            "[specimen]\nwidth = 0.008\nradius_max = 0.005\n",
            "specimen.radius_max",
            3,
        ),
        (
            "[output]\nsnapshot_strains = [0.02, 0.01]\n",
            "output.snapshot_strains",
            2,
        ),
        (
            "[specimen]\ninitial_radius_factor = 0.9\n",
            "specimen.initial_radius_factor",
            2,
        ),
    ] {
        let (l, k, msg) = scene_err(text);
        assert_eq!(k.as_deref(), Some(key), "{text}: {msg}");
        assert_eq!(l, Some(line), "{text}: {msg}");
    }
}

#[test]
fn unreachable_porosity_is_named() {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.porosity = 0.09;
    match cfg.validate() {
        Err(ProtocolError::InvalidParameter { field, reason, .. }) => {
            assert_eq!(field, "specimen.porosity");
            assert!(reason.contains("cannot be reached"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn examples_parse_and_scenes_round_trip() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut seeds = Vec::new();
    for name in [
        "specimen_a",
        "specimen_b",
        "specimen_c",
        "specimen_d",
        "small",
        "rigid_limit",
    ] {
        let cfg = io::load_scene(&dir.join(format!("{name}.toml"))).unwrap();
        if name.starts_with("specimen") {
            // The paper's specimens differ only in their seeds.
            let mut same = cfg.clone();
            same.seed = 1;
            assert_eq!(same, BiaxialConfig::default(), "{name}");
            seeds.push(cfg.seed);
        }
        let back = parse_scene(&scene_to_toml(&cfg), "round trip").unwrap();
        assert_eq!(back, cfg);
    }
    assert_eq!(seeds, vec![1, 2, 3, 4]);
    // The rigid limit is the paper preset at thickness d.
    let rigid = io::load_scene(&dir.join("rigid_limit.toml")).unwrap();
    let mut paper = BiaxialConfig::default();
    paper.material.solid.thickness = 0.01;
    assert_eq!(rigid, paper);
    // The default's TOML text, strain-rate option absent, parses to the default.
    let d = BiaxialConfig::default();
    assert_eq!(parse_scene(&scene_to_toml(&d), "default").unwrap(), d);
}

#[test]
fn outputs_are_not_overwritten_and_bad_paths_fail_first() {
    let dir = std::env::temp_dir().join(format!("granhet-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("x.h5");
    std::fs::write(&path, b"keep me").unwrap();
    let cfg = BiaxialConfig::default();
    match io::start(cfg.clone(), &path, false) {
        Err(IoError::Exists { path: p }) => assert!(p.ends_with("x.h5")),
        other => panic!("{other:?}"),
    }
    assert_eq!(std::fs::read(&path).unwrap(), b"keep me");
    // With force the writer takes the place (the old file is replaced at the end).
    let w = RunWriter::create(&path, "seed = 1\n", 1, true).unwrap();
    assert!(w.partial().exists());
    // While it lives, nobody else writes there, not even with force, nor resumes it.
    for e in [
        RunWriter::create(&path, "seed = 2\n", 2, true).unwrap_err(),
        RunWriter::resume(&path).unwrap_err(),
    ] {
        match &e {
            IoError::Locked { pid: Some(p), .. } => assert_eq!(*p, std::process::id()),
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("pid"), "{e}");
    }
    drop(w);
    // A place that cannot work is an error before any work, naming what is wrong.
    let no_dir = dir.join("no-such-dir").join("y.h5");
    let cases = [
        (no_dir, "does not exist"),
        (dir.join("run.xdmf"), "sidecar"),
        (dir.join("RUN.XDMF"), "sidecar"),
        (dir.join("run.h5.part"), ".part"),
        (dir.clone(), "directory"),
    ];
    for (bad, what) in cases {
        match io::start(cfg.clone(), &bad, true) {
            Err(e @ IoError::BadOutput { .. }) => assert!(e.to_string().contains(what), "{e}"),
            other => panic!("{bad:?}: {other:?}"),
        }
        assert!(!io::partial_path(&bad).exists());
    }
    #[cfg(unix)]
    {
        let link = dir.join("dangling.h5");
        std::os::unix::fs::symlink(dir.join("nothing-here"), &link).unwrap();
        match io::start(cfg.clone(), &link, true) {
            Err(e @ IoError::BadOutput { .. }) => assert!(e.to_string().contains("link"), "{e}"),
            other => panic!("{other:?}"),
        }
    }
    // Resuming a file without checkpoints, or a complete run, is a clear error.
    match RunWriter::resume(&path) {
        Err(IoError::NoCheckpoint { .. }) => {}
        other => panic!("{other:?}"),
    }
    std::fs::remove_file(io::partial_path(&path)).unwrap();
    match RunWriter::resume(&path) {
        Err(IoError::Complete { .. }) => {}
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_existing_sidecar_is_not_overwritten_without_force() {
    // The completed run writes `<stem>.xdmf` next to its file: a file of that name is
    // refused up front like the output itself, before any work.
    let dir = std::env::temp_dir().join(format!("granhet-sidecar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("z.h5");
    let sidecar = dir.join("z.xdmf");
    std::fs::write(&sidecar, b"keep me").unwrap();
    match io::start(BiaxialConfig::default(), &path, false) {
        Err(IoError::Exists { path: p }) => assert!(p.ends_with("z.xdmf"), "{p}"),
        other => panic!("{other:?}"),
    }
    assert!(!io::partial_path(&path).exists());
    assert_eq!(std::fs::read(&sidecar).unwrap(), b"keep me");
    // With force the writer takes the place.
    let w = RunWriter::create(&path, "seed = 1\n", 1, true).unwrap();
    assert!(w.partial().exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `[material]` reads the scene's `Material` and `Damping` side by side and
/// `[test]` its `TestConfig`, each beside its preset-controlled keys (serde
/// `flatten`, whose errors carry the table's span): their errors still name the key
/// and its line, and list the keys the table takes.
#[test]
fn material_errors_name_key_and_line() {
    let (line, key, msg) = scene_err("seed = 3\n\n[material]\nkn = 5e9\nfrcition = 0.3\n");
    assert_eq!((line, key.as_deref()), (Some(5), Some("material.frcition")));
    for expected in [
        "`friction`",
        "`local_damping`",
        "`rolling`",
        "`time_step_factor`",
    ] {
        assert!(msg.contains(expected), "{msg}");
    }
    let (line, key, msg) = scene_err("[material]\nkn = 5e9\nlocal_damping = \"x\"\n");
    assert_eq!(
        (line, key.as_deref()),
        (Some(3), Some("material.local_damping"))
    );
    assert!(msg.contains("expected f64"), "{msg}");
    let (line, key, _) = scene_err("[material]\nkn = 5e9\n[material.rolling]\nstiffnes = 1e6\n");
    assert_eq!((line, key.as_deref()), (Some(3), Some("material.rolling")));
    let (line, key, _) = scene_err("[material]\ntime_step_factor = nan\n");
    assert_eq!(
        (line, key.as_deref()),
        (Some(2), Some("material.time_step_factor"))
    );
    // `[test]` reads its struct flattened too, beside the preset-controlled keys.
    let (line, key, msg) = scene_err("[test]\nfinal_strain = 0.1\nfinal_strian = 0.1\n");
    assert_eq!((line, key.as_deref()), (Some(3), Some("test.final_strian")));
    for expected in ["`final_strain`", "`inertial_number`", "`strain_rate`"] {
        assert!(msg.contains(expected), "{msg}");
    }
    let (line, key, _) = scene_err("[test]\n\ninertial_number = nan\n");
    assert_eq!(
        (line, key.as_deref()),
        (Some(3), Some("test.inertial_number"))
    );
    let (line, key, _) = scene_err("[test]\nconsolidation_inertial_number = \"slow\"\n");
    assert_eq!(
        (line, key.as_deref()),
        (Some(2), Some("test.consolidation_inertial_number"))
    );
    // With two bad keys the first in the file is named, with its own message.
    let (line, key, msg) = scene_err("[test]\nzz = 1\naa = 2\n");
    assert_eq!((line, key.as_deref()), (Some(2), Some("test.zz")));
    assert!(msg.contains("`zz`"), "{msg}");
    // A misspelled table is the error itself, not its first key.
    let (line, key, msg) = scene_err("seed = 1\n[materail]\nkn = 5e9\n");
    assert_eq!((line, key.as_deref()), (Some(2), Some("materail")));
    assert!(msg.contains("`materail`"), "{msg}");
    // A damping ratio under Hertz is refused by its key, not by the scene's field.
    let (line, key, _) = scene_err("[material]\n\nnormal_damping_ratio = 0.1\n");
    assert_eq!(
        (line, key.as_deref()),
        (Some(3), Some("material.normal_damping_ratio"))
    );
}
