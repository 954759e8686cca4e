//! Density rate terms for the continuity equation.

use crate::sim::vector::Vector;

/// Continuity term in the form of Colagrossi & Landrini (2003), which stays consistent
/// across density contrasts: `dρ_i/dt += ρ_i V_j v_ij · ∇_i W_ij`, `V_j = m_j/ρ_j`.
#[inline(always)]
pub fn continuity<const D: usize>(rho_i: f64, vol_j: f64, vij: Vector<D>, grad: Vector<D>) -> f64 {
    rho_i * vol_j * vij.dot(grad)
}

/// δ-SPH diffusion (Molteni & Colagrossi 2009) in Brookshaw's form:
/// `2 δ h c0 (ρ_i - ρ_j) (r_ij · ∇_i W_ij) / (r^2 + η^2) V_j`, given `r_ij · ∇_i W_ij` and
/// `1/(r^2 + η^2)`, which the pair loop shares between terms.
#[inline(always)]
pub fn molteni_colagrossi2009(
    delta_h_c0: f64,
    rho_i: f64,
    rho_j: f64,
    vol_j: f64,
    r_dot_grad: f64,
    inv_r2_eta2: f64,
) -> f64 {
    2.0 * delta_h_c0 * (rho_i - rho_j) * r_dot_grad * inv_r2_eta2 * vol_j
}
