//! Properties of the engine and its files that hold for all inputs, checked with
//! proptest on bounded corpora (the contact kernel's own laws are unit tests in
//! `src/contact/properties.rs`):
//!
//! - scene validation and `Simulation::new` never panic, whatever the values: each
//!   gives a simulation or a typed error, and a simulation they accept steps or stops
//!   with an error;
//! - a scene file (TOML) with any value for any key, unknown keys, missing keys or
//!   garbled text parses to a valid configuration or a typed error, and a
//!   configuration it gives writes and parses back to itself;
//! - raising `specimen.max_particles` never turns a valid scene into an invalid one;
//! - the lane kernel (steps without energy tracking) and the scalar kernel (with it)
//!   give the same trajectories, bit for bit, on arbitrary small scenes;
//! - a checkpoint round trip (named arrays, `Simulation::from_state`, the HDF5 file) is
//!   the identity, and the restored simulation continues bit for bit;
//! - the run-file readers and resume survive arbitrary corruption of real files: every
//!   call returns a result or an error.
//!
//! Every run is deterministic: a fixed seed (`PROPTEST_RNG_SEED` overrides it,
//! `PROPTEST_CASES` overrides every case count, for longer local fuzzing) and no
//! failure files. The case counts keep the file at about 20 s in release on one
//! thread of this machine (each test states its count and time).

mod common;

use std::cell::Cell;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

use common::bits;
use dem_core::io::state::{Values, from_arrays, to_arrays};
use dem_core::io::{
    self, RunFile, RunWriter, SnapshotDetail, apply_sets, checkpoint_dir, parse_scene,
    partial_path, scene_to_toml,
};
use dem_core::protocol::{Accuracy, BiaxialConfig, Phase, ProtocolState, Reference};
use dem_core::{
    ContactConvention, Damping, Limits, Neighbor, Periodic, Physics, Scene, Simulation, TimeStep,
    Wall,
};

/// Seed of every run unless `PROPTEST_RNG_SEED` is set [choice: "granhet" in ASCII].
const SEED: u64 = 0x0067_7261_6e68_6574;

/// A deterministic configuration of `cases` cases, without failure persistence.
fn config(cases: u32) -> Config {
    let env = Config::default();
    Config {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            env.cases
        } else {
            cases
        },
        rng_seed: match env.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            fixed => fixed,
        },
        failure_persistence: None,
        ..env
    }
}

/// Runs `test` on `cases` values of `strategy` (or `PROPTEST_CASES`); panics with the
/// shrunk input on failure. Returns the number of cases run.
fn check<S: Strategy>(
    cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> usize
where
    S::Value: std::fmt::Debug,
{
    let config = config(cases);
    let n = config.cases as usize;
    let mut runner = TestRunner::new(config);
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e}");
    }
    n
}

/// Adds one to a counter cell.
fn bump(c: &Cell<usize>) {
    c.set(c.get() + 1);
}

// ---------------------------------------------------------------------------------
// Arbitrary values.

/// Values at the edges of `f64`: zeros of both signs, NaN, infinities, the smallest
/// normal and subnormal, the largest, and magnitudes whose squares over- or underflow.
const SPECIAL: [f64; 17] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    5e-324,
    f64::MAX,
    -f64::MAX,
    1e-300,
    1e300,
    1e-170,
    1e170,
    -1.0,
    1.0,
    f64::EPSILON,
    -1e-3,
];

/// Any `f64`: a special value, arbitrary bits, or an ordinary number.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(SPECIAL.to_vec()),
        any::<f64>(),
        -1e3..1e3f64,
    ]
}

/// `typical` most of the time, a [`wild`] value `per_mille` times in 1000.
fn or_wild(typical: impl Strategy<Value = f64> + 'static, per_mille: u32) -> BoxedStrategy<f64> {
    if per_mille == 0 {
        typical.boxed()
    } else {
        prop_oneof![1000 - per_mille => typical, per_mille => wild()].boxed()
    }
}

// ---------------------------------------------------------------------------------
// Scene validation.

/// The raw fields of an arbitrary scene (see [`build_scene`]).
#[derive(Debug, Clone)]
struct RawScene {
    positions: Vec<[f64; 2]>,
    radii: Vec<f64>,
    velocities: Vec<[f64; 2]>,
    spins: Vec<f64>,
    material: [f64; 6],
    damping: [f64; 2],
    time_step: (bool, f64, Option<f64>),
    gravity: [f64; 2],
    walls: Vec<[f64; 6]>,
    periodic: [Option<[f64; 2]>; 2],
    physics: Option<[bool; 4]>,
    limits: [f64; 2],
    neighbor: (Option<f64>, u32, u32),
    seed: u64,
}

fn build_scene(r: RawScene) -> Scene {
    // Field by field from the defaults, so that parameters added later keep theirs.
    let mut scene = Scene::new(r.positions, r.radii);
    scene.velocities = r.velocities;
    scene.spins = r.spins;
    let m = &mut scene.material;
    [
        m.kn,
        m.ks,
        m.friction,
        m.wall_friction,
        m.density,
        m.thickness,
    ] = r.material;
    scene.damping = Damping {
        local: r.damping[0],
        viscous_normal: r.damping[1],
        ..Damping::default()
    };
    scene.time_step = if r.time_step.0 {
        TimeStep::Fixed(r.time_step.1)
    } else {
        TimeStep::Auto {
            factor: r.time_step.1,
            reference_pressure: r.time_step.2,
        }
    };
    scene.gravity = r.gravity;
    scene.walls = r
        .walls
        .iter()
        .map(|w| Wall {
            point: [w[0], w[1]],
            normal: [w[2], w[3]],
            velocity: [w[4], w[5]],
        })
        .collect();
    scene.periodic = Periodic {
        x: r.periodic[0],
        y: r.periodic[1],
    };
    scene.physics = r.physics.map(|p| Physics {
        friction: p[0],
        rotation: p[1],
        viscous_damping: p[2],
        rolling: false,
        track_energy: p[3],
    });
    scene.limits = Limits {
        max_overlap_ratio: r.limits[0],
        energy_growth: r.limits[1],
    };
    scene.neighbor = Neighbor {
        skin: r.neighbor.0,
        sort_interval: r.neighbor.1,
        dt_check_interval: r.neighbor.2,
    };
    scene.seed = r.seed;
    scene
}

