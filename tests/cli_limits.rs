//! The `granhet` command refuses runaway arguments and scenes with a message naming
//! what to change, before it allocates or runs anything.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_granhet");

fn refused(args: &[&str]) -> String {
    let o = Command::new(BIN).args(args).output().unwrap();
    assert!(!o.status.success(), "{args:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn runaway_arguments_are_refused_with_what_to_pass() {
    let e = refused(&["--threads", "100000", "demo"]);
    assert!(
        e.contains("--threads 100000") && e.contains("at most 1024"),
        "{e}"
    );
    let e = refused(&["demo", "--particles", "1000000000000"]);
    assert!(e.contains("--particles") && e.contains("GB"), "{e}");
    let e = refused(&["demo", "--particles", "0"]);
    assert!(e.contains("--particles 0"), "{e}");
    let dir = std::env::temp_dir().join(format!("granhet-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("huge.toml");
    std::fs::write(&scene, "[specimen]\nwidth = 1e9\nheight = 1e9\n").unwrap();
    let out = dir.join("huge.h5");
    let e = refused(&["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(e.contains("specimen.max_particles"), "{e}");
    assert!(!out.exists() && !dir.join("huge.h5.part").exists());
    #[cfg(unix)]
    {
        let e = refused(&["run", "/dev/zero", "-o", out.to_str().unwrap()]);
        assert!(e.contains("MiB"), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_confining_stress_meant_in_kpa_is_warned_of_and_printed_as_given() {
    let dir = std::env::temp_dir().join(format!("granhet-kpa-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("soft.h5");
    let o = Command::new(BIN)
        .args(["biaxial", "-o", out.to_str().unwrap(), "--force"])
        .args([
            "--set",
            "test.confining_stress=300",
            "--set",
            "specimen.width=0.05",
        ])
        .args([
            "--set",
            "specimen.height=0.075",
            "--set",
            "test.final_strain=0.002",
        ])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("warning: test.confining_stress = 300 Pa is below 1 kPa"),
        "{e}"
    );
    // Not "confining 0 kPa".
    assert!(e.contains("confining 0.3 kPa"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
