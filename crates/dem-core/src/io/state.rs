//! A [`ProtocolState`] as a list of named arrays (the datasets of a checkpoint) and
//! back, exactly: every float is stored as the same `f64`, every integer as `i64`
//! (unsigned 64-bit values by their bit pattern). An `Option` is an array of length
//! 0 or 1 (or of its width).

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

/// The arrays of a checkpoint.
pub fn to_arrays(p: &ProtocolState) -> Vec<NamedArray> {
    let mut arrays = sim_arrays(&p.sim);
    arrays.extend([
        i(
            "protocol",
            1,
            vec![
                p.phase.code(),
                p.phase_steps as i64,
                p.stage as i64,
                p.next_snapshot as i64,
            ],
        ),
        f("stage_factor", 1, vec![p.stage_factor]),
        f(
            "reference",
            1,
            p.reference
                .map_or(vec![], |r| vec![r.height, r.width, r.step as f64, r.time]),
        ),
        i("rng", 1, p.rng.iter().map(|&x| x as i64).collect()),
        f("servo_integral", 1, p.servo_integral.to_vec()),
        i("strain_rows", 1, vec![p.strain_rows as i64]),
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
    let st = &s.stats;
    let e = &s.energy;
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
        f(
            "law",
            1,
            vec![
                s.law.kn,
                s.law.ks,
                s.law.friction,
                s.law.wall_friction,
                s.law.viscous_normal,
            ],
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
        f(
            "limits",
            1,
            vec![s.limits.max_overlap_ratio, s.limits.energy_growth],
        ),
        f("neighbor_skin", 1, opt(s.neighbor.skin)),
        i(
            "neighbor_intervals",
            1,
            vec![
                s.neighbor.sort_interval as i64,
                s.neighbor.dt_check_interval as i64,
            ],
        ),
        i("physics", 1, {
            let p = &s.physics;
            let mut v = vec![
                p.friction as i64,
                p.rotation as i64,
                p.viscous_damping as i64,
                p.track_energy as i64,
            ];
            // A fifth flag only where rolling is on: the files of every other run
            // keep the four they always had.
            if p.rolling {
                v.push(1);
            }
            v
        }),
        f("thickness", 1, vec![s.thickness]),
        f("clock", 1, vec![s.dt, s.dt_prev, s.time]),
        i(
            "counters",
            1,
            vec![
                s.step as i64,
                s.rebuilds as i64,
                s.needs_rebuild as i64,
                s.seed as i64,
                s.external_input_at_start as i64,
            ],
        ),
        i(
            "stats_counts",
            1,
            vec![
                st.contacts as i64,
                st.wall_contacts as i64,
                st.sliding as i64,
            ],
        ),
        f(
            "stats_values",
            1,
            vec![
                st.sum_normal_force,
                st.sum_unbalanced_force,
                st.max_overlap_ratio,
                st.kinetic_energy,
            ],
        ),
        f(
            "energy",
            1,
            vec![
                e.kinetic_translation,
                e.kinetic_rotation,
                e.elastic_normal,
                e.elastic_tangential,
                e.dissipated_friction,
                e.dissipated_local_damping,
                e.dissipated_viscous,
                e.external_work,
                e.tangential_coupling,
            ],
        ),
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
    // Written only when it is not the default, so that the checkpoints of every
    // other run keep their datasets (a missing one reads as the default).
    if s.contact_convention != ContactConvention::Granhet {
        arrays.push(i("contact_convention", 1, vec![1]));
    }
    if s.contact_model != ContactModel::Hertz {
        arrays.push(i("contact_model", 1, vec![1]));
    }
    let ratios = [s.law.normal_ratio, s.law.shear_ratio];
    if ratios != [0.0, 0.0] {
        arrays.push(f("damping_ratios", 1, ratios.to_vec()));
    }
    if let Some(r) = s.law.rolling {
        arrays.extend([
            f("rolling", 1, vec![r.stiffness, r.damping, r.friction]),
            f(
                "energy_rolling",
                1,
                vec![e.elastic_rolling, e.dissipated_rolling],
            ),
            f("pair_rolling", 1, l.pair_rolling.clone()),
            f("wall_pair_rolling", 1, l.wall_rolling.clone()),
        ]);
    }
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

    /// A dataset written only when it is not its default (`None` when absent).
    fn present<const N: usize>(&self, name: &'static str) -> Result<Option<[f64; N]>, IoError> {
        if self.map.contains_key(name) {
            self.fixed::<N>(name).map(Some)
        } else {
            Ok(None)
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
/// by the names; flattened values are accepted).
pub fn from_arrays(map: BTreeMap<String, Values>) -> Result<ProtocolState, IoError> {
    let lk = Lookup { map };
    let sim = sim_from(&lk)?;
    protocol_from(&lk, sim)
}

/// A simulation's state from the arrays of [`sim_arrays`] (others are ignored).
pub fn sim_from_arrays(map: BTreeMap<String, Values>) -> Result<SimState, IoError> {
    sim_from(&Lookup { map })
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
    let limits = lk.fixed::<2>("limits")?;
    let intervals = lk.fixed_i::<2>("neighbor_intervals")?;
    let phys = lk.i("physics")?;
    if !(phys.len() == 4 || phys.len() == 5) {
        return Err(IoError::Checkpoint(
            "dataset `physics` must hold 4 or 5 values".into(),
        ));
    }
    let rolling_physics = phys.get(4).is_some_and(|&x| x != 0);
    let rolling = lk.present::<3>("rolling")?.map(|r| RollingResistance {
        stiffness: r[0],
        damping: r[1],
        friction: r[2],
    });
    let energy_rolling = lk.present::<2>("energy_rolling")?.unwrap_or([0.0, 0.0]);
    let law = lk.fixed::<5>("law")?;
    let ratios = lk.present::<2>("damping_ratios")?.unwrap_or([0.0, 0.0]);
    let clock = lk.fixed::<3>("clock")?;
    let counters = lk.fixed_i::<5>("counters")?;
    let sc = lk.fixed_i::<3>("stats_counts")?;
    let sv = lk.fixed::<4>("stats_values")?;
    let en = lk.fixed::<9>("energy")?;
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
        law: ContactLaw {
            kn: law[0],
            ks: law[1],
            friction: law[2],
            wall_friction: law[3],
            viscous_normal: law[4],
            normal_ratio: ratios[0],
            shear_ratio: ratios[1],
            rolling,
        },
        local_damping: lk.fixed::<1>("local_damping")?[0],
        damping_flow: lk.flow_option("damping_flow")?,
        gravity: lk.fixed::<2>("gravity")?,
        periodic: [lk.pair_option("periodic_x")?, lk.pair_option("periodic_y")?],
        skin: lk.fixed::<1>("skin")?[0],
        time_step,
        limits: Limits {
            max_overlap_ratio: limits[0],
            energy_growth: limits[1],
        },
        neighbor: Neighbor {
            skin: lk.option("neighbor_skin")?,
            sort_interval: one("neighbor_intervals", intervals[0])?,
            dt_check_interval: one("neighbor_intervals", intervals[1])?,
        },
        physics: Physics {
            friction: phys[0] != 0,
            rotation: phys[1] != 0,
            viscous_damping: phys[2] != 0,
            rolling: rolling_physics,
            track_energy: phys[3] != 0,
        },
        contact_convention: lk.convention()?,
        contact_model: lk.model()?,
        thickness: lk.fixed::<1>("thickness")?[0],
        dt: clock[0],
        dt_prev: clock[1],
        time: clock[2],
        step: one("counters", counters[0])?,
        rebuilds: one("counters", counters[1])?,
        needs_rebuild: counters[2] != 0,
        seed: counters[3] as u64,
        external_input_at_start: counters[4] != 0,
        stats: StepStats {
            contacts: one("stats_counts", sc[0])?,
            wall_contacts: one("stats_counts", sc[1])?,
            sliding: one("stats_counts", sc[2])?,
            sum_normal_force: sv[0],
            sum_unbalanced_force: sv[1],
            max_overlap_ratio: sv[2],
            kinetic_energy: sv[3],
        },
        energy: EnergyBalance {
            kinetic_translation: en[0],
            kinetic_rotation: en[1],
            elastic_normal: en[2],
            elastic_tangential: en[3],
            dissipated_friction: en[4],
            dissipated_local_damping: en[5],
            dissipated_viscous: en[6],
            external_work: en[7],
            tangential_coupling: en[8],
            elastic_rolling: energy_rolling[0],
            dissipated_rolling: energy_rolling[1],
        },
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
    let proto = lk.fixed_i::<4>("protocol")?;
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
        phase: Phase::from_code(proto[0])
            .ok_or_else(|| IoError::Checkpoint(format!("unknown phase code {}", proto[0])))?,
        phase_steps: one("protocol", proto[1])?,
        stage: one("protocol", proto[2])?,
        stage_factor: lk.fixed::<1>("stage_factor")?[0],
        reference,
        next_snapshot: one("protocol", proto[3])?,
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
