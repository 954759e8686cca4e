//! The time-step policy (`method.time_step`): a fixed step, or the CFL limits of the scheme.

use crate::sim::parallel;
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Time-step policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeStep {
    /// A fixed step.
    Fixed {
        /// Step (s).
        dt: f64,
    },
    /// Adaptive: `dt = min(C h / (c + v_max), C_ν h^2 / ν, C_f sqrt(h / |a|_max))` with
    /// `c = max(sqrt(k), c0)` (Monaghan 1992; Morris et al. 1997), re-evaluated every step;
    /// the viscous limit applies with a physical viscosity (`mueller2003`, `morris1997`).
    /// It does not know the effective stiffness of the report's Clavet force (in report
    /// units): give that method a fixed step or `max_dt`. Schemes with their own limits
    /// (creeping flow) use only `courant` and `max_dt`.
    Cfl {
        /// Courant number C; default 0.2 (DualSPHysics).
        #[serde(default = "default_courant")]
        courant: f64,
        /// Viscous coefficient; default 0.125.
        #[serde(default = "default_viscous")]
        viscous: f64,
        /// Force coefficient; default 0.25.
        #[serde(default = "default_force")]
        force: f64,
        /// Upper bound on the step (s); default none.
        #[serde(default)]
        max_dt: Option<f64>,
    },
}

fn default_courant() -> f64 {
    0.2
}
fn default_viscous() -> f64 {
    0.125
}
fn default_force() -> f64 {
    0.25
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Cfl {
            courant: default_courant(),
            viscous: default_viscous(),
            force: default_force(),
            max_dt: None,
        }
    }
}

impl TimeStep {
    /// Checks ranges; the message names the key.
    pub fn check(&self) -> Result<(), String> {
        match *self {
            TimeStep::Fixed { dt } if !(dt > 0.0) => {
                Err(format!("method.time_step.fixed.dt must be > 0, got {dt}"))
            }
            TimeStep::Cfl { courant, .. } if !(courant > 0.0) => Err(format!(
                "method.time_step.cfl.courant must be > 0, got {courant}"
            )),
            TimeStep::Cfl {
                max_dt: Some(m), ..
            } if !(m > 0.0) => Err(format!("method.time_step.cfl.max_dt must be > 0, got {m}")),
            _ => Ok(()),
        }
    }
}

/// The coefficients of [`TimeStep::Cfl`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cfl {
    /// Courant number.
    pub courant: f64,
    /// Viscous coefficient.
    pub viscous: f64,
    /// Force coefficient.
    pub force: f64,
    /// Upper bound (s).
    pub max_dt: Option<f64>,
}

/// The explicit limits: `min(C h / (c + v_max), C_f sqrt(h / |a|_max), C_ν h^2 / ν_max)`,
/// bounded by `max_dt`, from the last evaluation's velocities and accelerations; the viscous
/// limit only with a physical viscosity.
pub fn explicit<const D: usize, R: Real>(sim: &Simulation<D, R>, cfl: &Cfl) -> f64 {
    let p = &sim.particles;
    // The largest squared speed and acceleration (a maximum: any order gives the same).
    let (v2, a2) = parallel::reduce(
        0..p.len(),
        &|r: Range<usize>| {
            r.filter(|&i| p.kind[i].is_fluid())
                .fold((0.0f64, 0.0f64), |(v2, a2), i| {
                    (
                        v2.max(p.vel[i].f64().norm2()),
                        a2.max(p.acc[i].f64().norm2()),
                    )
                })
        },
        &|a, b| (a.0.max(b.0), a.1.max(b.1)),
    );
    let h = sim.params.h;
    let c = sim.params.eos.sound_speed().max(sim.params.c0);
    let mut dt = cfl.courant * h / (c + v2.sqrt());
    if a2 > 0.0 {
        dt = dt.min(cfl.force * (h / a2.sqrt()).sqrt());
    }
    if sim.method.viscosity.as_ref().is_some_and(|v| v.physical()) {
        let nu = sim.params.viscosity.iter().cloned().fold(0.0, f64::max);
        if nu > 0.0 {
            dt = dt.min(cfl.viscous * h * h / nu);
        }
    }
    match cfl.max_dt {
        Some(m) => dt.min(m),
        None => dt,
    }
}