/// Scenes of up to 8 disks in a 0.1 m box, with walls along its sides or anywhere,
/// periodic sides, every parameter typical except, `w` times in 1000, a [`wild`] one;
/// array lengths that disagree one time in ten.
fn raw_scene(w: u32) -> impl Strategy<Value = RawScene> {
    let f = move |s: std::ops::Range<f64>| or_wild(s, w);
    let pair = move |s: std::ops::Range<f64>| [f(s.clone()), f(s)];
    (0usize..=8, 0usize..10, 0usize..10).prop_flat_map(move |(n, lv, ls)| {
        let len = move |k: usize| {
            if k == 0 {
                n + 1
            } else if k < 4 {
                0
            } else {
                n
            }
        };
        let wall = prop_oneof![
            3 => // One of the box sides: bottom, top, left, right.
            (0usize..4, pair(-0.1..0.1)).prop_map(|(k, v)| {
                let [p, nrm] = [
                    [[0.0, 0.0], [0.0, 1.0]],
                    [[0.0, 0.1], [0.0, -1.0]],
                    [[0.0, 0.0], [1.0, 0.0]],
                    [[0.1, 0.0], [-1.0, 0.0]],
                ][k];
                [p[0], p[1], nrm[0], nrm[1], v[0], v[1]]
            }),
            1 => [
                f(-0.1..0.2),
                f(-0.1..0.2),
                f(-1.0..1.0),
                f(-1.0..1.0),
                f(-0.1..0.1),
                f(-0.1..0.1)
            ],
        ];
        let box_axis = prop_oneof![
            4 => Just(None),
            2 => Just(Some([0.0, 0.1])),
            1 => pair(-0.1..0.3).prop_map(Some),
        ];
        (
            (
                proptest::collection::vec(pair(0.0..0.1), n),
                proptest::collection::vec(f(0.001..0.006), n),
                proptest::collection::vec(pair(-1.0..1.0), len(lv)),
                proptest::collection::vec(f(-100.0..100.0), len(ls)),
            ),
            (
                [
                    f(1e6..1e10),
                    f(0.0..1e9),
                    f(0.0..1.0),
                    f(0.0..1.0),
                    f(100.0..1e4),
                    f(0.01..2.0),
                ],
                [f(0.0..0.99), f(0.0..1.0)],
                (
                    any::<bool>(),
                    prop_oneof![f(0.01..1.0), f(1e-9..1e-7)],
                    proptest::option::of(f(1e3..1e7)),
                ),
                pair(-10.0..10.0),
            ),
            (
                proptest::collection::vec(wall, 0..5),
                [box_axis.clone(), box_axis],
                prop_oneof![3 => Just(None), 1 => any::<[bool; 4]>().prop_map(Some)],
                [f(0.1..2.0), f(0.01..1.0)],
                (
                    proptest::option::of(f(1e-5..2e-3)),
                    prop_oneof![0u32..20, any::<u32>()],
                    prop_oneof![1u32..20, Just(0u32), any::<u32>()],
                ),
                any::<u64>(),
            ),
        )
            .prop_map(
                |(
                    (positions, radii, velocities, spins),
                    (material, damping, time_step, gravity),
                    (walls, periodic, physics, limits, neighbor, seed),
                )| RawScene {
                    positions,
                    radii,
                    velocities,
                    spins,
                    material,
                    damping,
                    time_step,
                    gravity,
                    walls,
                    periodic,
                    physics,
                    limits,
                    neighbor,
                    seed,
                },
            )
    })
}

/// Scenes at four levels of wildness: none, 0.5 %, 3 % and 20 % of the values.
fn any_scene() -> impl Strategy<Value = RawScene> {
    prop_oneof![raw_scene(0), raw_scene(5), raw_scene(30), raw_scene(200)]
}

/// 10,000 cases, about 0.6 s. Validation gives the same answer alone and inside
/// `Simulation::new`; a simulation it accepts takes 20 steps or stops with an error
/// it then repeats, and a step that succeeds leaves finite positions and velocities.
#[test]
fn scene_validation_never_panics() {
    let (accepted, stepped, refused) = (Cell::new(0), Cell::new(0), Cell::new(0));
    let n = check(10_000, any_scene(), |raw| {
        let scene = build_scene(raw);
        let validated = scene.validate();
        match Simulation::new(scene) {
            Err(e) => {
                if let Err(v) = validated {
                    prop_assert_eq!(v, e);
                }
                bump(&refused);
            }
            Ok(mut sim) => {
                prop_assert!(validated.is_ok());
                bump(&accepted);
                for _ in 0..20 {
                    match sim.step() {
                        Ok(()) => {
                            let finite = |v: &[[f64; 2]]| v.iter().flatten().all(|x| x.is_finite());
                            prop_assert!(
                                finite(&sim.positions()) && finite(&sim.velocities()),
                                "a step succeeded with non-finite state at step {}",
                                sim.step_count()
                            );
                        }
                        Err(e) => {
                            prop_assert_eq!(sim.step(), Err(e));
                            break;
                        }
                    }
                }
                bump(&stepped);
            }
        }
        Ok(())
    });
    eprintln!(
        "scenes: {} accepted and stepped, {} refused",
        stepped.get(),
        refused.get()
    );
    // Both sides of validation were reached often.
    assert!(accepted.get() > n / 20 && refused.get() > n / 20);
}

// ---------------------------------------------------------------------------------
// Scene files.

/// The small scene the file properties start from: every key written out, the
/// optional ones included.
fn full_config() -> BiaxialConfig {
    let mut cfg = BiaxialConfig {
        accuracy: Some(Accuracy::Fast),
        ..Default::default()
    };
    cfg.specimen.width = 0.15;
    cfg.specimen.height = 0.225;
    cfg.test.strain_rate = Some(0.5);
    cfg.test.servo_max_speed = Some(0.1);
    cfg.test.interior_margin = Some(0.1);
    cfg
}

/// Dotted paths of every leaf key of a table.
fn leaf_keys(t: &toml::Table, prefix: &[String], out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        let mut path = prefix.to_vec();
        path.push(k.clone());
        match v {
            toml::Value::Table(inner) => leaf_keys(inner, &path, out),
            _ => out.push(path),
        }
    }
}

fn base_table() -> toml::Table {
    toml::from_str(&scene_to_toml(&full_config())).expect("the written scene parses")
}

