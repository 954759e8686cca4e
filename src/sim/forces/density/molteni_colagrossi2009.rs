//! δ-SPH density diffusion (Molteni & Colagrossi 2009).

use crate::sim::forces::Check;
use crate::sim::real::Real;
use serde::{Deserialize, Serialize};

/// δ-SPH term of Molteni & Colagrossi (2009), written as Brookshaw's Laplacian:
/// `D_i = 2 δ h c0 Σ_j (ρ_i - ρ_j) (r_ij · ∇_i W_ij) / (r_ij^2 + 0.01 h^2) m_j/ρ_j`,
/// summed over neighbours of the same fluid only (walls and other fluids excluded: across an
/// interface it would carry the density contrast away).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MolteniColagrossi2009 {
    /// Diffusion coefficient δ; default 0.1 (DualSPHysics).
    #[serde(default = "default_delta")]
    pub delta: f64,
}

fn default_delta() -> f64 {
    0.1
}

impl Check for MolteniColagrossi2009 {
    fn check(&self) -> Result<(), String> {
        if !(self.delta >= 0.0) {
            return Err(format!(
                "method.density_diffusion.molteni_colagrossi2009.delta must be >= 0, got {}",
                self.delta
            ));
        }
        Ok(())
    }
}

/// The pair's term `2 δ h c0 (ρ_i - ρ_j) (r_ij · ∇_i W_ij) / (r^2 + η^2) V_j`, given
/// `δ h c0`, `r_ij · ∇_i W_ij` and `1/(r^2 + η^2)`, which the pair loop shares between terms.
#[inline(always)]
pub fn rate<R: Real>(
    delta_h_c0: R,
    rho_i: R,
    rho_j: R,
    vol_j: R,
    r_dot_grad: R,
    inv_r2_eta2: R,
) -> R {
    R::of(2.0) * delta_h_c0 * (rho_i - rho_j) * r_dot_grad * inv_r2_eta2 * vol_j
}

/// The pair's terms of `i` and of `j`: [`rate`] from both sides, to the bit, with the
/// product before `V` once. Seen from `j` it is the same product of `ρ_j - ρ_i = -(ρ_i - ρ_j)`
/// (IEEE rounding is symmetric, so the negation carries through each product exactly). When
/// `ρ_i = ρ_j` the two sides' zero terms may differ in sign, which changes no sum: a sum that
/// starts at `+0` is never `-0`, and adding either zero leaves it as it is.
#[inline(always)]
pub fn rates<R: Real>(
    delta_h_c0: R,
    (rho_i, vol_i): (R, R),
    (rho_j, vol_j): (R, R),
    r_dot_grad: R,
    inv_r2_eta2: R,
) -> (R, R) {
    let s = R::of(2.0) * delta_h_c0 * (rho_i - rho_j) * r_dot_grad * inv_r2_eta2;
    (s * vol_j, -s * vol_i)
}
