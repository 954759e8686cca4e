//! Physical constants of a run (`[physics]`), with documented defaults (water, SI units).

use serde::{Deserialize, Serialize};

/// Body forces and material constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physics {
    /// Gravity, or any constant body force per unit mass (m/s^2); default `[0, -9.81]` (`y`
    /// is up; in 3-D, `[gx, gy]` means `[gx, gy, 0]`).
    #[serde(default = "default_gravity")]
    pub gravity: Vec<f64>,
    /// Rest density of the (first) fluid (kg/m^2 in 2-D); default 1000.
    #[serde(default = "default_rho0")]
    pub rest_density: f64,
    /// Reference sound speed c0 (m/s); default `sound_speed_factor * sqrt(2 g H)` with H the
    /// fluid height, i.e. that many times the fastest free-fall speed.
    #[serde(default)]
    pub sound_speed: Option<f64>,
    /// Sound speed over `sqrt(2 g H)` when `sound_speed` is not set; default 10, which keeps
    /// density variations near 1 % (Monaghan 1994).
    #[serde(default = "default_c_factor")]
    pub sound_speed_factor: f64,
    /// Kinematic viscosity of the first fluid (m^2/s); default 1e-6 (water). Used only by a
    /// physical viscosity (`mueller2003`, `morris1997`) and its time-step limit.
    #[serde(default = "default_nu")]
    pub viscosity: f64,
    /// Viscosity of the second fluid over the first; default 1.
    #[serde(default = "default_ratio")]
    pub viscosity_ratio: f64,
}

fn default_gravity() -> Vec<f64> {
    vec![0.0, -9.81]
}
fn default_rho0() -> f64 {
    1000.0
}
fn default_c_factor() -> f64 {
    10.0
}
fn default_nu() -> f64 {
    1e-6
}
fn default_ratio() -> f64 {
    1.0
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            gravity: default_gravity(),
            rest_density: default_rho0(),
            sound_speed: None,
            sound_speed_factor: default_c_factor(),
            viscosity: default_nu(),
            viscosity_ratio: default_ratio(),
        }
    }
}

impl Physics {
    /// Checks ranges in `dim` dimensions; the message names the key. In 3-D two
    /// components `[gx, gy]` mean `[gx, gy, 0]`, so the default points down `y` in both.
    pub fn validate(&self, dim: usize) -> Result<(), String> {
        let n = self.gravity.len();
        if n != dim && !(dim == 3 && n == 2) {
            let allowed = if dim == 3 { "2 or 3" } else { "2" };
            return Err(format!(
                "physics.gravity must have {allowed} components with scene.dim = {dim}, got {n}"
            ));
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err("physics.gravity must be finite".into());
        }
        if !(self.rest_density > 0.0) {
            return Err(format!(
                "physics.rest_density must be > 0, got {}",
                self.rest_density
            ));
        }
        if let Some(c) = self.sound_speed {
            if !(c > 0.0) {
                return Err(format!("physics.sound_speed must be > 0, got {c}"));
            }
        }
        if !(self.sound_speed_factor > 0.0) {
            return Err("physics.sound_speed_factor must be > 0".into());
        }
        if !(self.viscosity >= 0.0) {
            return Err("physics.viscosity must be >= 0".into());
        }
        if !(self.viscosity_ratio > 0.0) {
            return Err("physics.viscosity_ratio must be > 0".into());
        }
        Ok(())
    }
}