/// Arbitrary TOML values: integers at the edges of `i64` and of the counters, any
/// float, the words the scene's enumerations use and arbitrary strings, dates, arrays
/// (of numbers, mixed, nested) and tables.
fn toml_value() -> impl Strategy<Value = toml::Value> {
    let int = prop_oneof![
        -3i64..1000,
        prop::sample::select(vec![
            i64::MIN,
            i64::MAX,
            -1,
            1 << 31,
            1 << 32,
            1 << 53,
            1 << 62,
            (1 << 62) + 1,
            999_999,
            10_000_001,
        ]),
        any::<i64>(),
    ];
    let word = prop_oneof![
        prop::sample::select(vec![
            "random",
            "hexagonal",
            "fast",
            "default",
            "accurate",
            "mean_flow",
            "absolute",
            "nan",
            "inf",
            "",
            "1e3",
        ])
        .prop_map(str::to_string),
        ".{0,12}",
        "\\PC{0,6}",
    ];
    let leaf = prop_oneof![
        3 => int.prop_map(toml::Value::Integer),
        3 => wild().prop_map(toml::Value::Float),
        1 => any::<bool>().prop_map(toml::Value::Boolean),
        2 => word.prop_map(toml::Value::String),
        1 => prop::sample::select(vec!["1979-05-27T07:32:00Z", "1979-05-27", "07:32:00"])
            .prop_map(|d| toml::Value::Datetime(d.parse().expect("a TOML date"))),
    ];
    leaf.prop_recursive(2, 12, 4, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..4).prop_map(toml::Value::Array),
            proptest::collection::btree_map("[a-z_]{1,8}", inner, 0..3)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

/// One edit of a scene table.
#[derive(Debug, Clone)]
enum Edit {
    /// Sets the `k`-th leaf key (modulo their number) to a value.
    Set(usize, toml::Value),
    /// Scales the `k`-th leaf key's number (integers: adds to it), keeping its type.
    Nudge(usize, f64, i64),
    /// Removes the `k`-th leaf key.
    Remove(usize),
    /// Adds a key of that name to the `k`-th table (the root is table 0).
    Add(usize, String, toml::Value),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        3 => (any::<usize>(), toml_value()).prop_map(|(k, v)| Edit::Set(k, v)),
        4 => (any::<usize>(), 0.3..3.0f64, -3i64..4).prop_map(|(k, f, d)| Edit::Nudge(k, f, d)),
        1 => any::<usize>().prop_map(Edit::Remove),
        1 => (any::<usize>(), "[a-z_]{1,12}", toml_value())
            .prop_map(|(k, n, v)| Edit::Add(k, n, v)),
    ];
    proptest::collection::vec(edit, 1..6)
}

/// The table at `path` inside `t`, if every step is a table.
fn table_at<'a>(t: &'a mut toml::Table, path: &[String]) -> Option<&'a mut toml::Table> {
    let mut at = t;
    for p in path {
        at = at.get_mut(p)?.as_table_mut()?;
    }
    Some(at)
}

fn apply(table: &mut toml::Table, keys: &[Vec<String>], edits: &[Edit]) {
    let sections = ["", "specimen", "material", "test", "output"];
    for e in edits {
        match e {
            Edit::Set(k, v) => {
                let (last, parent) = keys[k % keys.len()].split_last().expect("a key");
                if let Some(t) = table_at(table, parent) {
                    t.insert(last.clone(), v.clone());
                }
            }
            Edit::Nudge(k, f, d) => {
                let (last, parent) = keys[k % keys.len()].split_last().expect("a key");
                if let Some(v) = table_at(table, parent).and_then(|t| t.get_mut(last)) {
                    match v {
                        toml::Value::Float(x) => *x *= f,
                        toml::Value::Integer(i) => *i = i.saturating_add(*d),
                        _ => {}
                    }
                }
            }
            Edit::Remove(k) => {
                let (last, parent) = keys[k % keys.len()].split_last().expect("a key");
                if let Some(t) = table_at(table, parent) {
                    t.remove(last);
                }
            }
            Edit::Add(k, name, v) => {
                let s = sections[k % sections.len()];
                let path: Vec<String> = if s.is_empty() { vec![] } else { vec![s.into()] };
                if let Some(t) = table_at(table, &path) {
                    t.insert(name.clone(), v.clone());
                }
            }
        }
    }
}

/// A configuration `parse_scene` accepted is valid, and its written form parses back
/// to it.
fn accepted_scene_round_trips(cfg: &BiaxialConfig) -> Result<(), TestCaseError> {
    prop_assert!(cfg.validate().is_ok());
    let again = parse_scene(&scene_to_toml(cfg), "written");
    prop_assert_eq!(again.as_ref(), Ok(cfg));
    Ok(())
}

/// 6,000 cases, about 0.9 s. Any value at any key (the same edits also as `--set`
/// overrides), missing keys and unknown keys: a valid configuration or a typed error.
#[test]
fn scene_files_with_arbitrary_values_parse_or_fail_cleanly() {
    let base = base_table();
    let mut keys = Vec::new();
    leaf_keys(&base, &[], &mut keys);
    assert!(keys.len() > 50, "{} keys", keys.len());
    let (ok, failed) = (Cell::new(0), Cell::new(0));
    let n = check(6000, edits(), |edits| {
        let mut table = base.clone();
        apply(&mut table, &keys, &edits);
        // A table the serialiser refuses (none is expected) is no scene file.
        let Ok(text) = toml::to_string(&table) else {
            return Ok(());
        };
        match parse_scene(&text, "fuzz") {
            Ok(cfg) => {
                bump(&ok);
                accepted_scene_round_trips(&cfg)?;
            }
            Err(io::IoError::Scene { .. }) => bump(&failed),
            Err(e) => prop_assert!(false, "not a scene error: {e}"),
        }
        // The same values as `--set KEY=VALUE` on the small scene.
        let sets: Vec<String> = edits
            .iter()
            .filter_map(|e| match e {
                Edit::Set(k, v) => Some(format!("{}={v}", keys[k % keys.len()].join("."))),
                Edit::Add(_, name, v) => Some(format!("test.{name}={v}")),
                Edit::Nudge(..) | Edit::Remove(_) => None,
            })
            .collect();
        if let Ok(cfg) = apply_sets(full_config(), &sets) {
            accepted_scene_round_trips(&cfg)?;
        }
        Ok(())
    });
    eprintln!(
        "scene files: {} accepted, {} refused",
        ok.get(),
        failed.get()
    );
    assert!(ok.get() > n / 20 && failed.get() > n / 3);
}

/// One edit of a scene's text.
#[derive(Debug, Clone)]
enum TextEdit {
    /// Inserts the string before the character at this fraction of the text.
    Insert(f64, String),
    /// Removes the characters between two fractions of the text.
    Cut(f64, f64),
    /// Repeats the line at this fraction of the lines.
    Duplicate(f64),
}

