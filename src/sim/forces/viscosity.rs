//! Viscous accelerations of particle `i` due to neighbour `j`; `v_ij = v_i - v_j`,
//! `r_ij = x_i - x_j`, `grad = ∇_i W_ij`.

use crate::sim::vector::Vector;
use std::f64::consts::PI;

/// `∇²W_visc(r)` of Müller et al. (2003) for support `H`: `40 (H - r)/(π H^5)` in 2-D,
/// `45 (H - r)/(π H^6)` in 3-D. The constant makes `Σ_j V_j (A_j - A_i) ∇²W` exact for
/// quadratic fields.
#[derive(Clone, Copy, Debug)]
pub struct MuellerLaplacian {
    support: f64,
    c: f64,
}

impl MuellerLaplacian {
    /// The Laplacian for support radius `support` in `D` dimensions.
    pub fn new<const D: usize>(support: f64) -> Self {
        let c = match D {
            2 => 40.0 / (PI * support.powi(5)),
            3 => 45.0 / (PI * support.powi(6)),
            _ => 2.0 * 3.0 / support.powi(3),
        };
        MuellerLaplacian { support, c }
    }

    /// `∇²W_visc(r)`.
    #[inline(always)]
    pub fn at(&self, r: f64) -> f64 {
        (self.c * (self.support - r)).max(0.0)
    }
}

/// Müller et al. (2003): `(μ_i/ρ_i) m_j (v_j - v_i)/ρ_j ∇²W_visc`.
#[inline(always)]
pub fn mueller2003<const D: usize>(
    mu_i: f64,
    rho_i: f64,
    m_j: f64,
    rho_j: f64,
    vij: Vector<D>,
    lap: f64,
) -> Vector<D> {
    vij * (-mu_i * m_j * lap / (rho_i * rho_j))
}

/// Morris et al. (1997): `m_j (μ_i + μ_j)/(ρ_i ρ_j) (r_ij · ∇W)/(r^2 + η^2) v_ij`, given
/// `r_ij · ∇W` and `1/(r^2 + η^2)`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn morris1997<const D: usize>(
    mu_i: f64,
    rho_i: f64,
    mu_j: f64,
    m_j: f64,
    rho_j: f64,
    r_dot_grad: f64,
    inv_r2_eta2: f64,
    vij: Vector<D>,
) -> Vector<D> {
    vij * (m_j * (mu_i + mu_j) / (rho_i * rho_j) * r_dot_grad * inv_r2_eta2)
}

/// Monaghan (1992) artificial viscosity: for approaching pairs (`v_ij · r_ij < 0`)
/// `-m_j Π_ij ∇W`, `Π_ij = (-α c0 μ_ij + β μ_ij^2)/ρ̄_ij`, `μ_ij = h v_ij·r_ij/(r^2 + η^2)`;
/// given `v_ij · r_ij` and `1/(r^2 + η^2)`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn monaghan1992<const D: usize>(
    alpha: f64,
    beta: f64,
    c0: f64,
    h: f64,
    rho_i: f64,
    m_j: f64,
    rho_j: f64,
    v_dot_r: f64,
    inv_r2_eta2: f64,
    grad: Vector<D>,
) -> Vector<D> {
    if v_dot_r >= 0.0 {
        return Vector::ZERO;
    }
    let mu = h * v_dot_r * inv_r2_eta2;
    let pi = (-alpha * c0 * mu + beta * mu * mu) / (0.5 * (rho_i + rho_j));
    grad * (-m_j * pi)
}

/// The report's Clavet viscosity (eq. 2.2) per unit mass: for approaching pairs,
/// `u = -v_ij · r_ij / r > 0`, `(1/m_i) (σ u + β u^2) L r_ij / r` (pushes `v_i` towards `v_j`).
#[inline(always)]
pub fn clavet2005<const D: usize>(
    sigma: f64,
    beta: f64,
    m_i: f64,
    lin: f64,
    rij: Vector<D>,
    r: f64,
    vij: Vector<D>,
) -> Vector<D> {
    let u = -vij.dot(rij) / r;
    if u <= 0.0 {
        return Vector::ZERO;
    }
    rij * ((sigma * u + beta * u * u) * lin / (m_i * r))
}
