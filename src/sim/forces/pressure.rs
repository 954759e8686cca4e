//! Pressure accelerations of particle `i` due to neighbour `j`.
//!
//! `grad` is `∇_i W_ij = dW/dr r_ij / r`, `r_ij = x_i - x_j`.

use crate::sim::vector::Vector;

/// Report eq. 1.9 divided by `ρ_i`: `-(1/ρ_i) p_j V_j ∇_i W_ij`, `V_j = m_j/ρ_j`.
#[inline(always)]
pub fn standard<const D: usize>(
    inv_rho_i: f64,
    p_j: f64,
    vol_j: f64,
    grad: Vector<D>,
) -> Vector<D> {
    grad * (-p_j * vol_j * inv_rho_i)
}

/// Monaghan (1992): `-m_j (p_i/ρ_i^2 + p_j/ρ_j^2) ∇_i W_ij`, given each particle's
/// `p/ρ^2`; antisymmetric in i and j, so momentum is conserved to round-off.
#[inline(always)]
pub fn monaghan1992<const D: usize>(
    p_rho2_i: f64,
    p_rho2_j: f64,
    m_j: f64,
    grad: Vector<D>,
) -> Vector<D> {
    grad * (-m_j * (p_rho2_i + p_rho2_j))
}

/// Solenthaler & Pajarola (2008): `-(1/m_i) (p_i V_i^2 + p_j V_j^2) ∇_i W_ij`, `V = m/ρ`
/// (with number density, `V = 1/δ`).
#[inline(always)]
pub fn solenthaler_pajarola2008<const D: usize>(
    m_i: f64,
    p_i: f64,
    v_i: f64,
    p_j: f64,
    v_j: f64,
    grad: Vector<D>,
) -> Vector<D> {
    grad * (-(p_i * v_i * v_i + p_j * v_j * v_j) / m_i)
}

/// The report's Clavet force (eq. 2.1) per unit mass:
/// `(1/m_i) (p_j L + p_j^near L^2) r_ij / r`, with `L = L(r)` the linear kernel.
#[inline(always)]
pub fn clavet2005<const D: usize>(
    m_i: f64,
    p_j: f64,
    p_near_j: f64,
    lin: f64,
    rij: Vector<D>,
    r: f64,
) -> Vector<D> {
    rij * ((p_j * lin + p_near_j * lin * lin) / (m_i * r))
}