/// 10,000 cases, about 0.3 s. Garbled text: characters of TOML's syntax, control and
/// multi-byte characters inserted, ranges cut, lines repeated. Error positions are
/// found in the text by byte offset; none may fall inside a character.
#[test]
fn garbled_scene_text_parses_or_fails_cleanly() {
    let base = scene_to_toml(&full_config());
    let piece = prop_oneof![
        prop::sample::select(vec![" ", "\n", "\t", "\r\n", "# a comment\n", "\n\n"])
            .prop_map(str::to_string),
        "[\\[\\]{}=\".,'#\\n\\t a-z0-9_+-]{1,6}",
        "[é𝄞\u{0}\u{feff}\u{7f}\r\\\\]{1,3}",
    ];
    let edit = prop_oneof![
        3 => (0.0..1.0f64, piece).prop_map(|(at, s)| TextEdit::Insert(at, s)),
        2 => (0.0..1.0f64, 0.0..0.05f64).prop_map(|(at, len)| TextEdit::Cut(at, at + len)),
        1 => (0.0..1.0f64).prop_map(TextEdit::Duplicate),
    ];
    let (ok, failed) = (Cell::new(0), Cell::new(0));
    let n = check(10_000, proptest::collection::vec(edit, 1..4), |edits| {
        let mut chars: Vec<char> = base.chars().collect();
        for e in &edits {
            let at = |f: f64, n: usize| ((f * n as f64) as usize).min(n);
            match e {
                TextEdit::Insert(f, s) => {
                    let k = at(*f, chars.len());
                    chars.splice(k..k, s.chars());
                }
                TextEdit::Cut(a, b) => {
                    let (a, b) = (at(*a, chars.len()), at(*b, chars.len()));
                    chars.drain(a..b.max(a));
                }
                TextEdit::Duplicate(f) => {
                    let text: String = chars.iter().collect();
                    let mut lines: Vec<&str> = text.lines().collect();
                    let k = at(*f, lines.len().saturating_sub(1));
                    if let Some(&l) = lines.get(k) {
                        lines.insert(k, l);
                    }
                    chars = lines.join("\n").chars().collect();
                }
            }
        }
        let text: String = chars.into_iter().collect();
        match parse_scene(&text, "garbled") {
            Ok(cfg) => {
                bump(&ok);
                accepted_scene_round_trips(&cfg)?;
            }
            Err(io::IoError::Scene { .. }) => bump(&failed),
            Err(e) => prop_assert!(false, "not a scene error: {e}"),
        }
        Ok(())
    });
    eprintln!(
        "garbled scenes: {} accepted, {} refused",
        ok.get(),
        failed.get()
    );
    assert!(ok.get() > n / 100 && failed.get() > n / 2);
}

/// 10,000 cases, well under 0.1 s. A limit raised never refuses what it allowed: with
/// `specimen.max_particles` at the estimate of the specimen's disks (or above), any
/// larger value up to `u64::MAX` validates too. Also exercises `validate` on
/// counters past `i64::MAX`, which no TOML file can hold.
#[test]
fn raising_max_particles_never_invalidates_a_scene() {
    let strategy = (
        0.05..1.0f64,
        0.05..1.0f64,
        0.001..0.01f64,
        1.0..2.0f64,
        any::<bool>(),
        prop_oneof![
            any::<u64>(),
            0u64..(1 << 40),
            // Just past multiples of 2^62, where 4 x wraps to a small number.
            (1u64..4, 0u64..100_000).prop_map(|(k, o)| (k << 62) + o),
            (0u64..1000).prop_map(|o| u64::MAX - o),
        ],
    );
    check(10_000, strategy, |(w, h, r, spread, hexagonal, raised)| {
        let mut cfg = BiaxialConfig::default();
        cfg.specimen.width = w;
        cfg.specimen.height = h;
        cfg.specimen.radius_min = r;
        cfg.specimen.radius_max = (r * spread).min(0.5 * w.min(h));
        if hexagonal {
            cfg.specimen.kind = dem_core::protocol::SpecimenKind::Hexagonal;
        }
        let estimate = cfg.specimen.particle_estimate();
        prop_assume!(estimate < 1e12);
        cfg.specimen.max_particles = estimate as u64;
        let Ok(()) = cfg.validate() else {
            return Ok(());
        };
        let least = cfg.specimen.max_particles;
        cfg.specimen.max_particles = if raised >= least {
            raised
        } else {
            least.saturating_add(raised)
        };
        let v = cfg.validate();
        prop_assert!(
            v.is_ok(),
            "max_particles {}: {:?}",
            cfg.specimen.max_particles,
            v
        );
        Ok(())
    });
}

/// `specimen.max_particles` just past 2^62 (a value a TOML file can hold): the
/// placement-grid limit `4 * max_particles` wrapped to 0 as a `u64` product (a panic
/// in a debug build), and every specimen was refused naming
/// `specimen.initial_radius_factor`. Found by the property above.
#[test]
fn max_particles_past_2_to_the_62_does_not_wrap_the_placement_limit() {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.max_particles = 1 << 62;
    assert_eq!(cfg.validate(), Ok(()));
    let text = scene_to_toml(&cfg);
    assert_eq!(parse_scene(&text, "limit"), Ok(cfg));
}

// ---------------------------------------------------------------------------------
// Small valid scenes, for the kernels and the checkpoints.

/// A scene that validates: 2 to 20 disks of radius `r0` (1 to 10 mm) times 0.8 to
/// 1, on a jittered grid in a box with walls, one or two periodic axes or none,
/// frictional or not, rotating or not, with viscous damping or not, in granhet's
/// contact convention or LAMMPS's, moving at up to 0.5 m/s, under gravity or not, with
/// a moving top wall when there is one.
#[derive(Debug, Clone)]
struct SmallScene {
    scene: Scene,
    steps: u64,
}

