//! The parameters of a biaxial experiment: the specimen, the material, the test and
//! what is recorded. Every field has a unit, a default and a reason; the defaults are
//! the paper's preset (SPEC section 2). [`BiaxialConfig::validate`] names the first
//! bad field by its dotted TOML key.

use serde::{Deserialize, Serialize};

use super::ProtocolError;
use crate::scene::{Damping, DampingKeys, Material};

/// How the specimen is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SpecimenKind {
    /// Random placement with rejection at a reduced radius, radius expansion to the
    /// target porosity, low-friction cycling to equilibrium (the paper's method).
    #[default]
    Random,
    /// A hexagonal lattice with a seeded random perturbation and optional vacancies
    /// (the low-heterogeneity end of a family), cycled to equilibrium.
    Hexagonal,
    /// The caller's packing (positions and radii, e.g. from a LAMMPS dump or another
    /// run), taken as it is in its box and cycled to equilibrium like a lattice; made
    /// by [`crate::protocol::Biaxial::with_packing`], which fills the box size, radius
    /// range and porosity keys from the packing. A scene cannot make one by itself.
    Given,
}

/// The specimen (SPEC section 2, specimen generation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpecimenConfig {
    /// Generation method. Default `random`, the paper's.
    pub kind: SpecimenKind,
    /// Box width (along x, the lateral direction), m. Default 0.67, the paper's.
    pub width: f64,
    /// Box height (along y, the loading axis), m. Default 1.0, the paper's.
    pub height: f64,
    /// Smallest radius, m. Default 0.005, the paper's (identical disks).
    pub radius_min: f64,
    /// Largest radius, m; radii are uniform in `[radius_min, radius_max]`. Default
    /// 0.005, the paper's.
    pub radius_max: f64,
    /// Target 2D porosity `n = 1 - sum(pi r^2) / A` of the expansion (random kind).
    /// Default 0.16 [choice]: just denser than the random loose jamming of disks at
    /// the generation friction, so the expanded packing carries a small stress and the
    /// consolidation has little left to do.
    pub porosity: f64,
    /// Radius multiplier at placement (random kind), in (0, 1]. Default 0.5 [choice]:
    /// the placement solid fraction is then a quarter of the final one, far below the
    /// random-sequential-addition limit (0.547) where rejection stalls.
    pub initial_radius_factor: f64,
    /// Number of radius expansion steps (random kind). Default 5 [choice].
    pub expansion_stages: u32,
    /// Steps of cycling after each expansion step before the next (random kind).
    /// Default 200 [choice]: enough for the new overlaps to push apart (a few contact
    /// periods at the default time step).
    pub stage_steps: u64,
    /// Friction during generation and consolidation. Default 0.1 (SPEC [choice]).
    pub friction: f64,
    /// Unbalanced-force ratio that ends the low-friction cycling of the generation.
    /// Default 1e-2 [choice]: the consolidation that follows settles to
    /// `test.equilibrium_ratio` (1e-3) under the servos anyway; below 1e-2 the free
    /// packing only creeps (the paper preset took 20,000 steps to reach 1e-2 and
    /// 46,000 more to reach 1e-3, with the wall stresses unchanged).
    pub equilibrium_ratio: f64,
    /// Hexagonal kind: largest displacement of a site along each axis, in radii.
    /// Default 0 (a perfect lattice).
    pub perturbation: f64,
    /// Hexagonal kind: fraction of sites left empty, in [0, 0.5]. Default 0.
    pub vacancies: f64,
    /// Largest number of rejected draws for one disk before placement gives up.
    /// Default 100000 [choice].
    pub max_attempts: u64,
    /// Largest number of disks a scene may imply, estimated from its keys before
    /// anything is allocated ([`SpecimenConfig::particle_estimate`]). Default
    /// 10,000,000 [choice]: about 4 GB at the engine's measured 400 bytes per disk;
    /// raise it on a machine with the memory.
    pub max_particles: u64,
}

impl Default for SpecimenConfig {
    fn default() -> Self {
        SpecimenConfig {
            kind: SpecimenKind::Random,
            width: 0.67,
            height: 1.0,
            radius_min: 0.005,
            radius_max: 0.005,
            porosity: 0.16,
            initial_radius_factor: 0.5,
            expansion_stages: 5,
            stage_steps: 200,
            friction: 0.1,
            equilibrium_ratio: 1e-2,
            perturbation: 0.0,
            vacancies: 0.0,
            max_attempts: 100_000,
            max_particles: 10_000_000,
        }
    }
}

/// Material, damping and time step of the test: the scene's [`Material`] and
/// [`Damping`], their keys side by side in `[material]`, and the time-step factor.
/// Their fields, defaults and checks are declared there, once; `friction` is the
/// friction of the test (generation and consolidation take `specimen.friction`).
/// The linear model's damping ratios and Hertz's `viscous_damping` each belong to
/// their model: a value set for the other model is refused.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialConfig {
    /// The solid and its contact law: `model`, `kn`, `ks`, `friction`,
    /// `wall_friction`, `density`, `thickness`, `contact_convention` and the
    /// `[material.rolling]` table. Files written before `model`, `contact_convention`
    /// or `rolling` existed ran with their defaults.
    #[serde(flatten)]
    pub solid: Material,
    /// Damping: `local_damping` (default 0.7, SPEC [choice], the PFC default),
    /// `viscous_damping` (Hertz), `normal_damping_ratio` and `shear_damping_ratio`
    /// (linear).
    #[serde(flatten)]
    pub damping: Damping,
    /// Automatic time-step factor. Absent from a scene: the accuracy preset's
    /// ([`Accuracy::time_step_factor`]; 0.2 for `default`, SPEC [choice]). Read from a
    /// scene as a preset-controlled key (see [`BiaxialConfig`]).
    pub time_step_factor: f64,
}

impl Default for MaterialConfig {
    fn default() -> Self {
        MaterialConfig {
            solid: Material::default(),
            damping: Damping::default(),
            time_step_factor: 0.2,
        }
    }
}

