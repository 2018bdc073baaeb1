//! A [`ProtocolState`] as a list of named arrays (the datasets of a checkpoint) and
//! back, exactly: every float is stored as the same `f64`, every integer as `i64`
//! (the seed and the generator's state words, unsigned 64-bit values, by their bit
//! pattern; counts checked on the way back). An `Option` is an array of length 0 or 1
//! (or of its width).
//!
//! The scalars of the state are datasets of their own, named after their fields: a
//! struct's as `prefix.field` (`energy.kinetic_translation`, `law.kn`,
//! `stats.contacts`; declared once per struct by `named_fields!`), the simulation's
//! and the protocol's by their field names (`dt`, `step`, `phase_steps`). The
//! writers before run file format 4 (checkpoints of version 1, simulation files of
//! version 1) stored them as positional vectors (`law`, `clock`, `counters`,
//! `energy`, ...); [`from_version_1`] names their elements when such a state is
//! read, whatever the file's label: a run of format 1 to 3 resumed by this version
//! keeps its format number (which says how its scene reads) and ends with states in
//! the named layout.

use std::collections::BTreeMap;

use crate::protocol::{Phase, ProtocolState, Reference};
use crate::scene::{
    ContactConvention, ContactModel, Limits, Neighbor, Physics, RollingResistance, TimeStep,
};
use crate::state::{EnergyBalance, StepStats, WallState};
use crate::{ContactLaw, ListState, SimState};

use super::IoError;

/// The values of one array.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Floats.
    F64(Vec<f64>),
    /// Integers.
    I64(Vec<i64>),
}

/// A named array of `rows x cols` values, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedArray {
    /// Dataset name.
    pub name: &'static str,
    /// Columns (1 for a vector).
    pub cols: usize,
    /// The values.
    pub values: Values,
}

fn f(name: &'static str, cols: usize, v: Vec<f64>) -> NamedArray {
    NamedArray {
        name,
        cols,
        values: Values::F64(v),
    }
}

fn i(name: &'static str, cols: usize, v: Vec<i64>) -> NamedArray {
    NamedArray {
        name,
        cols,
        values: Values::I64(v),
    }
}

