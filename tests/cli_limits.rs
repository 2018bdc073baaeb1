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