fn small_scene() -> impl Strategy<Value = SmallScene> {
    (
        (2usize..=20, 1e-3..1e-2f64, 0usize..4, any::<u64>()),
        (
            prop_oneof![Just(0.0), 0.0..1.0f64],
            prop_oneof![Just(0.0), 0.0..1.0f64],
            any::<bool>(),
            prop_oneof![2 => Just(0.0), 1 => 0.0..20.0f64],
            0.0..0.9f64,
            any::<bool>(),
        ),
        (0.05..0.5f64, -0.2..0.2f64, 0u64..400, any::<bool>()),
    )
        .prop_map(
            |(
                (n, r0, boundary, seed),
                (mu, mu_wall, rotation, gamma, alpha, gravity),
                (factor, wall_speed, steps, lammps),
            )| {
                let mut rng = dem_core::rng::Rng::new(seed);
                let cols = (n as f64).sqrt().ceil() as usize;
                let rows = n.div_ceil(cols);
                let cell = 2.05 * r0;
                let (w, h) = (cols as f64 * cell, rows as f64 * cell);
                let mut positions = Vec::new();
                let mut radii = Vec::new();
                for k in 0..n {
                    let (i, j) = (k % cols, k / cols);
                    positions.push([
                        (i as f64 + 0.5) * cell + rng.range(-0.3, 0.3) * r0,
                        (j as f64 + 0.5) * cell + rng.range(-0.3, 0.3) * r0,
                    ]);
                    radii.push(r0 * rng.range(0.8, 1.0));
                }
                let mut scene = Scene::new(positions, radii);
                scene.velocities = (0..n)
                    .map(|_| [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)])
                    .collect();
                scene.spins = (0..n).map(|_| rng.range(-50.0, 50.0)).collect();
                // Periodic lengths at least 4 cells, so that a pair meets only one
                // image (see `Scene::validate`).
                let (pw, ph) = (w.max(4.0 * cell), h.max(4.0 * cell));
                let [bottom, top, left, right] = Wall::rectangle(0.0, 0.0, w, h);
                let mut top = top;
                top.velocity = [0.0, -wall_speed.abs()];
                match boundary {
                    0 => scene.walls = vec![bottom, top, left, right],
                    1 => {
                        scene.periodic.x = Some([0.0, pw]);
                        scene.walls = vec![bottom, top];
                    }
                    2 => {
                        scene.periodic.x = Some([0.0, pw]);
                        scene.periodic.y = Some([0.0, ph]);
                    }
                    _ => {}
                }
                scene.material.friction = mu;
                scene.material.wall_friction = mu_wall;
                if lammps {
                    scene.material.contact_convention = ContactConvention::Lammps;
                }
                scene.damping = Damping {
                    local: alpha,
                    viscous_normal: gamma,
                    ..Damping::default()
                };
                if gravity {
                    scene.gravity = [0.0, -9.81];
                }
                scene.time_step = TimeStep::auto(factor);
                scene.seed = seed;
                let mut physics = scene.physics();
                physics.rotation = rotation;
                scene.physics = Some(physics);
                SmallScene { scene, steps }
            },
        )
}

/// Everything a trajectory is, as text (floats in shortest round-trip form, so equal
/// text is equal bits, NaN aside).
fn trajectory(sim: &Simulation) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {}",
        sim.positions(),
        sim.velocities(),
        sim.spins(),
        sim.angles(),
        sim.forces(),
        sim.torques(),
        sim.contacts(),
        sim.walls(),
        sim.dt()
    )
}

/// 500 cases, about 5 s. With energy tracking on (scalar kernel, energy terms) and off
/// (16-lane kernel), every step gives the same bits: positions, velocities, spins,
/// angles, forces, torques, contacts with their histories, walls and the time step.
#[test]
fn lane_and_scalar_kernels_give_the_same_trajectory() {
    let touching = Cell::new(0);
    let n = check(500, small_scene(), |s| {
        let with = |track: bool| {
            let mut scene = s.scene.clone();
            let mut p = scene.physics();
            p.track_energy = track;
            scene.physics = Some(p);
            Simulation::new(scene)
        };
        let (mut scalar, mut lanes) = match (with(true), with(false)) {
            (Ok(a), Ok(b)) => (a, b),
            (a, b) => {
                prop_assert_eq!(a.err(), b.err());
                return Ok(());
            }
        };
        for _ in 0..s.steps.max(50) {
            let (a, b) = (scalar.step(), lanes.step());
            if let (Err(dem_core::DemError::EnergyGrowth { .. }), Ok(())) = (&a, &b) {
                // Only a run that tracks energy checks its growth.
                break;
            }
            prop_assert_eq!(&a, &b);
            if a.is_err() {
                break;
            }
            prop_assert_eq!(trajectory(&scalar), trajectory(&lanes));
        }
        if lanes.stats().contacts > 0 {
            bump(&touching);
        }
        Ok(())
    });
    assert!(
        touching.get() > n / 3,
        "{} scenes in contact",
        touching.get()
    );
}

// ---------------------------------------------------------------------------------
// Checkpoints.

/// Protocol fields of a checkpoint, arbitrary within the ranges the file holds: the
/// step counters below 2^63 (they are stored as `i64`) and the reference step below
/// 2^53 (stored as `f64`); any bits for the floats and the generator state.
type Fields = (Phase, [u64; 3], u64, u32, [f64; 6], Option<Reference>);

fn protocol_fields() -> impl Strategy<Value = Fields> {
    let counter = prop_oneof![0u64..1000, 0u64..(1 << 63)];
    let phase = (0i64..6).prop_map(|c| Phase::from_code(c).expect("a phase code"));
    let reference = proptest::option::of(
        (any::<f64>(), any::<f64>(), 0u64..(1 << 53), any::<f64>()).prop_map(
            |(height, width, step, time)| Reference {
                height,
                width,
                step,
                time,
            },
        ),
    );
    (
        phase,
        [counter.clone(), counter.clone(), counter],
        any::<u64>(),
        any::<u32>(),
        any::<[f64; 6]>(),
        reference,
    )
}

fn protocol_state(sim: &Simulation, p: Fields) -> ProtocolState {
    let (phase, c, g, stage, x, reference) = p;
    ProtocolState {
        sim: sim.state(),
        phase,
        phase_steps: c[0],
        stage,
        stage_factor: x[0],
        reference,
        next_snapshot: c[1] as usize,
        rng: [g, g.rotate_left(17), !g, g ^ 0x5555],
        servo_integral: [x[1], x[2], x[3], x[4]],
        strain_rows: c[2],
    }
}

fn by_name(p: &ProtocolState) -> BTreeMap<String, Values> {
    to_arrays(p)
        .into_iter()
        .map(|a| (a.name.to_string(), a.values))
        .collect()
}

/// Equal debug texts (floats in shortest round-trip form, so equal text is equal
/// bits, NaN payloads aside); else the failure shows where they part.
fn same_text(
    what: &str,
    a: &impl std::fmt::Debug,
    b: &impl std::fmt::Debug,
) -> Result<(), TestCaseError> {
    let (a, b) = (format!("{a:?}"), format!("{b:?}"));
    if a == b {
        return Ok(());
    }
    let k = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
    let from = k.saturating_sub(200);
    let window = |s: &str| s.get(from..(k + 80).min(s.len())).unwrap_or("").to_string();
    Err(TestCaseError::fail(format!(
        "{what} differ at byte {k}:\n  {}\n  {}",
        window(&a),
        window(&b)
    )))
}

/// The debug text of a state without `WallState::ref_point` (a crate-private copy of
/// `SimState::wall_ref_points`, which the arrays hold and `Simulation::from_state`
/// uses): `from_arrays` sets that copy to the wall's point instead of reading it back
/// (see `checkpoint_arrays_keep_wall_reference_points`, ignored until that is fixed).
/// Everything else is compared.
struct WithoutWallRefPoints(String);