fn flat2(v: &[[f64; 2]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

fn opt(v: Option<f64>) -> Vec<f64> {
    v.into_iter().collect()
}

/// A value stored as a dataset of its own.
trait Scalar: Sized {
    /// The dataset's values.
    fn values(self) -> Values;
    /// The value of dataset `name`, checked.
    fn read(lk: &Lookup, name: &'static str) -> Result<Self, IoError>;
}

impl Scalar for f64 {
    fn values(self) -> Values {
        Values::F64(vec![self])
    }
    fn read(lk: &Lookup, name: &'static str) -> Result<Self, IoError> {
        Ok(lk.fixed::<1>(name)?[0])
    }
}

impl Scalar for Option<f64> {
    fn values(self) -> Values {
        Values::F64(opt(self))
    }
    fn read(lk: &Lookup, name: &'static str) -> Result<Self, IoError> {
        lk.option(name)
    }
}

impl Scalar for bool {
    fn values(self) -> Values {
        Values::I64(vec![i64::from(self)])
    }
    fn read(lk: &Lookup, name: &'static str) -> Result<Self, IoError> {
        Ok(lk.fixed_i::<1>(name)?[0] != 0)
    }
}

/// Counts: stored as `i64`, read back checked (a negative count is an error naming
/// the dataset).
macro_rules! scalar_count {
    ($($t:ty),+) => {$(
        impl Scalar for $t {
            fn values(self) -> Values {
                Values::I64(vec![self as i64])
            }
            fn read(lk: &Lookup, name: &'static str) -> Result<Self, IoError> {
                one(name, lk.fixed_i::<1>(name)?[0])
            }
        }
    )+};
}
scalar_count!(u32, u64, usize);

/// Rolling resistance: `[stiffness, damping, friction]`, empty when there is none.
impl Scalar for Option<RollingResistance> {
    fn values(self) -> Values {
        Values::F64(self.map_or(vec![], |r| vec![r.stiffness, r.damping, r.friction]))
    }
    fn read(lk: &Lookup, name: &'static str) -> Result<Self, IoError> {
        match lk.f(name)?.as_slice() {
            [] => Ok(None),
            &[stiffness, damping, friction] => Ok(Some(RollingResistance {
                stiffness,
                damping,
                friction,
            })),
            _ => Err(IoError::Checkpoint(format!(
                "dataset `{name}` must hold 0 or 3 values"
            ))),
        }
    }
}

fn scalar(name: &'static str, v: impl Scalar) -> NamedArray {
    NamedArray {
        name,
        cols: 1,
        values: v.values(),
    }
}

/// A struct of scalars stored field by field.
trait NamedFields: Sized {
    /// One dataset per field, `prefix.field`.
    fn arrays(&self, out: &mut Vec<NamedArray>);
    /// The struct from its datasets.
    fn read(lk: &Lookup) -> Result<Self, IoError>;
}

/// Declares the datasets of a struct of scalars: `named_fields!(Type, "prefix",
/// field, ...)` writes dataset `prefix.field` for each field and reads them back into
/// a struct literal, so a field left out of the list does not compile.
macro_rules! named_fields {
    ($ty:ty, $prefix:literal, $($field:ident),+ $(,)?) => {
        impl NamedFields for $ty {
            fn arrays(&self, out: &mut Vec<NamedArray>) {
                $(out.push(scalar(concat!($prefix, ".", stringify!($field)), self.$field));)+
            }
            fn read(lk: &Lookup) -> Result<Self, IoError> {
                Ok(Self {
                    $($field: Scalar::read(lk, concat!($prefix, ".", stringify!($field)))?,)+
                })
            }
        }
    };
}

named_fields!(
    ContactLaw,
    "law",
    kn,
    ks,
    friction,
    wall_friction,
    viscous_normal,
    normal_ratio,
    shear_ratio,
    rolling,
);
named_fields!(Limits, "limits", max_overlap_ratio, energy_growth);
named_fields!(Neighbor, "neighbor", skin, sort_interval, dt_check_interval);
named_fields!(
    Physics,
    "physics",
    friction,
    rotation,
    viscous_damping,
    rolling,
    track_energy,
);
named_fields!(
    StepStats,
    "stats",
    contacts,
    wall_contacts,
    sliding,
    sum_normal_force,
    sum_unbalanced_force,
    max_overlap_ratio,
    kinetic_energy,
);
named_fields!(
    EnergyBalance,
    "energy",
    kinetic_translation,
    kinetic_rotation,
    elastic_normal,
    elastic_tangential,
    dissipated_friction,
    dissipated_local_damping,
    dissipated_viscous,
    external_work,
    tangential_coupling,
    elastic_rolling,
    dissipated_rolling,
);

/// The arrays of a checkpoint.
pub fn to_arrays(p: &ProtocolState) -> Vec<NamedArray> {
    let mut arrays = sim_arrays(&p.sim);
    arrays.extend([
        i("phase", 1, vec![p.phase.code()]),
        scalar("phase_steps", p.phase_steps),
        scalar("stage", p.stage),
        scalar("next_snapshot", p.next_snapshot),
        f("stage_factor", 1, vec![p.stage_factor]),
        f(
            "reference",
            1,
            p.reference
                .map_or(vec![], |r| vec![r.height, r.width, r.step as f64, r.time]),
        ),
        i("rng", 1, p.rng.iter().map(|&x| x as i64).collect()),
        f("servo_integral", 1, p.servo_integral.to_vec()),
        scalar("strain_rows", p.strain_rows),
    ]);
    arrays
}

/// The arrays of a simulation's state (every dataset of a checkpoint but the
/// protocol's).
pub fn sim_arrays(s: &SimState) -> Vec<NamedArray> {
    let l = &s.lists;
    let (ts_kind, ts_a, ts_ref) = match s.time_step {
        TimeStep::Auto {
            factor,
            reference_pressure,
        } => (0, factor, reference_pressure),
        TimeStep::Fixed(dt) => (1, dt, None),
    };
    let mut arrays = vec![
        i("id", 1, s.id.iter().map(|&x| x as i64).collect()),
        f("pos", 2, flat2(&s.pos)),
        f("vel", 2, flat2(&s.vel)),
        f("spin", 1, s.spin.clone()),
        f("angle", 1, s.angle.clone()),
        f("force", 2, flat2(&s.force)),
        f("torque", 1, s.torque.clone()),
        f("radius", 1, s.radius.clone()),
        f("inv_mass", 1, s.inv_mass.clone()),
        f("inv_inertia", 1, s.inv_inertia.clone()),
        i(
            "image",
            2,
            s.image.iter().flatten().map(|&x| x as i64).collect(),
        ),
        f("ref_pos", 2, flat2(&s.ref_pos)),
        f(
            "wall_point",
            2,
            s.walls.iter().flat_map(|w| w.point).collect(),
        ),
        f(
            "wall_normal",
            2,
            s.walls.iter().flat_map(|w| w.normal).collect(),
        ),
        f(
            "wall_velocity",
            2,
            s.walls.iter().flat_map(|w| w.velocity).collect(),
        ),
        f(
            "wall_force",
            2,
            s.walls.iter().flat_map(|w| w.force).collect(),
        ),
        i(
            "wall_contacts",
            1,
            s.walls.iter().map(|w| w.contacts as i64).collect(),
        ),
        f(
            "wall_stiffness",
            1,
            s.walls.iter().map(|w| w.stiffness).collect(),
        ),
        f("wall_ref_point", 2, flat2(&s.wall_ref_points)),
        f(
            "damp_impulse",
            3,
            s.damp_impulse.iter().flatten().copied().collect(),
        ),
        f("local_damping", 1, vec![s.local_damping]),
        f(
            "damping_flow",
            1,
            s.damping_flow.map_or(vec![], |v| v.to_vec()),
        ),
        f("gravity", 1, s.gravity.to_vec()),
        f(
            "periodic_x",
            1,
            s.periodic[0].map_or(vec![], |v| v.to_vec()),
        ),
        f(
            "periodic_y",
            1,
            s.periodic[1].map_or(vec![], |v| v.to_vec()),
        ),
        f("skin", 1, vec![s.skin]),
        i("time_step_kind", 1, vec![ts_kind]),
        f("time_step_value", 1, vec![ts_a]),
        f("time_step_reference_pressure", 1, opt(ts_ref)),
        f("thickness", 1, vec![s.thickness]),
        scalar("dt", s.dt),
        scalar("dt_prev", s.dt_prev),
        scalar("time", s.time),
        scalar("step", s.step),
        scalar("rebuilds", s.rebuilds),
        scalar("needs_rebuild", s.needs_rebuild),
        // The seed by its bit pattern: every u64 is a seed.
        i("seed", 1, vec![s.seed as i64]),
        scalar("external_input_at_start", s.external_input_at_start),
        f("initial_energy", 1, opt(s.initial_energy)),
        i(
            "pairs",
            2,
            l.pairs.iter().flatten().map(|&x| x as i64).collect(),
        ),
        i(
            "pair_shift",
            1,
            l.pair_shift.iter().map(|&x| x as i64).collect(),
        ),
        f("pair_force", 2, flat2(&l.pair_force)),
        f("pair_torque", 2, flat2(&l.pair_torque)),
        f("pair_history", 2, flat2(&l.pair_history)),
        f("pair_normal_force", 1, l.pair_normal_force.clone()),
        i(
            "wall_pairs",
            2,
            l.wall_pairs.iter().flatten().map(|&x| x as i64).collect(),
        ),
        f("wall_pair_force", 2, flat2(&l.wall_force)),
        f("wall_pair_torque", 1, l.wall_torque.clone()),
        f("wall_pair_history", 2, flat2(&l.wall_history)),
        f("wall_pair_normal_force", 1, l.wall_normal_force.clone()),
    ];
    // The enums are written only when they are not the default, and the rolling
    // histories only with rolling resistance; a missing one reads as the default.
    if s.contact_convention != ContactConvention::Granhet {
        arrays.push(i("contact_convention", 1, vec![1]));
    }
    if s.contact_model != ContactModel::Hertz {
        arrays.push(i("contact_model", 1, vec![1]));
    }
    if s.law.rolling.is_some() {
        arrays.extend([
            f("pair_rolling", 1, l.pair_rolling.clone()),
            f("wall_pair_rolling", 1, l.wall_rolling.clone()),
        ]);
    }
    s.law.arrays(&mut arrays);
    s.limits.arrays(&mut arrays);
    s.neighbor.arrays(&mut arrays);
    s.physics.arrays(&mut arrays);
    s.stats.arrays(&mut arrays);
    s.energy.arrays(&mut arrays);
    arrays
}

/// Looks arrays up by name, checking their kind.
struct Lookup {
    map: BTreeMap<String, Values>,
}

impl Lookup {
    fn get(&self, name: &'static str) -> Result<&Values, IoError> {
        self.map
            .get(name)
            .ok_or_else(|| IoError::Checkpoint(format!("dataset `{name}` is missing")))
    }

    fn f(&self, name: &'static str) -> Result<Vec<f64>, IoError> {
        match self.get(name)? {
            Values::F64(v) => Ok(v.clone()),
            _ => Err(IoError::Checkpoint(format!("dataset `{name}` is not f64"))),
        }
    }

    fn i(&self, name: &'static str) -> Result<Vec<i64>, IoError> {
        match self.get(name)? {
            Values::I64(v) => Ok(v.clone()),
            _ => Err(IoError::Checkpoint(format!("dataset `{name}` is not i64"))),
        }
    }

    fn fixed<const N: usize>(&self, name: &'static str) -> Result<[f64; N], IoError> {
        self.f(name)?
            .try_into()
            .map_err(|_| IoError::Checkpoint(format!("dataset `{name}` must hold {N} values")))
    }

    fn fixed_i<const N: usize>(&self, name: &'static str) -> Result<[i64; N], IoError> {
        self.i(name)?
            .try_into()
            .map_err(|_| IoError::Checkpoint(format!("dataset `{name}` must hold {N} values")))
    }

    fn option(&self, name: &'static str) -> Result<Option<f64>, IoError> {
        let v = self.f(name)?;
        match v.len() {
            0 => Ok(None),
            1 => Ok(Some(v[0])),
            _ => Err(IoError::Checkpoint(format!(
                "dataset `{name}` must hold 0 or 1 values"
            ))),
        }
    }

    /// An optional array of 6 (empty when absent; a checkpoint written before the
    /// dataset existed has none, and damped the absolute velocity).
    fn flow_option(&self, name: &'static str) -> Result<Option<[f64; 6]>, IoError> {
        if !self.map.contains_key(name) {
            return Ok(None);
        }
        let v = self.f(name)?;
        match v.len() {
            0 => Ok(None),
            6 => Ok(Some([v[0], v[1], v[2], v[3], v[4], v[5]])),
            _ => Err(IoError::Checkpoint(format!(
                "dataset `{name}` must hold 0 or 6 values"
            ))),
        }
    }

    /// The contact convention: 0 or absent (the default), 1 (LAMMPS).
    fn convention(&self) -> Result<ContactConvention, IoError> {
        const NAME: &str = "contact_convention";
        if !self.map.contains_key(NAME) {
            return Ok(ContactConvention::Granhet);
        }
        match self.fixed_i::<1>(NAME)?[0] {
            0 => Ok(ContactConvention::Granhet),
            1 => Ok(ContactConvention::Lammps),
            k => Err(IoError::Checkpoint(format!(
                "dataset `{NAME}` holds {k}; 0 (granhet) or 1 (lammps) expected"
            ))),
        }
    }

    /// The normal model: 0 or absent (Hertz), 1 (linear).
    fn model(&self) -> Result<ContactModel, IoError> {
        const NAME: &str = "contact_model";
        if !self.map.contains_key(NAME) {
            return Ok(ContactModel::Hertz);
        }
        match self.fixed_i::<1>(NAME)?[0] {
            0 => Ok(ContactModel::Hertz),
            1 => Ok(ContactModel::Linear),
            k => Err(IoError::Checkpoint(format!(
                "dataset `{NAME}` holds {k}; 0 (hertz) or 1 (linear) expected"
            ))),
        }
    }

    /// An array written only with rolling physics (empty when absent).
    fn or_empty(&self, name: &'static str) -> Result<Vec<f64>, IoError> {
        if self.map.contains_key(name) {
            self.f(name)
        } else {
            Ok(Vec::new())
        }
    }

    fn pair_option(&self, name: &'static str) -> Result<Option<[f64; 2]>, IoError> {
        let v = self.f(name)?;
        match v.len() {
            0 => Ok(None),
            2 => Ok(Some([v[0], v[1]])),
            _ => Err(IoError::Checkpoint(format!(
                "dataset `{name}` must hold 0 or 2 values"
            ))),
        }
    }
}

fn pairs_f(v: Vec<f64>) -> Vec<[f64; 2]> {
    v.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}

/// `v` converted to `T`, every value checked: a value that does not fit (a negative
/// id, an image past `i32`) is an error naming the dataset, never a truncation.
fn conv<T: TryFrom<i64>>(name: &'static str, v: Vec<i64>) -> Result<Vec<T>, IoError> {
    v.into_iter()
        .map(|x| {
            T::try_from(x).map_err(|_| {
                IoError::Checkpoint(format!(
                    "dataset `{name}` holds {x}, out of the range of its values"
                ))
            })
        })
        .collect()
}

fn one<T: TryFrom<i64>>(name: &'static str, x: i64) -> Result<T, IoError> {
    Ok(conv::<T>(name, vec![x])?.remove(0))
}

fn pairs_u32(name: &'static str, v: Vec<i64>) -> Result<Vec<[u32; 2]>, IoError> {
    Ok(conv::<u32>(name, v)?
        .chunks_exact(2)
        .map(|c| [c[0], c[1]])
        .collect())
}

/// Rebuilds the state from the arrays of [`to_arrays`], by name (widths are implied
/// by the names; flattened values are accepted). The arrays of format version 1 are
/// named first ([`from_version_1`]).
pub fn from_arrays(mut map: BTreeMap<String, Values>) -> Result<ProtocolState, IoError> {
    from_version_1(&mut map)?;
    let lk = Lookup { map };
    let sim = sim_from(&lk)?;
    protocol_from(&lk, sim)
}

/// A simulation's state from the arrays of [`sim_arrays`] (others are ignored), or of
/// format version 1.
pub fn sim_from_arrays(mut map: BTreeMap<String, Values>) -> Result<SimState, IoError> {
    from_version_1(&mut map)?;
    sim_from(&Lookup { map })
}

/// The positional vectors of format version 1, each with the names of its elements
/// in order and how many of them it must hold (a vector may end early where later
/// versions of that format appended an element: `physics` gained `rolling`).
const VERSION_1_VECTORS: &[(&str, usize, &[&str])] = &[
    (
        "law",
        5,
        &[
            "law.kn",
            "law.ks",
            "law.friction",
            "law.wall_friction",
            "law.viscous_normal",
        ],
    ),
    (
        "damping_ratios",
        2,
        &["law.normal_ratio", "law.shear_ratio"],
    ),
    (
        "limits",
        2,
        &["limits.max_overlap_ratio", "limits.energy_growth"],
    ),
    (
        "neighbor_intervals",
        2,
        &["neighbor.sort_interval", "neighbor.dt_check_interval"],
    ),
    (
        "physics",
        4,
        &[
            "physics.friction",
            "physics.rotation",
            "physics.viscous_damping",
            "physics.track_energy",
            "physics.rolling",
        ],
    ),
    ("clock", 3, &["dt", "dt_prev", "time"]),
    (
        "counters",
        5,
        &[
            "step",
            "rebuilds",
            "needs_rebuild",
            "seed",
            "external_input_at_start",
        ],
    ),
    (
        "stats_counts",
        3,
        &["stats.contacts", "stats.wall_contacts", "stats.sliding"],
    ),
    (
        "stats_values",
        4,
        &[
            "stats.sum_normal_force",
            "stats.sum_unbalanced_force",
            "stats.max_overlap_ratio",
            "stats.kinetic_energy",
        ],
    ),
    (
        "energy",
        9,
        &[
            "energy.kinetic_translation",
            "energy.kinetic_rotation",
            "energy.elastic_normal",
            "energy.elastic_tangential",
            "energy.dissipated_friction",
            "energy.dissipated_local_damping",
            "energy.dissipated_viscous",
            "energy.external_work",
            "energy.tangential_coupling",
        ],
    ),
    (
        "energy_rolling",
        2,
        &["energy.elastic_rolling", "energy.dissipated_rolling"],
    ),
    (
        "protocol",
        4,
        &["phase", "phase_steps", "stage", "next_snapshot"],
    ),
];

/// Datasets of format version 1 that later versions call otherwise.
const VERSION_1_RENAMED: &[(&str, &str)] = &[
    ("neighbor_skin", "neighbor.skin"),
    ("rolling", "law.rolling"),
];

/// Names the arrays of a format-version-1 state (it has `clock`, later versions
/// never do): each element of a positional vector becomes the dataset of its field,
/// renamed datasets take their names, and the values that version wrote only when
/// they were not the default (the damping ratios, rolling resistance and its
/// energies, the fifth physics flag) take the default where absent. The values
/// themselves are moved, not converted, so the state is the same bits.
pub fn from_version_1(map: &mut BTreeMap<String, Values>) -> Result<(), IoError> {
    if !map.contains_key("clock") {
        return Ok(());
    }
    for &(old, new) in VERSION_1_RENAMED {
        if let Some(v) = map.remove(old) {
            map.insert(new.to_string(), v);
        }
    }
    for &(vector, least, names) in VERSION_1_VECTORS {
        let Some(values) = map.remove(vector) else {
            continue;
        };
        let len = match &values {
            Values::F64(v) => v.len(),
            Values::I64(v) => v.len(),
        };
        if len < least || len > names.len() {
            return Err(IoError::Checkpoint(format!(
                "dataset `{vector}` (format version 1) must hold {}",
                if least == names.len() {
                    format!("{least} values")
                } else {
                    format!("{least} to {} values", names.len())
                }
            )));
        }
        for (k, name) in names.iter().enumerate().take(len) {
            let one = match &values {
                Values::F64(v) => Values::F64(vec![v[k]]),
                Values::I64(v) => Values::I64(vec![v[k]]),
            };
            map.insert(name.to_string(), one);
        }
    }
    let defaults = [
        ("law.normal_ratio", Values::F64(vec![0.0])),
        ("law.shear_ratio", Values::F64(vec![0.0])),
        ("law.rolling", Values::F64(vec![])),
        ("energy.elastic_rolling", Values::F64(vec![0.0])),
        ("energy.dissipated_rolling", Values::F64(vec![0.0])),
        ("physics.rolling", Values::I64(vec![0])),
    ];
    for (name, v) in defaults {
        map.entry(name.to_string()).or_insert(v);
    }
    Ok(())
}

fn sim_from(lk: &Lookup) -> Result<SimState, IoError> {
    let wp = pairs_f(lk.f("wall_point")?);
    let wn = pairs_f(lk.f("wall_normal")?);
    let wv = pairs_f(lk.f("wall_velocity")?);
    let wf = pairs_f(lk.f("wall_force")?);
    let wc = conv::<u32>("wall_contacts", lk.i("wall_contacts")?)?;
    let wk = lk.f("wall_stiffness")?;
    let nwall = wp.len();
    if [wn.len(), wv.len(), wf.len(), wc.len(), wk.len()]
        .iter()
        .any(|&k| k != nwall)
    {
        return Err(IoError::Checkpoint(
            "wall datasets have different lengths".into(),
        ));
    }
    let wr = pairs_f(lk.f("wall_ref_point")?);
    if wr.len() != nwall {
        return Err(IoError::Checkpoint(
            "wall datasets have different lengths".into(),
        ));
    }
    // Each wall's own copy of its reference point, as the state held it (the engine
    // takes the points from `wall_ref_points` too: the two are the same arrays).
    let walls = (0..nwall)
        .map(|k| WallState {
            point: wp[k],
            normal: wn[k],
            velocity: wv[k],
            force: wf[k],
            contacts: wc[k],
            stiffness: wk[k],
            ref_point: wr[k],
        })
        .collect();
    let ts_kind = lk.fixed_i::<1>("time_step_kind")?[0];
    let ts_value = lk.fixed::<1>("time_step_value")?[0];
    let time_step = match ts_kind {
        0 => TimeStep::Auto {
            factor: ts_value,
            reference_pressure: lk.option("time_step_reference_pressure")?,
        },
        1 => TimeStep::Fixed(ts_value),
        k => {
            return Err(IoError::Checkpoint(format!("unknown time-step kind {k}")));
        }
    };
    let sim = SimState {
        id: conv::<u32>("id", lk.i("id")?)?,
        pos: pairs_f(lk.f("pos")?),
        vel: pairs_f(lk.f("vel")?),
        spin: lk.f("spin")?,
        angle: lk.f("angle")?,
        force: pairs_f(lk.f("force")?),
        torque: lk.f("torque")?,
        radius: lk.f("radius")?,
        inv_mass: lk.f("inv_mass")?,
        inv_inertia: lk.f("inv_inertia")?,
        image: conv::<i32>("image", lk.i("image")?)?
            .chunks_exact(2)
            .map(|c| [c[0], c[1]])
            .collect(),
        ref_pos: pairs_f(lk.f("ref_pos")?),
        walls,
        wall_ref_points: wr,
        damp_impulse: lk
            .f("damp_impulse")?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        law: ContactLaw::read(lk)?,
        local_damping: lk.fixed::<1>("local_damping")?[0],
        damping_flow: lk.flow_option("damping_flow")?,
        gravity: lk.fixed::<2>("gravity")?,
        periodic: [lk.pair_option("periodic_x")?, lk.pair_option("periodic_y")?],
        skin: lk.fixed::<1>("skin")?[0],
        time_step,
        limits: Limits::read(lk)?,
        neighbor: Neighbor::read(lk)?,
        physics: Physics::read(lk)?,
        contact_convention: lk.convention()?,
        contact_model: lk.model()?,
        thickness: lk.fixed::<1>("thickness")?[0],
        dt: Scalar::read(lk, "dt")?,
        dt_prev: Scalar::read(lk, "dt_prev")?,
        time: Scalar::read(lk, "time")?,
        step: Scalar::read(lk, "step")?,
        rebuilds: Scalar::read(lk, "rebuilds")?,
        needs_rebuild: Scalar::read(lk, "needs_rebuild")?,
        seed: lk.fixed_i::<1>("seed")?[0] as u64,
        external_input_at_start: Scalar::read(lk, "external_input_at_start")?,
        stats: StepStats::read(lk)?,
        energy: EnergyBalance::read(lk)?,
        initial_energy: lk.option("initial_energy")?,
        lists: ListState {
            pairs: pairs_u32("pairs", lk.i("pairs")?)?,
            pair_shift: conv::<u8>("pair_shift", lk.i("pair_shift")?)?,
            pair_force: pairs_f(lk.f("pair_force")?),
            pair_torque: pairs_f(lk.f("pair_torque")?),
            pair_history: pairs_f(lk.f("pair_history")?),
            pair_normal_force: lk.f("pair_normal_force")?,
            wall_pairs: pairs_u32("wall_pairs", lk.i("wall_pairs")?)?,
            wall_force: pairs_f(lk.f("wall_pair_force")?),
            wall_torque: lk.f("wall_pair_torque")?,
            wall_history: pairs_f(lk.f("wall_pair_history")?),
            wall_normal_force: lk.f("wall_pair_normal_force")?,
            pair_rolling: lk.or_empty("pair_rolling")?,
            wall_rolling: lk.or_empty("wall_pair_rolling")?,
        },
    };
    Ok(sim)
}

fn protocol_from(lk: &Lookup, sim: SimState) -> Result<ProtocolState, IoError> {
    let phase = lk.fixed_i::<1>("phase")?[0];
    let reference = match lk.f("reference")?.as_slice() {
        [] => None,
        [h, w, step, time] => {
            if !(step.is_finite() && *step >= 0.0 && *step <= u64::MAX as f64) {
                return Err(IoError::Checkpoint(format!(
                    "dataset `reference` holds step {step}"
                )));
            }
            Some(Reference {
                height: *h,
                width: *w,
                step: *step as u64,
                time: *time,
            })
        }
        _ => {
            return Err(IoError::Checkpoint(
                "dataset `reference` must hold 0 or 4 values".into(),
            ));
        }
    };
    let rng = lk.fixed_i::<4>("rng")?;
    Ok(ProtocolState {
        sim,
        phase: Phase::from_code(phase)
            .ok_or_else(|| IoError::Checkpoint(format!("unknown phase code {phase}")))?,
        phase_steps: Scalar::read(lk, "phase_steps")?,
        stage: Scalar::read(lk, "stage")?,
        stage_factor: lk.fixed::<1>("stage_factor")?[0],
        reference,
        next_snapshot: Scalar::read(lk, "next_snapshot")?,
        rng: rng.map(|x| x as u64),
        // Absent from checkpoints written before rows by strain existed (they record
        // none: the legacy shearing turns them off).
        strain_rows: if lk.map.contains_key("strain_rows") {
            one("strain_rows", lk.fixed_i::<1>("strain_rows")?[0])?
        } else {
            0
        },
        servo_integral: lk.fixed::<4>("servo_integral")?,
    })
}