/// The biaxial test (SPEC section 2). Read from a scene's `[test]` through
/// [`BiaxialConfig`], which reads the preset-controlled `inertial_number` and
/// `consolidation_inertial_number` beside it; read alone, it refuses unknown keys and
/// those two.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TestConfig {
    /// Confining stress, Pa (compression positive). Default 300e3, the paper's.
    pub confining_stress: f64,
    /// Axial strain rate `2 v / H0`, 1/s. Absent: the rate at which the inertial
    /// number is `inertial_number` at the confining stress.
    pub strain_rate: Option<f64>,
    /// Inertial number `I = rate d sqrt(rho / p)` that sets the default rate. Absent
    /// from a scene: the accuracy preset's ([`Accuracy::inertial_number`]; 1e-4 for
    /// `default` [choice, measured: the slowest of the SPEC section 2 criteria for the
    /// paper-size specimen, docs/validation.md]). Read from a scene as a
    /// preset-controlled key (see [`BiaxialConfig`]).
    #[serde(skip_deserializing)]
    pub inertial_number: f64,
    /// Final axial strain. Default 0.15 (SPEC [choice]).
    pub final_strain: f64,
    /// Servo relaxation factor alpha. Default 0.5 (SPEC).
    pub servo_alpha: f64,
    /// Integral time of the lateral servos during shearing, in steps; 0 leaves
    /// SPEC's purely proportional law. Default 200 [choice]: the proportional law
    /// holds a dilating specimen's lateral walls only through a standing stress
    /// error (2.5 % on average, 4.4 % at most, for the paper's specimen at inertial
    /// number 1e-3), which the integral term removes: at 1000, 300 and 100 steps
    /// the largest deviation after 0.2 % strain was 1.3 %, 0.8 % and 0.5 %; 200
    /// keeps a factor of two from the fastest setting tried.
    pub servo_integral_steps: f64,
    /// Inertial number that sets the consolidation's servo speed cap (see
    /// `servo_max_speed`). Absent from a scene: the accuracy preset's
    /// ([`Accuracy::inertial_number`]), whatever rate the shearing is given, so a test
    /// at another rate (`test.inertial_number`, `test.strain_rate`, `--rate`) shears
    /// the same consolidated specimen [choice, measured: with the cap taken from the
    /// shearing's own rate, a tenth of the default rate consolidated the paper-size
    /// specimen under a ten times slower cap, to a porosity of 0.0577 against 0.0579,
    /// and that specimen alone moved q at 5 % strain by 7 kPa, docs/validation.md].
    /// Files written before this key existed took the cap from the shearing's rate and
    /// resume so. Read from a scene as a preset-controlled key.
    #[serde(skip_deserializing)]
    pub consolidation_inertial_number: f64,
    /// Largest servo wall speed of the consolidation, m/s. Absent: `rate_c * H0`,
    /// where `rate_c` is the strain rate of `consolidation_inertial_number` (twice the
    /// platen speed of a shearing at that inertial number [choice]), so the walls can
    /// follow the specimen without driving it faster than the shearing would.
    pub servo_max_speed: Option<f64>,
    /// Speed cap of the lateral servos while shearing, as a multiple of the cap of
    /// consolidation (`servo_max_speed`). Default 8 [choice, measured]: a dilating
    /// shear band pushes a lateral wall outward faster than twice the platen speed
    /// once the shearing's damping no longer resists the mean flow, and a capped wall
    /// then carries its excess for hundreds of steps (on examples/small.toml at the
    /// default rate the largest lateral stress error after 0.2 % strain was 6.8 % at 1,
    /// 3.6 % at 2, 2.1 % at 4 and 0.59 % at 8). The proportional gain, not the cap,
    /// keeps the servo stable. Files written before this key existed used 1.
    pub shear_servo_cap: f64,
    /// Relative tolerance on the four wall stresses for the consolidated state.
    /// Default 0.005 [choice].
    pub stress_tolerance: f64,
    /// Unbalanced-force ratio that counts as equilibrium (generation and
    /// consolidation). Default 1e-3 [choice].
    pub equilibrium_ratio: f64,
    /// Steps between equilibrium checks. Default 50 [choice].
    pub check_interval: u64,
    /// Largest number of steps of a settling phase before the run gives up.
    /// Default 2000000 [choice].
    pub max_phase_steps: u64,
    /// Largest number of steps of the shearing: checked when it starts against the
    /// steps its rate needs, `(final_strain + ramp_strain) / (rate dt)`, and then as a
    /// cap. Default 100,000,000 [choice]: 900 times what the paper preset needs, a
    /// day or more of its specimen on two cores; a rate too slow for a lifetime is
    /// refused at once instead of running for ever.
    pub max_shear_steps: u64,
    /// Margin excluded at each side for the interior Love–Weber stress, as a fraction
    /// of the specimen's width and height. Absent (the default): the margin is
    /// `interior_margin_diameters` mean diameters. Files written before that key
    /// existed carry 0.1 here and keep it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interior_margin: Option<f64>,
    /// Margin excluded at each side for the interior Love–Weber stress, in mean
    /// diameters (at most a quarter of the side), when `interior_margin` is absent.
    /// Default 3 [choice] (SPEC section 2,
    /// item 3): past the layered packing next to a flat wall (two to three layers),
    /// while the region still spans nearly the whole specimen, so in equilibrium it
    /// carries the platen force (a region cut at a tenth of the width can differ from
    /// it by the stress heterogeneity of a shear band).
    pub interior_margin_diameters: f64,
    /// Local (Cundall) damping coefficient while shearing, in [0, 1); generation and
    /// consolidation keep `material.local_damping`. Default 0.1 [choice, measured on
    /// the paper-size specimen, docs/validation.md]: with `shear_damping_frame =
    /// "mean_flow"` it damps only the departures from the affine flow, so it does not
    /// load the platens; at 0.1 a tenth of the default rate leaves the curve's level
    /// within the spread of rounding replicates, where 0.7 lowered it by 3 % (the
    /// stronger damping stiffens the hardening branch at the default rate). The default
    /// was 0.7 before (CHANGELOG); a run's file stores the value it ran with.
    pub shear_damping: f64,
    /// What the shearing's local damping acts against: `mean_flow` (the default), the
    /// velocity relative to the affine field the four walls impose (YADE's
    /// fluctuation-velocity damping; SPEC section 2, item 4), or `absolute`, the
    /// velocity itself (Cundall's and PFC's form, which over a tall specimen adds a
    /// body force against the flow of about `alpha <|F_unbalanced|>` per disk; the
    /// form of files written before this key existed).
    pub shear_damping_frame: DampingFrame,
    /// Viscous normal damping while shearing, 1/(m s) (as
    /// `material.viscous_damping`). Default 0.
    pub shear_viscous_damping: f64,
    /// Axial strain over which the platens (and the servo speed cap of the lateral
    /// walls) start smoothly: their speed follows `v (1 - cos(pi t / T)) / 2` for
    /// `t < T = 2 ramp_strain / rate`, so the full rate is reached exactly at this
    /// strain and neither speed nor acceleration jumps. 0: full speed at once (files
    /// written before this key existed). Default 1e-3 [choice, measured in
    /// docs/validation.md].
    pub ramp_strain: f64,
    /// Replicate number of a rounding-perturbed replicate: when > 0, every disk is
    /// displaced at the start of shearing by a seeded random vector with components
    /// uniform in `[-1e-12 d, 1e-12 d]` (`d` the mean diameter; some 100 units in the
    /// last place of a coordinate of the paper's specimen), from a generator seeded by
    /// `seed` and this number. Replicates differ only by that rounding-size change, so
    /// their spread is the chaotic spread of the trajectory (SPEC section 2, item 3 b).
    /// Default 0: none.
    pub replicate: u64,
}

