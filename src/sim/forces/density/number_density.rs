//! Number density (Solenthaler & Pajarola 2008).

use super::DensityMethod;
use crate::sim::forces::Check;
use crate::sim::real::Real;
use serde::{Deserialize, Serialize};

/// Number-density summation of Solenthaler & Pajarola (2008): `δ_i = Σ_j W_ij`,
/// `ρ_i = m_i δ_i`, so a light particle next to heavy ones is not given their mass. It removes
/// the spurious tension at density-contrast interfaces.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumberDensity {}

impl Check for NumberDensity {}

impl<const D: usize, R: Real> DensityMethod<D, R> for NumberDensity {
    const RATE: bool = false;

    #[inline(always)]
    fn term(_: R, w: R) -> R {
        w
    }

    #[inline(always)]
    fn density(m_i: R, sum: R) -> R {
        m_i * sum
    }
}
