//! Equations of state, resolved to numbers for the step loop.

use super::method::Eos;
use super::real::Real;

/// A resolved equation of state `p(ρ; ρ0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EquationOfState {
    /// `p = k (ρ - ρ0)` (report eq. 1.10).
    Linear {
        /// Stiffness (m^2/s^2).
        k: f64,
    },
    /// `p = k ρ0/γ ((ρ/ρ0)^γ - 1)` (report eq. 1.11).
    Tait {
        /// Stiffness (m^2/s^2); `B = k ρ0 / γ`.
        k: f64,
        /// Exponent.
        gamma: f64,
        /// `γ` as an integer when it is one, for `powi`.
        igamma: Option<i32>,
    },
}

impl EquationOfState {
    /// Resolves `eos`, taking `k = c0^2` where the definition leaves it out.
    pub fn new(eos: &Eos, c0: f64) -> Self {
        match *eos {
            Eos::Linear { k } => EquationOfState::Linear {
                k: k.unwrap_or(c0 * c0),
            },
            Eos::Tait { gamma, k } => EquationOfState::Tait {
                k: k.unwrap_or(c0 * c0),
                gamma,
                igamma: (gamma.fract() == 0.0 && gamma.abs() < 64.0).then_some(gamma as i32),
            },
        }
    }

    /// Pressure (Pa) at density `rho` for rest density `rho0`, in the floating-point type of
    /// the densities (the constants rounded to it).
    #[inline(always)]
    pub fn pressure<R: Real>(&self, rho: R, rho0: R) -> R {
        match *self {
            EquationOfState::Linear { k } => R::of(k) * (rho - rho0),
            EquationOfState::Tait { k, gamma, igamma } => {
                let ratio = rho / rho0;
                let pow = match igamma {
                    Some(n) => ratio.powi(n),
                    None => ratio.powf(R::of(gamma)),
                };
                R::of(k) * rho0 / R::of(gamma) * (pow - R::ONE)
            }
        }
    }

    /// The inverse: density at pressure `p` (in the floating-point type of `p`); clamped to a small positive density where the
    /// Tait equation has none (tension beyond `-B`).
    pub fn density<R: Real>(&self, p: R, rho0: R) -> R {
        match *self {
            EquationOfState::Linear { k } => (rho0 + p / R::of(k)).max(R::of(1e-3) * rho0),
            EquationOfState::Tait { k, gamma, .. } => {
                let base = (R::ONE + R::of(gamma) * p / (R::of(k) * rho0)).max(R::of(1e-12));
                rho0 * base.powf(R::of(1.0 / gamma))
            }
        }
    }

    /// Specific internal (compression) energy `e(ρ) = ∫_{ρ0}^{ρ} p(ρ')/ρ'^2 dρ'` (J/kg), the
    /// energy a conservative SPH pressure force stores per unit mass (Monaghan 2005, §4.1).
    /// With `x = ρ/ρ0`: linear and Tait γ = 1, `k (ln x + 1/x - 1)`; Tait,
    /// `(k/γ) (x^(γ-1)/(γ-1) + 1/x - γ/(γ-1))`. Zero at the rest density, positive elsewhere.
    pub fn internal_energy(&self, rho: f64, rho0: f64) -> f64 {
        let x = rho / rho0;
        match *self {
            EquationOfState::Linear { k } => k * (x.ln() + 1.0 / x - 1.0),
            EquationOfState::Tait { k, gamma, .. } if (gamma - 1.0).abs() < 1e-12 => {
                k * (x.ln() + 1.0 / x - 1.0)
            }
            EquationOfState::Tait { k, gamma, .. } => {
                k / gamma * (x.powf(gamma - 1.0) / (gamma - 1.0) + 1.0 / x - gamma / (gamma - 1.0))
            }
        }
    }

    /// Speed of sound `sqrt(dp/dρ)` at the rest density: `sqrt(k)` for both forms.
    pub fn sound_speed(&self) -> f64 {
        match *self {
            EquationOfState::Linear { k } | EquationOfState::Tait { k, .. } => k.sqrt(),
        }
    }
}