/// The velocity that local damping opposes while shearing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DampingFrame {
    /// The velocity relative to the affine flow the walls impose.
    #[default]
    MeanFlow,
    /// The absolute velocity.
    Absolute,
}

impl Default for TestConfig {
    fn default() -> Self {
        TestConfig {
            confining_stress: 300e3,
            strain_rate: None,
            inertial_number: 1e-4,
            final_strain: 0.15,
            servo_alpha: 0.5,
            servo_integral_steps: 200.0,
            consolidation_inertial_number: 1e-4,
            servo_max_speed: None,
            shear_servo_cap: 8.0,
            stress_tolerance: 0.005,
            equilibrium_ratio: 1e-3,
            check_interval: 50,
            max_phase_steps: 2_000_000,
            max_shear_steps: 100_000_000,
            interior_margin: None,
            interior_margin_diameters: 3.0,
            shear_damping: 0.1,
            shear_damping_frame: DampingFrame::MeanFlow,
            shear_viscous_damping: 0.0,
            ramp_strain: 1e-3,
            replicate: 0,
        }
    }
}

/// What is recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Steps between time-series rows. Default 100 [choice].
    pub record_interval: u64,
    /// Axial strains at which snapshots are taken during shearing (0 is the reference
    /// state). Default every 1 % to 5 %, then every 2.5 % to 15 %.
    pub snapshot_strains: Vec<f64>,
    /// Steps between checkpoints. Default 2000 [choice]: a checkpoint of the paper's
    /// specimen is about 2 MB and takes milliseconds.
    pub checkpoint_interval: u64,
    /// Checkpoints kept while the run lives, the newest (in `<output>.checkpoints/`;
    /// a complete file keeps only its final state). Default 3 [choice]: a damaged
    /// newest one still leaves a recent one, and the directory stays a few states
    /// large however long the run. At least 1, at most 1000.
    pub checkpoints_kept: usize,
    /// Axial strain between time-series rows during shearing, besides the rows every
    /// `record_interval` steps: a row is recorded at the first step at or past each
    /// multiple of it. Default 2e-4 (0.02 %, SPEC section 2 [choice]); 0 turns it off
    /// (files written before this key existed).
    pub strain_interval: f64,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            record_interval: 100,
            snapshot_strains: vec![0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.075, 0.1, 0.125, 0.15],
            checkpoint_interval: 2000,
            checkpoints_kept: 3,
            strain_interval: 2e-4,
        }
    }
}

/// A whole experiment; the TOML scene file is this struct. Keys that an accuracy preset
/// sets and the scene leaves out take the preset's values when it is read (see
/// [`Accuracy`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "SceneFile")]
pub struct BiaxialConfig {
    /// Seed of every random choice. Default 1 (the paper preset's specimen).
    pub seed: u64,
    /// Accuracy preset named by the scene (`accuracy = "fast" | "default" |
    /// "accurate"`). Absent: `default`. It supplies `material.time_step_factor`,
    /// `test.inertial_number` and `test.consolidation_inertial_number` where the scene
    /// does not give them; explicit values win.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<Accuracy>,
    /// Specimen.
    pub specimen: SpecimenConfig,
    /// Material.
    pub material: MaterialConfig,
    /// Test.
    pub test: TestConfig,
    /// Output.
    pub output: OutputConfig,
}

impl Default for BiaxialConfig {
    fn default() -> Self {
        BiaxialConfig {
            seed: 1,
            accuracy: None,
            specimen: SpecimenConfig::default(),
            material: MaterialConfig::default(),
            test: TestConfig::default(),
            output: OutputConfig::default(),
        }
    }
}

/// Named trade-offs of speed against accuracy for the biaxial test, chosen from the
/// measurements of `docs/speed-accuracy.md` (regenerated by
/// `python benches/speed_accuracy.py`). A preset supplies the time-step factor and the
/// inertial number of the loading rate, which is also the consolidation's
/// (`test.consolidation_inertial_number`); a value the scene (or `--rate` on the
/// command line) gives explicitly wins over the preset, and `--rate` changes the
/// shearing only.
///
/// | preset | `material.time_step_factor` | `test.inertial_number` and `test.consolidation_inertial_number` |
/// | --- | --- | --- |
/// | `fast` | 0.4 | 1e-3 |
/// | `default` | 0.2 | 1e-4 |
/// | `accurate` | 0.1 | 3e-5 |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Accuracy {
    /// Twice the default time step at ten times the default rate: a twentieth of the
    /// shearing steps, for a curve that is not quasi-static on the paper-size
    /// specimen (mean q 7 % above the default's replicates, beyond their 2 % range,
    /// the platens ahead of the interior at the start; docs/validation.md,
    /// `rate_10x`, at factor 0.2); single collisions and the energy of undamped scenes
    /// are integrated less accurately (impact contact time about 1 % off). For a first
    /// look and for small specimens.
    Fast,
    /// Factor 0.2 (SPEC) at inertial number 1e-4: on the paper-size specimen the
    /// platens' deviator equals the interior's within 0.1 % (median), and a third
    /// and a tenth of the rate move the curve's level by 0.8 % and 0.3 %, within the
    /// 2 % range of rounding replicates (docs/validation.md).
    #[default]
    Default,
    /// Half the default time step at a third of the default rate: three times the
    /// shearing steps at half the step, six times in all, for a curve whose level
    /// agrees with the default's within a percent (docs/validation.md, `rate_third`,
    /// measured at factor 0.2).
    Accurate,
}

