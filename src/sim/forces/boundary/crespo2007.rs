//! Dynamic boundary particles (Crespo et al. 2007).

use super::WallMethod;
use crate::sim::forces::Check;
use crate::sim::real::Real;
use serde::{Deserialize, Serialize};

/// Dynamic boundary particles (Crespo et al. 2007, as in DualSPHysics): wall particles evolve
/// density by the continuity equation and take pressure from the equation of state (clamped at
/// zero), pushing fluid away through the ordinary pressure force; they do not move. Needs
/// `density = "continuity"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crespo2007 {}

impl Check for Crespo2007 {}

impl<const D: usize, R: Real> WallMethod<D, R> for Crespo2007 {
    const SPH_WALLS: bool = true;
    const DYNAMIC: bool = true;
}