impl std::fmt::Debug for WithoutWallRefPoints {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn without_wall_ref_points(p: &ProtocolState) -> WithoutWallRefPoints {
    let text = format!("{p:?}");
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(k) = rest.find(", ref_point: [") {
        out.push_str(&rest[..k]);
        let tail = &rest[k..];
        rest = tail.find(']').map_or("", |e| &tail[e + 1..]);
    }
    out.push_str(rest);
    WithoutWallRefPoints(out)
}

/// 1,000 cases, about 3 s. A state after 0 to 400 steps of an arbitrary small scene,
/// with arbitrary protocol fields: its named arrays read back to the same state, bit
/// for bit (every array, and every field by its debug text), the simulation rebuilt
/// from it reports the same state, and both continue bit for bit for 50 steps.
#[test]
fn checkpoint_round_trip_is_the_identity() {
    check(1000, (small_scene(), protocol_fields()), |(s, fields)| {
        let Ok(mut sim) = Simulation::new(s.scene) else {
            return Ok(());
        };
        for _ in 0..s.steps {
            if sim.step().is_err() {
                return Ok(());
            }
        }
        let p = protocol_state(&sim, fields);
        let back = from_arrays(by_name(&p));
        prop_assert!(back.is_ok(), "{:?}", back.err());
        let back = back.unwrap_or_else(|_| unreachable!());
        prop_assert_eq!(bits(&p), bits(&back));
        same_text(
            "states",
            &without_wall_ref_points(&p),
            &without_wall_ref_points(&back),
        )?;
        let rebuilt = Simulation::from_state(back.sim);
        prop_assert!(rebuilt.is_ok(), "{:?}", rebuilt.err());
        let mut rebuilt = rebuilt.unwrap_or_else(|_| unreachable!());
        same_text("restored states", &sim.state(), &rebuilt.state())?;
        for _ in 0..50 {
            let (a, b) = (sim.step(), rebuilt.step());
            prop_assert_eq!(&a, &b);
            if a.is_err() {
                break;
            }
        }
        same_text("continued states", &sim.state(), &rebuilt.state())?;
        Ok(())
    });
}

/// A wall that moved since the last list rebuild: the state read back from its
/// arrays is not the state written. `from_arrays` (src/io/state.rs) sets each
/// `WallState::ref_point` to the wall's point instead of the `wall_ref_point` array,
/// so `from_arrays(to_arrays(s)) != s` for any state taken while walls move (the
/// biaxial test's servos move them every step); `Simulation::from_state` overrides
/// those copies from `wall_ref_points`, so the restored run continues bit for bit
/// (checked above) and only the `ProtocolState` value differs. Ignored until
/// `from_arrays` reads the reference points back into the walls.
#[test]
fn checkpoint_arrays_keep_wall_reference_points() {
    let mut scene = Scene::new(vec![[0.005, 0.0049]], vec![0.005]);
    let mut top = Wall::new([0.0, 0.02], [0.0, -1.0]);
    top.velocity = [0.0, -0.1];
    scene.walls = vec![Wall::new([0.0, 0.0], [0.0, 1.0]), top];
    let mut sim = Simulation::new(scene).expect("a valid scene");
    sim.run(10).expect("ten steps");
    let p = protocol_state(&sim, (Phase::Shear, [1, 2, 3], 4, 5, [0.0; 6], None));
    let back = from_arrays(by_name(&p)).expect("the arrays read back");
    assert_eq!(p, back);
}

/// A fresh directory under the system's temporary one, removed first if present.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("granhet-props-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temporary directory");
    d
}