impl Accuracy {
    /// Every preset, fastest first.
    pub const ALL: [Accuracy; 3] = [Accuracy::Fast, Accuracy::Default, Accuracy::Accurate];

    /// The preset's name, as written in a scene and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Accuracy::Fast => "fast",
            Accuracy::Default => "default",
            Accuracy::Accurate => "accurate",
        }
    }

    /// Automatic time-step factor (fraction of the critical step).
    pub fn time_step_factor(self) -> f64 {
        match self {
            Accuracy::Fast => 0.4,
            Accuracy::Default => 0.2,
            Accuracy::Accurate => 0.1,
        }
    }

    /// Inertial number of the loading rate.
    pub fn inertial_number(self) -> f64 {
        match self {
            Accuracy::Fast => 1e-3,
            Accuracy::Default => 1e-4,
            Accuracy::Accurate => 3e-5,
        }
    }
}

impl std::fmt::Display for Accuracy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not an accuracy preset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown accuracy preset `{name}`: expected one of fast, default, accurate")]
pub struct UnknownAccuracy {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for Accuracy {
    type Err = UnknownAccuracy;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Accuracy::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| UnknownAccuracy {
                name: s.to_string(),
            })
    }
}

/// The names serde reads for `T`, a struct without flattened fields (its derived
/// `Deserialize` hands them to `deserialize_struct`, which this deserializer records
/// before it declines to go on).
fn fields_of<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    struct Grab<'a>(&'a mut &'static [&'static str]);
    impl<'de> serde::Deserializer<'de> for Grab<'_> {
        type Error = serde::de::value::Error;
        fn deserialize_any<V: serde::de::Visitor<'de>>(
            self,
            _: V,
        ) -> Result<V::Value, Self::Error> {
            Err(serde::de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: serde::de::Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(serde::de::Error::custom("fields recorded"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    // The error is the point: the derived impl stops at the recorded names.
    let _ = T::deserialize(Grab(&mut fields));
    fields
}

/// `[material]`'s key left to the accuracy preset: `None` where the scene leaves it
/// out.
#[derive(Debug, Default, Deserialize)]
struct MaterialPreset {
    time_step_factor: Option<f64>,
}

/// `[test]`'s keys left to the accuracy preset: `None` where the scene leaves them
/// out.
#[derive(Debug, Default, Deserialize)]
struct TestPreset {
    inertial_number: Option<f64>,
    consolidation_inertial_number: Option<f64>,
}

/// Refuses the first of a table's `unknown` keys, listing the `expected` ones. The
/// scene's tables read their structs flattened (each field declared once, in its
/// struct), and serde's `deny_unknown_fields` does not combine with `flatten`, so
/// the tables collect the keys no struct took and refuse them here. The error (like
/// any of a flattened field) carries the table's span, which
/// [`crate::io::parse_scene`] narrows to the key.
fn refuse_unknown<E: serde::de::Error>(
    unknown: &std::collections::BTreeMap<String, serde::de::IgnoredAny>,
    expected: &[&[&str]],
) -> Result<(), E> {
    let Some(key) = unknown.keys().next() else {
        return Ok(());
    };
    let mut expected = expected.concat();
    expected.sort_unstable();
    Err(E::custom(format!(
        "unknown field `{key}`, expected one of {}",
        expected
            .iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// `[material]` as written: the scene's [`Material`] and [`Damping`] side by side
/// and the preset-controlled `time_step_factor`.
#[derive(Debug, Default)]
struct MaterialTable {
    preset: MaterialPreset,
    solid: Material,
    damping: Damping,
}

impl<'de> Deserialize<'de> for MaterialTable {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Raw {
            #[serde(flatten)]
            preset: MaterialPreset,
            #[serde(flatten)]
            solid: Material,
            #[serde(flatten)]
            damping: Damping,
            #[serde(flatten)]
            unknown: std::collections::BTreeMap<String, serde::de::IgnoredAny>,
        }
        let raw = Raw::deserialize(d)?;
        refuse_unknown(
            &raw.unknown,
            &[
                fields_of::<MaterialPreset>(),
                fields_of::<Material>(),
                fields_of::<Damping>(),
            ],
        )?;
        Ok(MaterialTable {
            preset: raw.preset,
            solid: raw.solid,
            damping: raw.damping,
        })
    }
}

/// `[test]` as written: [`TestConfig`]'s keys and the preset-controlled ones.
#[derive(Debug, Default)]
struct TestTable {
    preset: TestPreset,
    test: TestConfig,
}

impl<'de> Deserialize<'de> for TestTable {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Raw {
            #[serde(flatten)]
            preset: TestPreset,
            #[serde(flatten)]
            test: TestConfig,
            #[serde(flatten)]
            unknown: std::collections::BTreeMap<String, serde::de::IgnoredAny>,
        }
        let raw = Raw::deserialize(d)?;
        refuse_unknown(
            &raw.unknown,
            &[fields_of::<TestPreset>(), fields_of::<TestConfig>()],
        )?;
        Ok(TestTable {
            preset: raw.preset,
            test: raw.test,
        })
    }
}

/// The scene as written: the keys of [`BiaxialConfig`], with the preset-controlled
/// ones `None` where the scene leaves them out.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct SceneFile {
    seed: Option<u64>,
    accuracy: Option<Accuracy>,
    specimen: SpecimenConfig,
    material: MaterialTable,
    test: TestTable,
    output: OutputConfig,
}

impl From<SceneFile> for BiaxialConfig {
    fn from(f: SceneFile) -> Self {
        let preset = f.accuracy.unwrap_or_default();
        let (m, t) = (f.material.preset, f.test.preset);
        BiaxialConfig {
            seed: f.seed.unwrap_or(BiaxialConfig::default().seed),
            accuracy: f.accuracy,
            specimen: f.specimen,
            material: MaterialConfig {
                solid: f.material.solid,
                damping: f.material.damping,
                time_step_factor: m.time_step_factor.unwrap_or(preset.time_step_factor()),
            },
            test: TestConfig {
                inertial_number: t.inertial_number.unwrap_or(preset.inertial_number()),
                consolidation_inertial_number: t
                    .consolidation_inertial_number
                    .unwrap_or(preset.inertial_number()),
                ..f.test.test
            },
            output: f.output,
        }
    }
}

impl BiaxialConfig {
    /// The paper preset with an accuracy preset's values (`granhet biaxial --accuracy`).
    pub fn with_accuracy(accuracy: Accuracy) -> Self {
        BiaxialConfig::from(SceneFile {
            accuracy: Some(accuracy),
            ..SceneFile::default()
        })
    }

    /// The configuration of a scene text read with `accuracy` in place of the preset
    /// the scene names (`granhet run --accuracy`): keys the scene gives explicitly still
    /// win. Not validated (see [`BiaxialConfig::validate`]).
    pub fn from_scene_with_accuracy(
        text: &str,
        accuracy: Accuracy,
    ) -> Result<Self, toml::de::Error> {
        let mut table: toml::Table = toml::from_str(text)?;
        table.insert(
            "accuracy".to_string(),
            toml::Value::String(accuracy.name().to_string()),
        );
        table.try_into()
    }
}

/// Largest solid fraction of identical disks (the hexagonal packing), `pi / (2 sqrt 3)`.
pub const HEXAGONAL_SOLID_FRACTION: f64 = 0.906_899_682_117_108_9;

/// Largest placement solid fraction allowed for random placement [choice]: below the
/// random-sequential-addition jamming limit of disks (0.547) with a margin, so
/// rejection sampling finishes.
pub const MAX_PLACEMENT_FRACTION: f64 = 0.45;

fn bad(field: &'static str, value: impl ToString, reason: &'static str) -> ProtocolError {
    ProtocolError::InvalidParameter {
        field,
        value: value.to_string(),
        reason,
    }
}

/// A scene-level check's error under the key it names.
fn scene_check(r: crate::error::Result<()>) -> Result<(), ProtocolError> {
    r.map_err(|e| match e {
        crate::DemError::InvalidParameter {
            field,
            value,
            reason,
        } => ProtocolError::InvalidParameter {
            field,
            value,
            reason,
        },
        other => ProtocolError::Dem(other),
    })
}

fn positive(field: &'static str, v: f64) -> Result<(), ProtocolError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, v, "must be finite and > 0"))
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ProtocolError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(field, v, "must be finite and >= 0"))
    }
}

/// Peak memory per disk of a run, bytes, for the messages of the limits: about 400,
/// measured on a frictional 46,400-disk scene (397 to 409).
pub const BYTES_PER_PARTICLE: f64 = 400.0;

/// Fewest steps between checkpoints.
pub const MIN_CHECKPOINT_INTERVAL: u64 = 100;

/// Most snapshot strains of a scene [choice].
pub const MAX_SNAPSHOTS: usize = 10_000;

/// Most time-series rows a shearing may imply [choice]: every row is kept in memory
/// (248 bytes) and in each checkpoint, so 10 million are 2.5 GB.
pub const MAX_ROWS: f64 = 1e7;

impl SpecimenConfig {
    /// Disks the specimen will hold, estimated from its keys alone (nothing is
    /// allocated), at least as many as it will hold: for the random kind the solid
    /// area `(1 - porosity) w h` over the smallest disk's area, for the hexagonal kind
    /// the lattice's rows times sites per row. In floating point, so no count wraps.
    pub fn particle_estimate(&self) -> f64 {
        let (w, h) = (self.width, self.height);
        match self.kind {
            SpecimenKind::Random | SpecimenKind::Given => {
                let a = std::f64::consts::PI * self.radius_min * self.radius_min;
                ((1.0 - self.porosity) * w * h / a).ceil().max(1.0)
            }
            SpecimenKind::Hexagonal => {
                let r = self.radius_max;
                let s = 2.0 * r * (1.0 + std::f64::consts::SQRT_2 * self.perturbation);
                let row = s * 3f64.sqrt() / 2.0;
                (w / s + 1.0).floor() * (h / row + 1.0).floor()
            }
        }
    }

    /// Cells of the random placement's grid (one per placed diameter).
    fn placement_cells(&self) -> f64 {
        if self.kind != SpecimenKind::Random {
            return 0.0;
        }
        let cell = 2.0 * self.radius_max * self.initial_radius_factor;
        (self.width / cell).floor().max(1.0) * (self.height / cell).floor().max(1.0)
    }
}

impl BiaxialConfig {
    /// Valid values that are most likely a unit slip, each as a sentence naming its
    /// key: a confining stress below 1 kPa (stresses are in Pa; the paper's 300 kPa
    /// is `300e3`, and `300` runs a test a thousand times softer).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let p = self.test.confining_stress;
        if p < 1e3 {
            out.push(format!(
                "test.confining_stress = {p} Pa is below 1 kPa: stresses are in Pa \
                 (300 kPa is 300e3)"
            ));
        }
        out
    }

    /// Checks every parameter; the error names the first bad one by its TOML key.
    pub fn validate(&self) -> Result<(), ProtocolError> {
        let s = &self.specimen;
        positive("specimen.width", s.width)?;
        positive("specimen.height", s.height)?;
        positive("specimen.radius_min", s.radius_min)?;
        positive("specimen.radius_max", s.radius_max)?;
        if s.radius_max < s.radius_min {
            return Err(bad(
                "specimen.radius_max",
                s.radius_max,
                "must be >= specimen.radius_min",
            ));
        }
        if 2.0 * s.radius_max > s.width.min(s.height) {
            return Err(bad(
                "specimen.radius_max",
                s.radius_max,
                "the box is too small for one particle (2 * radius_max > min(width, height))",
            ));
        }
        if !(s.porosity.is_finite() && s.porosity < 1.0) {
            return Err(bad("specimen.porosity", s.porosity, "must be < 1"));
        }
        if s.kind == SpecimenKind::Random && s.porosity <= 1.0 - HEXAGONAL_SOLID_FRACTION {
            return Err(bad(
                "specimen.porosity",
                s.porosity,
                "cannot be reached: below 0.0931, the porosity of the densest (hexagonal) packing of disks",
            ));
        }
        if !(s.initial_radius_factor.is_finite()
            && s.initial_radius_factor > 0.0
            && s.initial_radius_factor <= 1.0)
        {
            return Err(bad(
                "specimen.initial_radius_factor",
                s.initial_radius_factor,
                "must be in (0, 1]",
            ));
        }
        if s.kind == SpecimenKind::Random
            && (1.0 - s.porosity) * s.initial_radius_factor.powi(2) > MAX_PLACEMENT_FRACTION
        {
            return Err(bad(
                "specimen.initial_radius_factor",
                s.initial_radius_factor,
                "too large for random placement: (1 - porosity) * factor^2 must be <= 0.45",
            ));
        }
        if s.expansion_stages == 0 {
            return Err(bad("specimen.expansion_stages", 0, "must be >= 1"));
        }
        non_negative("specimen.friction", s.friction)?;
        positive("specimen.equilibrium_ratio", s.equilibrium_ratio)?;
        if !(s.perturbation.is_finite() && (0.0..=0.5).contains(&s.perturbation)) {
            return Err(bad(
                "specimen.perturbation",
                s.perturbation,
                "must be in [0, 0.5] radii",
            ));
        }
        if !(s.vacancies.is_finite() && (0.0..=0.5).contains(&s.vacancies)) {
            return Err(bad(
                "specimen.vacancies",
                s.vacancies,
                "must be in [0, 0.5]",
            ));
        }
        if s.max_attempts == 0 {
            return Err(bad("specimen.max_attempts", 0, "must be >= 1"));
        }
        let n = s.particle_estimate();
        if n > s.max_particles as f64 {
            return Err(ProtocolError::Limit {
                field: "specimen.max_particles",
                message: format!(
                    "a {} m x {} m box of disks of radius {} m holds about {n:.3e} of them, about {:.3e} bytes of memory; the limit is {}: shrink the box, enlarge the disks, or raise specimen.max_particles on a machine with the memory",
                    s.width,
                    s.height,
                    s.radius_min,
                    n * BYTES_PER_PARTICLE,
                    s.max_particles
                ),
            });
        }
        let cells = s.placement_cells();
        // In floating point: `4 * max_particles` wraps past 2^62 as an integer.
        let most_cells = 4.0 * s.max_particles.max(1) as f64;
        if cells > most_cells {
            return Err(ProtocolError::Limit {
                field: "specimen.initial_radius_factor",
                message: format!(
                    "placement would need a grid of about {cells:.3e} cells (one per placed diameter, 2 radius_max initial_radius_factor); at most 4 specimen.max_particles = {most_cells:.0}: raise specimen.initial_radius_factor"
                ),
            });
        }
        let m = &self.material;
        scene_check(m.solid.validate())?;
        scene_check(m.damping.validate(&DampingKeys::CONFIG))?;
        scene_check(crate::scene::validate_model(
            &m.solid,
            &m.damping,
            &DampingKeys::CONFIG,
        ))?;
        if m.solid.model == crate::scene::ContactModel::Linear
            && self.test.shear_viscous_damping > 0.0
        {
            return Err(bad(
                "test.shear_viscous_damping",
                self.test.shear_viscous_damping,
                "is Hertz's viscous damping; the linear model takes \
                 material.normal_damping_ratio",
            ));
        }
        if !(m.time_step_factor.is_finite()
            && m.time_step_factor > 0.0
            && m.time_step_factor <= 1.0)
        {
            return Err(bad(
                "material.time_step_factor",
                m.time_step_factor,
                "must be in (0, 1]",
            ));
        }
        let t = &self.test;
        positive("test.confining_stress", t.confining_stress)?;
        if let Some(r) = t.strain_rate {
            positive("test.strain_rate", r)?;
        }
        positive("test.inertial_number", t.inertial_number)?;
        positive(
            "test.consolidation_inertial_number",
            t.consolidation_inertial_number,
        )?;
        if !(t.final_strain.is_finite() && t.final_strain > 0.0 && t.final_strain < 0.5) {
            return Err(bad(
                "test.final_strain",
                t.final_strain,
                "must be in (0, 0.5)",
            ));
        }
        if !(t.servo_alpha.is_finite() && t.servo_alpha > 0.0 && t.servo_alpha <= 1.0) {
            return Err(bad("test.servo_alpha", t.servo_alpha, "must be in (0, 1]"));
        }
        if !(t.servo_integral_steps.is_finite()
            && (t.servo_integral_steps == 0.0 || t.servo_integral_steps >= 1.0))
        {
            return Err(bad(
                "test.servo_integral_steps",
                t.servo_integral_steps,
                "must be 0 (off) or at least 1",
            ));
        }
        if let Some(v) = t.servo_max_speed {
            positive("test.servo_max_speed", v)?;
        }
        if !(t.shear_servo_cap.is_finite() && t.shear_servo_cap >= 1.0) {
            return Err(bad(
                "test.shear_servo_cap",
                t.shear_servo_cap,
                "must be finite and >= 1 (a multiple of the consolidation's cap)",
            ));
        }
        positive("test.stress_tolerance", t.stress_tolerance)?;
        positive("test.equilibrium_ratio", t.equilibrium_ratio)?;
        if t.check_interval == 0 {
            return Err(bad("test.check_interval", 0, "must be >= 1"));
        }
        if t.max_phase_steps == 0 {
            return Err(bad("test.max_phase_steps", 0, "must be >= 1"));
        }
        if t.max_shear_steps == 0 {
            return Err(bad("test.max_shear_steps", 0, "must be >= 1"));
        }
        if let Some(f) = t.interior_margin
            && !(f.is_finite() && (0.0..0.5).contains(&f))
        {
            return Err(bad("test.interior_margin", f, "must be in [0, 0.5)"));
        }
        non_negative(
            "test.interior_margin_diameters",
            t.interior_margin_diameters,
        )?;
        if !(t.shear_damping.is_finite() && (0.0..1.0).contains(&t.shear_damping)) {
            return Err(bad(
                "test.shear_damping",
                t.shear_damping,
                "must be in [0, 1)",
            ));
        }
        non_negative("test.shear_viscous_damping", t.shear_viscous_damping)?;
        if !(t.ramp_strain.is_finite() && (0.0..t.final_strain).contains(&t.ramp_strain)) {
            return Err(bad(
                "test.ramp_strain",
                t.ramp_strain,
                "must be finite, >= 0 and below test.final_strain",
            ));
        }
        let o = &self.output;
        if o.record_interval == 0 {
            return Err(bad("output.record_interval", 0, "must be >= 1"));
        }
        if o.checkpoint_interval < MIN_CHECKPOINT_INTERVAL {
            return Err(bad(
                "output.checkpoint_interval",
                o.checkpoint_interval,
                "must be >= 100: each checkpoint is a synced file of the whole state",
            ));
        }
        if o.snapshot_strains.len() > MAX_SNAPSHOTS {
            return Err(ProtocolError::Limit {
                field: "output.snapshot_strains",
                message: format!(
                    "{} snapshots asked for; at most {MAX_SNAPSHOTS} (each holds every disk and contact)",
                    o.snapshot_strains.len()
                ),
            });
        }
        if !(1..=1000).contains(&o.checkpoints_kept) {
            return Err(bad(
                "output.checkpoints_kept",
                o.checkpoints_kept as f64,
                "must be 1 to 1000",
            ));
        }
        non_negative("output.strain_interval", o.strain_interval)?;
        let mut last = -1.0;
        for &e in &o.snapshot_strains {
            if !(e.is_finite() && e >= 0.0 && e > last) {
                return Err(bad(
                    "output.snapshot_strains",
                    e,
                    "must be finite, >= 0 and strictly increasing",
                ));
            }
            last = e;
        }
        Ok(())
    }

    /// Makes the shearing that of files written before the shearing keys existed
    /// (format version 1): local damping `material.local_damping` of the absolute
    /// velocity, viscous damping `material.viscous_damping`, full platen speed at
    /// once, no rows by strain. A run resumed from such a file continues as it
    /// started.
    pub fn legacy_shearing(&mut self) {
        self.test.shear_damping = self.material.damping.local;
        self.test.shear_damping_frame = DampingFrame::Absolute;
        self.test.shear_viscous_damping = self.material.damping.viscous_normal;
        self.test.ramp_strain = 0.0;
        self.test.shear_servo_cap = 1.0;
        self.output.strain_interval = 0.0;
        if self.test.interior_margin.is_none() {
            self.test.interior_margin = Some(0.1);
        }
    }

    /// The interior margins `[mx, my]`, m, of a specimen `width` x `height`.
    pub fn interior_margins(&self, width: f64, height: f64) -> [f64; 2] {
        match self.test.interior_margin {
            Some(f) => [f * width, f * height],
            None => {
                // At most a quarter of the side, so a specimen a few disks across
                // keeps an interior.
                let m = 2.0 * self.mean_radius() * self.test.interior_margin_diameters;
                [m.min(0.25 * width), m.min(0.25 * height)]
            }
        }
    }

    /// Mean radius of the size distribution, m.
    pub fn mean_radius(&self) -> f64 {
        0.5 * (self.specimen.radius_min + self.specimen.radius_max)
    }

    /// The consolidation's servo speed cap, m/s: `test.servo_max_speed`, or the
    /// strain rate of `test.consolidation_inertial_number` times the specimen's height.
    pub fn consolidation_servo_cap(&self) -> f64 {
        self.test.servo_max_speed.unwrap_or_else(|| {
            self.rate_of(self.test.consolidation_inertial_number) * self.specimen.height
        })
    }

    /// Makes the consolidation of files written before
    /// `test.consolidation_inertial_number` existed: the servo cap was then the
    /// shearing's strain rate times the height. A run resumed from such a file
    /// continues as it started.
    pub fn legacy_consolidation(&mut self) {
        if self.test.servo_max_speed.is_none() {
            self.test.servo_max_speed = Some(self.strain_rate() * self.specimen.height);
        }
    }

    /// The strain rate whose inertial number `rate d sqrt(rho / p)` at the confining
    /// stress is `inertial`, 1/s (`d` the mean diameter).
    fn rate_of(&self, inertial: f64) -> f64 {
        let d = 2.0 * self.mean_radius();
        inertial / (d * (self.material.solid.density / self.test.confining_stress).sqrt())
    }

    /// The axial strain rate in force, 1/s: the given one, or the one whose inertial
    /// number `rate d sqrt(rho / p)` at the confining stress is `test.inertial_number`
    /// (`d` the mean diameter).
    pub fn strain_rate(&self) -> f64 {
        self.test
            .strain_rate
            .unwrap_or_else(|| self.rate_of(self.test.inertial_number))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_confining_stress_in_kpa_is_warned_of_by_its_key() {
        let mut c = super::BiaxialConfig::default();
        assert!(c.warnings().is_empty());
        c.test.confining_stress = 300.0;
        let w = c.warnings();
        assert_eq!(w.len(), 1);
        assert!(
            w[0].starts_with("test.confining_stress = 300 Pa"),
            "{}",
            w[0]
        );
    }

    use super::*;
    use crate::io::{IoError, parse_scene, scene_to_toml};

    fn scene(text: &str) -> BiaxialConfig {
        parse_scene(text, "test").unwrap()
    }

    #[test]
    fn a_scene_without_a_preset_is_the_default_preset() {
        let cfg = scene("seed = 1\n");
        assert_eq!(cfg, BiaxialConfig::default());
        assert_eq!(
            cfg.material.time_step_factor,
            Accuracy::Default.time_step_factor()
        );
        assert_eq!(
            cfg.test.inertial_number,
            Accuracy::Default.inertial_number()
        );
        // Naming `default` gives the same values (and records the name).
        let named = scene("accuracy = \"default\"\n");
        assert_eq!(named.accuracy, Some(Accuracy::Default));
        assert_eq!(named.material, cfg.material);
        assert_eq!(named.test, cfg.test);
    }

    #[test]
    fn the_consolidation_rate_is_the_presets_whatever_the_shearing_rate() {
        let base = scene("seed = 1\n");
        for text in [
            "[test]\ninertial_number = 1e-5\n",
            "[test]\nstrain_rate = 0.5\n",
        ] {
            let cfg = scene(text);
            assert_ne!(cfg.strain_rate(), base.strain_rate(), "{text}");
            assert_eq!(
                cfg.consolidation_servo_cap().to_bits(),
                base.consolidation_servo_cap().to_bits(),
                "{text}"
            );
        }
        // The cap is the consolidation rate's strain rate times the height, with the
        // operations of the shearing's rate (so a scene at that rate gets the float).
        let at = scene("[test]\ninertial_number = 1e-4\n");
        assert_eq!(
            base.consolidation_servo_cap(),
            at.strain_rate() * at.specimen.height
        );
        let fast = scene("accuracy = \"fast\"\n[test]\ninertial_number = 1e-4\n");
        let ratio = fast.consolidation_servo_cap() / base.consolidation_servo_cap();
        assert!((ratio - 10.0).abs() < 1e-12, "fast preset: {ratio}");
        // Explicit keys win: the cap itself, then the consolidation's inertial number.
        let cap = scene("[test]\nservo_max_speed = 0.25\nconsolidation_inertial_number = 1e-3\n");
        assert_eq!(cap.consolidation_servo_cap(), 0.25);
        let own = scene("[test]\nconsolidation_inertial_number = 1e-5\n");
        let tenth = scene("[test]\ninertial_number = 1e-5\n");
        assert_eq!(
            own.consolidation_servo_cap(),
            tenth.strain_rate() * tenth.specimen.height
        );
        // A file without the key: the cap of its shearing's rate, as it was written.
        let mut old = scene("[test]\ninertial_number = 1e-3\n");
        old.legacy_consolidation();
        assert_eq!(
            old.consolidation_servo_cap(),
            old.strain_rate() * old.specimen.height
        );
        assert!(matches!(
            parse_scene("[test]\nconsolidation_inertial_number = 0\n", "test"),
            Err(IoError::Scene { key: Some(k), .. }) if k == "test.consolidation_inertial_number"
        ));
    }

    #[test]
    fn each_preset_supplies_its_values() {
        for a in Accuracy::ALL {
            let cfg = scene(&format!("accuracy = \"{a}\"\n[material]\nkn = 4e9\n"));
            assert_eq!(cfg.accuracy, Some(a));
            assert_eq!(cfg.material.time_step_factor, a.time_step_factor(), "{a}");
            assert_eq!(cfg.test.inertial_number, a.inertial_number(), "{a}");
            assert_eq!(
                cfg.test.consolidation_inertial_number,
                a.inertial_number(),
                "{a}"
            );
            assert_eq!(cfg.material.solid.kn, 4e9);
            assert_eq!(BiaxialConfig::with_accuracy(a), {
                let mut c = cfg.clone();
                c.material.solid.kn = 5e9;
                c
            });
        }
        // Ordered from fast to accurate: no preset takes a larger step or a faster rate
        // than the one before it, and each differs from its neighbour in something.
        for w in Accuracy::ALL.windows(2) {
            let (a, b) = (w[0], w[1]);
            assert!(a.time_step_factor() >= b.time_step_factor(), "{a} {b}");
            assert!(a.inertial_number() >= b.inertial_number(), "{a} {b}");
            assert!(
                a.time_step_factor() > b.time_step_factor()
                    || a.inertial_number() > b.inertial_number(),
                "{a} {b}"
            );
        }
        // The default preset is the configuration's default.
        let d = BiaxialConfig::default();
        assert_eq!(
            Accuracy::Default.time_step_factor(),
            d.material.time_step_factor
        );
        assert_eq!(Accuracy::Default.inertial_number(), d.test.inertial_number);
    }

    #[test]
    fn explicit_values_win_over_the_preset() {
        // 0.2 and 1e-3 are the default preset's values: given explicitly they must
        // still win over `fast`.
        let cfg = scene(
            "accuracy = \"fast\"\n[material]\ntime_step_factor = 0.2\n[test]\ninertial_number = 1e-3\n",
        );
        assert_eq!(cfg.material.time_step_factor, 0.2);
        assert_eq!(cfg.test.inertial_number, 1e-3);
        // One explicit, the other from the preset.
        let cfg = scene("accuracy = \"accurate\"\n[test]\ninertial_number = 5e-3\n");
        assert_eq!(
            cfg.material.time_step_factor,
            Accuracy::Accurate.time_step_factor()
        );
        assert_eq!(cfg.test.inertial_number, 5e-3);
        // An explicit strain rate overrides the preset's inertial number.
        let cfg = scene("accuracy = \"fast\"\n[test]\nstrain_rate = 0.5\n");
        assert_eq!(cfg.strain_rate(), 0.5);
    }

    #[test]
    fn a_preset_given_in_place_of_the_scenes_keeps_explicit_values() {
        let text = "accuracy = \"fast\"\n[material]\ntime_step_factor = 0.3\n";
        let cfg = BiaxialConfig::from_scene_with_accuracy(text, Accuracy::Accurate).unwrap();
        assert_eq!(cfg.accuracy, Some(Accuracy::Accurate));
        assert_eq!(cfg.material.time_step_factor, 0.3);
        assert_eq!(
            cfg.test.inertial_number,
            Accuracy::Accurate.inertial_number()
        );
        let plain = BiaxialConfig::from_scene_with_accuracy("", Accuracy::Fast).unwrap();
        assert_eq!(plain, BiaxialConfig::with_accuracy(Accuracy::Fast));
    }

    #[test]
    fn preset_scenes_round_trip() {
        for a in Accuracy::ALL {
            let cfg = scene(&format!(
                "accuracy = \"{a}\"\n[test]\ninertial_number = 2e-3\n"
            ));
            let back = parse_scene(&scene_to_toml(&cfg), "round trip").unwrap();
            assert_eq!(back, cfg);
        }
    }

    #[test]
    fn unknown_preset_names_are_typed_errors() {
        assert_eq!(
            "fastest".parse::<Accuracy>(),
            Err(UnknownAccuracy {
                name: "fastest".to_string()
            })
        );
        assert_eq!("accurate".parse::<Accuracy>(), Ok(Accuracy::Accurate));
        match parse_scene("seed = 2\naccuracy = \"fastest\"\n", "test") {
            Err(IoError::Scene {
                line, key, message, ..
            }) => {
                assert_eq!(line, Some(2), "{message}");
                assert_eq!(key.as_deref(), Some("accuracy"), "{message}");
                assert!(message.contains("fastest"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn nan_is_not_an_explicit_value() {
        match parse_scene("[material]\ntime_step_factor = nan\n", "test") {
            Err(IoError::Scene { key, message, .. }) => {
                assert_eq!(
                    key.as_deref(),
                    Some("material.time_step_factor"),
                    "{message}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
}
