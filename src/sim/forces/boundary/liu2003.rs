//! Lennard-Jones-like wall particles (Liu & Liu 2003; the report's eq. 1.14).

use super::WallMethod;
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// Repulsive Lennard-Jones-like force from each boundary particle (Liu & Liu 2003, report
/// eq. 1.14), as an acceleration: `a_i += |D ((r0/r)^n1 - (r0/r)^n2)| r_ib / r^2`. Boundary
/// particles take no part in density, pressure or viscosity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Liu2003 {
    /// n1; default 12.
    #[serde(default = "default_n1")]
    pub n1: i32,
    /// n2; default 4.
    #[serde(default = "default_n2")]
    pub n2: i32,
    /// Strength D (m^2/s^2); default `5 g H` with H the fluid height.
    #[serde(default)]
    pub d: Option<f64>,
    /// Cut-off distance r0 (m); default half the particle spacing.
    #[serde(default)]
    pub r0: Option<f64>,
    /// Where the force acts; default `report`.
    #[serde(default = "default_cutoff")]
    pub cutoff: LjCutoff,
}

fn default_n1() -> i32 {
    12
}
fn default_n2() -> i32 {
    4
}
fn default_cutoff() -> LjCutoff {
    LjCutoff::Report
}

impl Check for Liu2003 {
    fn check(&self) -> Result<(), String> {
        for (key, v) in [("d", self.d), ("r0", self.r0)] {
            if let Some(x) = v {
                if !(x > 0.0) {
                    return Err(format!("method.boundary.liu2003.{key} must be > 0, got {x}"));
                }
            }
        }
        Ok(())
    }
}

impl<const D: usize, R: Real> WallMethod<D, R> for Liu2003 {
    const SPH_WALLS: bool = false;
}

/// How the cut-off of the Lennard-Jones wall force is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LjCutoff {
    /// As written in the report (eq. 1.14): the force acts for `r0 <= r <= h` and vanishes
    /// closer than `r0`, so a particle that gets within `r0` of a wall particle is no longer
    /// pushed back.
    Report,
    /// As in Liu & Liu (2003): the force acts for `r <= r0` only.
    Liu2003,
}

/// The Lennard-Jones-like repulsion of a boundary particle, resolved to numbers. As an
/// acceleration on fluid particle `i` from boundary particle `b` at distance `r`,
/// `r_ib = x_i - x_b`: `|D ((r0/r)^n1 - (r0/r)^n2)| r_ib / r^2` inside the active range,
/// zero outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LennardJones {
    /// Strength D (m^2/s^2).
    pub d: f64,
    /// Cut-off r0 (m).
    pub r0: f64,
    /// Exponent n1.
    pub n1: i32,
    /// Exponent n2.
    pub n2: i32,
    /// Where it acts.
    pub cutoff: LjCutoff,
    /// Outer radius of the report's range (the kernel support).
    pub h: f64,
}

impl LennardJones {
    /// Largest distance at which the force acts.
    pub fn range(&self) -> f64 {
        match self.cutoff {
            LjCutoff::Report => self.h,
            LjCutoff::Liu2003 => self.r0,
        }
    }

    /// Acceleration on the fluid particle (in the floating-point type of `r_ib`).
    #[inline(always)]
    pub fn accel<const D: usize, R: Real>(&self, rib: Vector<D, R>, r: R) -> Vector<D, R> {
        let (r0, h) = (R::of(self.r0), R::of(self.h));
        let active = match self.cutoff {
            LjCutoff::Report => r >= r0 && r <= h,
            LjCutoff::Liu2003 => r > R::ZERO && r <= r0,
        };
        if !active {
            return Vector::ZERO;
        }
        let s = r0 / r;
        let mag = (R::of(self.d) * (s.powi(self.n1) - s.powi(self.n2))).abs();
        rib * (mag / (r * r))
    }
}