/// 100 cases, about 1 s (each writes and syncs a checkpoint file). The same states
/// through an HDF5 checkpoint file: `RunFile::last_state` reads back the state
/// written, bit for bit.
#[test]
fn checkpoint_file_round_trip_is_the_identity() {
    let dir = temp_dir("checkpoint");
    let case = AtomicUsize::new(0);
    let toml = scene_to_toml(&BiaxialConfig::default());
    check(100, (small_scene(), protocol_fields()), |(s, fields)| {
        let Ok(mut sim) = Simulation::new(s.scene) else {
            return Ok(());
        };
        for _ in 0..s.steps {
            if sim.step().is_err() {
                return Ok(());
            }
        }
        let p = protocol_state(&sim, fields);
        let path = dir.join(format!("run-{}.h5", case.fetch_add(1, Ordering::Relaxed)));
        let mut w = RunWriter::create(&path, &toml, sim.seed(), true)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        w.checkpoint(&p)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let back = RunFile::last_state(&partial_path(&path))
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        drop(w);
        prop_assert_eq!(bits(&p), bits(&back));
        same_text(
            "states",
            &without_wall_ref_points(&p),
            &without_wall_ref_points(&back),
        )?;
        let _ = std::fs::remove_file(partial_path(&path));
        let _ = std::fs::remove_dir_all(checkpoint_dir(&path));
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------
// Run files under corruption.

/// The real files the corruption starts from, made once per test process: a complete
/// run of a 58-disk specimen (0.06 m x 0.09 m, sheared to 0.2 % axial strain, about
/// 18,000 steps, 0.3 s), the same run interrupted at its checkpoint at step 12,000
/// (its `.part` and checkpoint directory), and the format-version-1 fixture.
struct Corpus {
    dir: PathBuf,
    complete: PathBuf,
    interrupted: PathBuf,
    v1: PathBuf,
    /// Snapshot names of the complete run.
    snapshots: Vec<String>,
}

fn tiny() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.06;
    cfg.specimen.height = 0.09;
    cfg.test.final_strain = 0.002;
    cfg.output.checkpoint_interval = 1000;
    cfg.output.snapshot_strains = vec![0.0, 0.001];
    cfg
}

/// The tiny run interrupted at its first checkpoint past step 12,000, into `path`.
fn interrupted_run(path: &Path) {
    let (b, w) = io::start(tiny(), path, true).expect("the tiny run starts");
    let stopped = io::drive(b, w, |b, tick| {
        if tick.checkpoint.is_some() && b.simulation().step_count() >= 12_000 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert!(matches!(stopped, Err(io::IoError::Interrupted { .. })));
}

fn corpus() -> &'static Corpus {
    static CORPUS: OnceLock<Corpus> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let dir = temp_dir("corpus");
        let complete = dir.join("complete.h5");
        let (b, w) = io::start(tiny(), &complete, true).expect("the tiny run starts");
        io::drive(b, w, |_, _| ControlFlow::Continue(())).expect("the tiny run ends");
        let interrupted = dir.join("interrupted.h5");
        interrupted_run(&interrupted);
        let v1 = dir.join("v1.h5.part");
        std::fs::copy(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/format_v1_tiny.h5.part"),
            &v1,
        )
        .expect("the version-1 fixture");
        let snapshots = RunFile::read(&complete)
            .expect("the complete run reads")
            .snapshots
            .into_iter()
            .map(|s| s.name)
            .collect();
        Corpus {
            dir,
            complete,
            interrupted,
            v1,
            snapshots,
        }
    })
}

/// One change of a file's bytes. Offsets are fractions of the file's length or, for
/// `Near`, an HDF5 object signature (chosen by index) plus a few bytes, so that the
/// metadata, not only the data, is hit.
#[derive(Debug, Clone)]
enum Damage {
    /// Flips one bit at a fraction of the file.
    Flip(f64, u8),
    /// Writes the bytes at a fraction of the file.
    Write(f64, Vec<u8>),
    /// Writes the bytes after the `k`-th signature plus an offset of up to 64.
    Near(usize, u8, Vec<u8>),
    /// Zeroes up to 4 KiB at a fraction of the file.
    Zero(f64, u16),
    /// Cuts the file at a fraction of its length.
    Truncate(f64),
}

fn damage() -> impl Strategy<Value = Vec<Damage>> {
    let bytes = prop_oneof![
        proptest::collection::vec(any::<u8>(), 1..16),
        proptest::collection::vec(prop::sample::select(vec![0u8, 0xff, 0x7f, 0x80]), 1..9),
    ];
    let one = prop_oneof![
        3 => (0.0..1.0f64, 0u8..8).prop_map(|(at, bit)| Damage::Flip(at, bit)),
        2 => (0.0..1.0f64, bytes.clone()).prop_map(|(at, b)| Damage::Write(at, b)),
        4 => (any::<usize>(), 0u8..64, bytes).prop_map(|(k, off, b)| Damage::Near(k, off, b)),
        1 => (0.0..1.0f64, any::<u16>()).prop_map(|(at, n)| Damage::Zero(at, n % 4096)),
        1 => (0.0..1.0f64).prop_map(Damage::Truncate),
    ];
    proptest::collection::vec(one, 1..6)
}

/// Offsets of the HDF5 signatures in `bytes`: the superblock, object headers, B-trees,
/// heaps, symbol nodes and free-space and fractal-heap blocks.
fn signatures(bytes: &[u8]) -> Vec<usize> {
    let sigs: [&[u8]; 12] = [
        b"\x89HDF", b"OHDR", b"OCHK", b"TREE", b"HEAP", b"SNOD", b"BTHD", b"BTIN", b"BTLF",
        b"FRHP", b"FHDB", b"FSHD",
    ];
    (0..bytes.len().saturating_sub(4))
        .filter(|&i| sigs.iter().any(|s| bytes[i..].starts_with(s)))
        .collect()
}

fn corrupt(bytes: &mut Vec<u8>, damage: &[Damage]) {
    let sigs = signatures(bytes);
    for d in damage {
        let n = bytes.len();
        if n == 0 {
            return;
        }
        let at = |f: f64| ((f * n as f64) as usize).min(n - 1);
        let mut write = |start: usize, b: &[u8]| {
            for (k, &x) in b.iter().enumerate() {
                if let Some(y) = bytes.get_mut(start + k) {
                    *y = x;
                }
            }
        };
        match d {
            Damage::Flip(f, bit) => bytes[at(*f)] ^= 1 << bit,
            Damage::Write(f, b) => write(at(*f), b),
            Damage::Near(k, off, b) => {
                if !sigs.is_empty() {
                    write(sigs[k % sigs.len()] + *off as usize, b);
                }
            }
            Damage::Zero(f, len) => {
                let s = at(*f);
                let e = (s + *len as usize).min(n);
                bytes[s..e].fill(0);
            }
            Damage::Truncate(f) => bytes.truncate(at(*f)),
        }
    }
}

/// Which file of which run is damaged.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// The complete run file.
    Complete,
    /// The interrupted run's `.part`.
    Partial,
    /// The interrupted run's newest checkpoint file.
    Checkpoint,
    /// One of the interrupted run's snapshot files.
    Snapshot(usize),
    /// The format-version-1 file (resume converts it in place).
    Version1,
}

/// Copies `from`'s run (the file or `.part`, and the checkpoint directory) to `to`.
fn copy_run(from: &Path, to: &Path) {
    for (a, b) in [
        (from.to_path_buf(), to.to_path_buf()),
        (partial_path(from), partial_path(to)),
    ] {
        if a.exists() {
            std::fs::copy(&a, &b).expect("a copy of the run file");
        }
    }
    let (d0, d1) = (checkpoint_dir(from), checkpoint_dir(to));
    if d0.exists() {
        std::fs::create_dir_all(&d1).expect("a checkpoint directory");
        for e in std::fs::read_dir(&d0).expect("the checkpoint directory") {
            let e = e.expect("an entry");
            std::fs::copy(e.path(), d1.join(e.file_name())).expect("a copy of a checkpoint");
        }
    }
}

