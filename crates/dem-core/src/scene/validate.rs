//! Validation of a scene before any work starts: each rule names the field and, where
//! it applies, the particle or wall index.

use super::{ContactConvention, ContactModel, Damping, DampingKeys, Material, Scene, TimeStep};
use crate::error::{DemError, Result};

fn param(field: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<()> {
    if ok && value.is_finite() {
        Ok(())
    } else if !value.is_finite() {
        Err(DemError::InvalidParameter {
            field,
            value: value.to_string(),
            reason: "must be finite",
        })
    } else {
        Err(DemError::InvalidParameter {
            field,
            value: value.to_string(),
            reason,
        })
    }
}

fn finite2(v: [f64; 2]) -> bool {
    v[0].is_finite() && v[1].is_finite()
}

fn fmt2(v: [f64; 2]) -> String {
    format!("[{}, {}]", v[0], v[1])
}

impl Scene {
    /// Checks every parameter; the first violation is returned as a typed error.
    pub fn validate(&self) -> Result<()> {
        self.material.validate()?;
        self.damping.validate(&DampingKeys::SCENE)?;
        validate_model(&self.material, &self.damping, &DampingKeys::SCENE)?;
        match self.time_step {
            TimeStep::Auto {
                factor,
                reference_pressure,
            } => {
                param(
                    "time_step.factor",
                    factor,
                    factor > 0.0 && factor <= 1.0,
                    "must be in (0, 1]",
                )?;
                if let Some(p) = reference_pressure {
                    param("time_step.reference_pressure", p, p > 0.0, "must be > 0")?;
                }
            }
            TimeStep::Fixed(dt) => param("time_step.dt", dt, dt > 0.0, "must be > 0")?,
        }
        if !finite2(self.gravity) {
            return Err(DemError::InvalidParameter {
                field: "gravity",
                value: fmt2(self.gravity),
                reason: "must be finite",
            });
        }
        let l = &self.limits;
        param(
            "limits.max_overlap_ratio",
            l.max_overlap_ratio,
            l.max_overlap_ratio > 0.0,
            "must be > 0",
        )?;
        param(
            "limits.energy_growth",
            l.energy_growth,
            l.energy_growth > 0.0,
            "must be > 0",
        )?;
        if let Some(s) = self.neighbor.skin {
            param("neighbor.skin", s, s > 0.0, "must be > 0")?;
        }
        if self.neighbor.dt_check_interval == 0 {
            return Err(DemError::InvalidParameter {
                field: "neighbor.dt_check_interval",
                value: "0".into(),
                reason: "must be >= 1",
            });
        }
        self.validate_physics()?;
        self.validate_particles()?;
        self.validate_boundaries()
    }

    fn validate_physics(&self) -> Result<()> {
        let declared = self.physics();
        let needed = super::Physics::required_by(self);
        if needed.friction && !declared.friction {
            return Err(DemError::InvalidParameter {
                field: "physics.friction",
                value: "false".into(),
                reason: "the material has friction and ks > 0: declare friction = true, or set friction to 0",
            });
        }
        if needed.viscous_damping && !declared.viscous_damping {
            return Err(DemError::InvalidParameter {
                field: "physics.viscous_damping",
                value: "false".into(),
                reason: "a dashpot (damping.viscous_normal, normal_ratio or shear_ratio \
                         > 0) needs viscous_damping = true",
            });
        }
        if needed.rolling != declared.rolling {
            return Err(DemError::InvalidParameter {
                field: "physics.rolling",
                value: declared.rolling.to_string(),
                reason: "rolling physics goes with material.rolling: declare rolling = true \
                         exactly when the material sets rolling resistance",
            });
        }
        if declared.rolling && !(declared.friction && declared.rotation) {
            return Err(DemError::InvalidParameter {
                field: "material.rolling",
                value: "set".into(),
                reason: "rolling resistance acts at frictional contacts of rotating disks: \
                         it needs friction > 0, ks > 0 and rotation",
            });
        }
        Ok(())
    }

    fn validate_particles(&self) -> Result<()> {
        let n = self.positions.len();
        let len_check = |field, got: usize, allow_empty: bool| {
            if got == n || (allow_empty && got == 0) {
                Ok(())
            } else {
                Err(DemError::LengthMismatch {
                    field,
                    got,
                    expected: n,
                })
            }
        };
        len_check("radii", self.radii.len(), false)?;
        len_check("velocities", self.velocities.len(), true)?;
        len_check("spins", self.spins.len(), true)?;
        if n >= u32::MAX as usize / 2 {
            return Err(DemError::InvalidParameter {
                field: "positions",
                value: n.to_string(),
                reason: "too many particles for 31-bit indices",
            });
        }
        let bad = |index, field, value: String, reason| DemError::InvalidParticle {
            index,
            field,
            value,
            reason,
        };
        for (i, (&x, &r)) in self.positions.iter().zip(&self.radii).enumerate() {
            if !finite2(x) {
                return Err(bad(i, "position", fmt2(x), "must be finite"));
            }
            if !(r.is_finite() && r > 0.0) {
                return Err(bad(i, "radius", r.to_string(), "must be finite and > 0"));
            }
        }
        for (i, &v) in self.velocities.iter().enumerate() {
            if !finite2(v) {
                return Err(bad(i, "velocity", fmt2(v), "must be finite"));
            }
        }
        for (i, &w) in self.spins.iter().enumerate() {
            if !w.is_finite() {
                return Err(bad(i, "spin", w.to_string(), "must be finite"));
            }
        }
        Ok(())
    }

    fn validate_boundaries(&self) -> Result<()> {
        let mut normals = Vec::with_capacity(self.walls.len());
        for (w, wall) in self.walls.iter().enumerate() {
            let invalid = |field, reason| DemError::InvalidWall {
                index: w,
                field,
                reason,
            };
            if !finite2(wall.point) {
                return Err(invalid("point", "must be finite"));
            }
            if !finite2(wall.velocity) {
                return Err(invalid("velocity", "must be finite"));
            }
            let len = wall.normal[0].hypot(wall.normal[1]);
            if !(len.is_finite() && len > 0.0) {
                return Err(invalid("normal", "must be finite and non-zero"));
            }
            let n = [wall.normal[0] / len, wall.normal[1] / len];
            let periodic_axes = [self.periodic.x.is_some(), self.periodic.y.is_some()];
            for (axis, &p) in periodic_axes.iter().enumerate() {
                if p && n[axis].abs() > 1e-12 {
                    return Err(invalid(
                        "normal",
                        "a wall may not face along a periodic axis",
                    ));
                }
            }
            normals.push(n);
        }
        // Facing parallel walls must leave a positive gap.
        for a in 0..self.walls.len() {
            for b in a + 1..self.walls.len() {
                let (na, nb) = (normals[a], normals[b]);
                let dot = na[0] * nb[0] + na[1] * nb[1];
                if dot < -1.0 + 1e-12 {
                    let pa = self.walls[a].point;
                    let pb = self.walls[b].point;
                    let gap = (pb[0] - pa[0]) * na[0] + (pb[1] - pa[1]) * na[1];
                    if gap <= 0.0 {
                        return Err(DemError::WallsCross { a, b, gap });
                    }
                }
            }
        }
        for (i, x) in self.positions.iter().enumerate() {
            for (w, wall) in self.walls.iter().enumerate() {
                let n = normals[w];
                let dist = (x[0] - wall.point[0]) * n[0] + (x[1] - wall.point[1]) * n[1];
                if dist < 0.0 {
                    return Err(DemError::ParticleOutsideWall {
                        index: i,
                        wall: w,
                        distance: -dist,
                    });
                }
            }
        }
        let rmax = self.radii.iter().cloned().fold(0.0, f64::max);
        let cut = 2.0 * (2.0 * rmax + self.skin());
        for (axis, name, range) in [(0, "x", self.periodic.x), (1, "y", self.periodic.y)] {
            let Some([lo, hi]) = range else { continue };
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DemError::InvalidParameter {
                    field: if axis == 0 {
                        "periodic.x"
                    } else {
                        "periodic.y"
                    },
                    value: fmt2([lo, hi]),
                    reason: "must be finite with lo < hi",
                });
            }
            if hi - lo < cut {
                return Err(DemError::InvalidParameter {
                    field: if axis == 0 {
                        "periodic.x"
                    } else {
                        "periodic.y"
                    },
                    value: fmt2([lo, hi]),
                    reason: "the periodic length must be at least 2 (2 r_max + skin), so that a pair meets only one image",
                });
            }
            for (i, x) in self.positions.iter().enumerate() {
                let c = x[axis];
                if !(c >= lo && c < hi) {
                    return Err(DemError::ParticleOutsideBox {
                        index: i,
                        axis: name,
                        coordinate: c,
                        lo,
                        hi,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The damping parameters of the contact model, each read only by its own model: a
/// value set for another model is refused rather than ignored. `keys` names them.
pub(crate) fn validate_model(m: &Material, d: &Damping, keys: &DampingKeys) -> Result<()> {
    let refuse = |field, value: f64, reason| {
        Err(DemError::InvalidParameter {
            field,
            value: value.to_string(),
            reason,
        })
    };
    match m.model {
        ContactModel::Hertz => {
            if d.normal_ratio != 0.0 {
                return refuse(
                    keys.normal_ratio,
                    d.normal_ratio,
                    "the damping ratios belong to the linear model; Hertz takes the \
                     viscous normal damping",
                );
            }
            if d.shear_ratio != 0.0 {
                return refuse(
                    keys.shear_ratio,
                    d.shear_ratio,
                    "the damping ratios belong to the linear model; Hertz takes the \
                     viscous normal damping",
                );
            }
        }
        ContactModel::Linear => {
            if d.viscous_normal != 0.0 {
                return refuse(
                    keys.viscous_normal,
                    d.viscous_normal,
                    "the viscous normal damping is Hertz's; the linear model takes the \
                     normal and shear damping ratios",
                );
            }
        }
    }
    Ok(())
}

impl Material {
    /// Checks every field and the rolling resistance; the convention `lammps` goes
    /// only with Hertz and no rolling. Errors name the `material.*` key.
    pub fn validate(&self) -> Result<()> {
        let m = self;
        param("material.kn", m.kn, m.kn > 0.0, "must be > 0")?;
        param("material.ks", m.ks, m.ks >= 0.0, "must be >= 0")?;
        param(
            "material.friction",
            m.friction,
            m.friction >= 0.0,
            "must be >= 0",
        )?;
        param(
            "material.wall_friction",
            m.wall_friction,
            m.wall_friction >= 0.0,
            "must be >= 0",
        )?;
        param(
            "material.density",
            m.density,
            m.density > 0.0,
            "must be > 0",
        )?;
        param(
            "material.thickness",
            m.thickness,
            m.thickness > 0.0,
            "must be > 0",
        )?;
        if let Some(r) = m.rolling {
            param(
                "material.rolling.stiffness",
                r.stiffness,
                r.stiffness > 0.0,
                "must be > 0",
            )?;
            param(
                "material.rolling.damping",
                r.damping,
                r.damping >= 0.0,
                "must be >= 0",
            )?;
            param(
                "material.rolling.friction",
                r.friction,
                r.friction >= 0.0,
                "must be >= 0",
            )?;
        }
        if m.contact_convention == ContactConvention::Lammps
            && (m.model != ContactModel::Hertz || m.rolling.is_some())
        {
            return Err(DemError::InvalidParameter {
                field: "material.contact_convention",
                value: "lammps".into(),
                reason: "the LAMMPS convention reproduces gran/hertz/history: it takes the \
                         Hertz model without rolling resistance",
            });
        }
        Ok(())
    }
}

impl Damping {
    /// Checks the range of every coefficient; `keys` names them in the error.
    pub fn validate(&self, keys: &DampingKeys) -> Result<()> {
        let d = self;
        param(
            keys.local,
            d.local,
            (0.0..1.0).contains(&d.local),
            "must be in [0, 1)",
        )?;
        param(
            keys.viscous_normal,
            d.viscous_normal,
            d.viscous_normal >= 0.0,
            "must be >= 0",
        )?;
        param(
            keys.normal_ratio,
            d.normal_ratio,
            d.normal_ratio >= 0.0,
            "must be >= 0",
        )?;
        param(
            keys.shear_ratio,
            d.shear_ratio,
            d.shear_ratio >= 0.0,
            "must be >= 0",
        )
    }
}
