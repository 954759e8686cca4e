//! Density by summation (the report's eq. 1.12).

use super::DensityMethod;
use crate::sim::forces::Check;
use crate::sim::real::Real;
use serde::{Deserialize, Serialize};

/// Summation `ρ_i = Σ_j m_j W_ij` (report eq. 1.12; Monaghan 1992), self term included;
/// wall particles count when they are SPH particles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summation {}

impl Check for Summation {}

impl<const D: usize, R: Real> DensityMethod<D, R> for Summation {
    const RATE: bool = false;

    #[inline(always)]
    fn term(m_j: R, w: R) -> R {
        m_j * w
    }

    #[inline(always)]
    fn density(_: R, sum: R) -> R {
        sum
    }
}
