//! Number density (Solenthaler & Pajarola 2008).

use super::DensityMethod;
use crate::sim::forces::Check;
use serde::{Deserialize, Serialize};

/// Number-density summation of Solenthaler & Pajarola (2008): `δ_i = Σ_j W_ij`,
/// `ρ_i = m_i δ_i`, so a light particle next to heavy ones is not given their mass. It removes
/// the spurious tension at density-contrast interfaces.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumberDensity {}

impl Check for NumberDensity {}

impl<const D: usize> DensityMethod<D> for NumberDensity {
    const RATE: bool = false;

    #[inline(always)]
    fn term(_: f64, w: f64) -> f64 {
        w
    }

    #[inline(always)]
    fn density(m_i: f64, sum: f64) -> f64 {
        m_i * sum
    }
}