/// The files of the checkpoint directory whose names start with `prefix`, in order.
fn files_starting(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn damage_file(path: &Path, d: &[Damage]) {
    let mut bytes = std::fs::read(path).expect("the file to damage");
    corrupt(&mut bytes, d);
    std::fs::write(path, &bytes).expect("the damaged file");
}

/// Every reader on the damaged run: each returns (Ok or Err), none panics or aborts.
/// Returns whether the main call of the target succeeded.
fn read_everything(c: &Corpus, target: Target, dir: &Path, d: &[Damage]) -> bool {
    match target {
        Target::Complete => {
            let path = dir.join("run.h5");
            std::fs::copy(&c.complete, &path).expect("a copy of the complete run");
            damage_file(&path, d);
            let read = RunFile::read(&path);
            let _ = RunFile::last_state(&path);
            let mut names = c.snapshots.clone();
            if let Ok(f) = &read {
                names.extend(f.snapshots.iter().map(|s| s.name.clone()));
            }
            for n in names {
                let _ = SnapshotDetail::read(&path, &n);
            }
            // A complete run is never resumed.
            let _ = RunWriter::resume(&path).map(|_| ());
            read.is_ok()
        }
        Target::Partial | Target::Checkpoint | Target::Snapshot(_) => {
            let path = dir.join("run.h5");
            copy_run(&c.interrupted, &path);
            let victim = match target {
                Target::Partial => Some(partial_path(&path)),
                Target::Checkpoint => files_starting(&checkpoint_dir(&path), "checkpoint-").pop(),
                Target::Snapshot(k) => {
                    let s = files_starting(&checkpoint_dir(&path), "snapshot-");
                    (!s.is_empty()).then(|| s[k % s.len()].clone())
                }
                _ => None,
            };
            if let Some(v) = victim {
                damage_file(&v, d);
            }
            let _ = RunFile::read(&partial_path(&path));
            let _ = RunFile::last_state(&partial_path(&path));
            let resumed = RunWriter::resume(&path);
            if let Ok((w, _, _)) = &resumed {
                let part = w.partial().to_path_buf();
                if let Ok(f) = RunFile::read(&part) {
                    for s in f.snapshots {
                        let _ = SnapshotDetail::read(&part, &s.name);
                    }
                }
            }
            resumed.is_ok()
        }
        Target::Version1 => {
            let path = dir.join("v1.h5.part");
            std::fs::copy(&c.v1, &path).expect("a copy of the version-1 file");
            damage_file(&path, d);
            let _ = RunFile::read(&path);
            let _ = RunFile::last_state(&path);
            RunWriter::resume(&path).is_ok()
        }
    }
}

/// How long one case's reads may take before the case is taken as stuck [choice]: a
/// case takes some 20 ms; a minute is beyond any load of the machine.
const STUCK: std::time::Duration = std::time::Duration::from_secs(60);

/// `read_everything` on a thread of its own, waited for at most [`STUCK`]. A call still
/// running then is stuck inside the HDF5 C library, which loops forever on some
/// damaged metadata (a global heap object of size 0 did, before `io::heap`; see
/// `a_global_heap_object_of_size_zero_is_refused_not_looped_on`);
/// the stuck thread holds the library's lock, so no later case could run either: the
/// process exits, naming the case and keeping its files.
fn watched(c: &'static Corpus, target: Target, dir: PathBuf, d: Vec<Damage>) -> bool {
    let (tx, rx) = std::sync::mpsc::channel();
    let at = dir.clone();
    let what = format!("{target:?} with {d:?}");
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            read_everything(c, target, &dir, &d)
        }));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(STUCK) {
        Ok(Ok(ok)) => ok,
        Ok(Err(panic)) => std::panic::resume_unwind(panic),
        Err(_) => {
            eprintln!(
                "a reader is stuck after {STUCK:?} on {what}; the damaged files are in {}",
                at.display()
            );
            std::process::exit(101);
        }
    }
}

/// 500 cases, about 10 s. Bits flipped, bytes overwritten (at random or on the HDF5
/// metadata), ranges zeroed and files cut, in each file of a complete run, of an
/// interrupted one and of a version-1 one: `RunFile::read`, `RunFile::last_state`,
/// `SnapshotDetail::read` and `RunWriter::resume` return results or errors. No damage
/// of this corpus aborts the process or hangs it: the one kind that made the HDF5
/// library loop forever is refused before the library reads it (see
/// `a_global_heap_object_of_size_zero_is_refused_not_looped_on`), and a watchdog turns
/// any other into a failure naming the case.
#[test]
fn run_file_readers_survive_corruption() {
    let c = corpus();
    let case = AtomicUsize::new(0);
    let outcomes: std::sync::Mutex<BTreeMap<String, [usize; 2]>> = Default::default();
    let target = prop_oneof![
        Just(Target::Complete),
        Just(Target::Partial),
        Just(Target::Checkpoint),
        any::<usize>().prop_map(Target::Snapshot),
        Just(Target::Version1),
    ];
    let n = check(500, (target, damage()), |(target, d)| {
        let dir = c
            .dir
            .join(format!("case-{}", case.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(&dir).expect("a case directory");
        let ok = watched(c, target, dir.clone(), d);
        let _ = std::fs::remove_dir_all(&dir);
        let name = format!("{target:?}")
            .split('(')
            .next()
            .unwrap_or("")
            .to_string();
        let mut o = outcomes.lock().unwrap_or_else(|e| e.into_inner());
        o.entry(name).or_default()[ok as usize] += 1;
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&c.dir);
    let o = outcomes.into_inner().unwrap_or_else(|e| e.into_inner());
    eprintln!("corrupted runs, [failed, read or resumed] by target: {o:?}");
    // Damage that the readers notice and damage they read through both occurred.
    let total = o.values().fold([0, 0], |a, v| [a[0] + v[0], a[1] + v[1]]);
    assert!(total[0] > n / 10 && total[1] > n / 10, "{total:?}");
}

/// A global-heap object header zeroed (index 0, size 0) in a run file: the HDF5 C
/// library bundled by `hdf5-metno-src` 0.10.4 loops forever in
/// `H5HG__cache_heap_deserialize` (src/H5HGcache.c: an object of index 0 is taken as
/// the free space and the parser advances by its size, 0), so reading any
/// variable-length string of that heap — the root attribute `scene`, read by
/// `RunFile::read` and by `RunWriter::resume` through the run's identity — would never
/// return. The corruption property found it (a 4 KiB range zeroed across the heap of
/// an interrupted run's `.part`). Every reader walks the heaps first (`io::heap`), so
/// the file is refused with an error naming the byte, and resume rebuilds the `.part`
/// from its checkpoint; the watchdog turns a regression into a failure after a minute.
#[test]
fn a_global_heap_object_of_size_zero_is_refused_not_looped_on() {
    let dir = temp_dir("global-heap");
    let path = dir.join("run.h5");
    interrupted_run(&path);
    let part = partial_path(&path);
    let mut bytes = std::fs::read(&part).expect("the run file");
    // The first collection ("GCOL", version 1, 8-byte lengths): zero the header of
    // its second object.
    let g = bytes
        .windows(5)
        .position(|w| w == b"GCOL\x01")
        .expect("a global heap");
    let first = g + 16;
    let size = u64::from_le_bytes(bytes[first + 8..first + 16].try_into().expect("8 bytes"));
    let second = first + 16 + (size as usize).div_ceil(8) * 8;
    bytes[second..second + 16].fill(0);
    std::fs::write(&part, &bytes).expect("the damaged file");
    let (tx, rx) = std::sync::mpsc::channel();
    let p = part.clone();
    std::thread::spawn(move || {
        let read = RunFile::read(&p).map(|_| ());
        let resumed = RunWriter::resume(&p).map(|(w, _, _)| w.path().to_path_buf());
        let _ = tx.send((read, resumed));
    });
    match rx.recv_timeout(STUCK) {
        Ok((read, resumed)) => {
            let e = read.expect_err("a damaged heap read back").to_string();
            assert!(e.contains("global heap") && e.contains("byte"), "{e}");
            // The checkpoints are intact: resume rebuilds the run file from them.
            assert!(resumed.is_ok(), "{resumed:?}");
            let _ = std::fs::remove_dir_all(&dir);
        }
        Err(_) => {
            eprintln!("RunFile::read is stuck on {}", part.display());
            std::process::exit(101);
        }
    }
}
