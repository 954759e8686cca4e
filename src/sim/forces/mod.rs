//! Forces and density rates by family, one file per method named after its paper:
//! [`pressure`], [`viscosity`], [`density`] (with its diffusion) and [`boundary`] (walls).
//!
//! Each method is a small type: its definition's parameters (a serde struct, read from the
//! string-tagged TOML of `[method]`) and the trait of its family, whose `#[inline(always)]`
//! pair term the evaluation's pair loop calls. A family's enum (`Pressure`, `Viscosity`, ...)
//! is declared by [`method_family!`] from one registration line per method; its `visit`
//! hands the concrete method type to generic code, so the pair loop of
//! [`crate::sim::evaluate`] is monomorphised for the kernel, pressure and viscosity a
//! definition selects and no enum is matched per pair.
//!
//! Adding a pressure method, say: one file `pressure/<paper>.rs` with the parameter struct,
//! `impl Check` and `impl PressureForce`, and one line in the registration list of
//! `pressure/mod.rs`; then its section in `docs/methods.md`.

pub mod boundary;
pub mod density;
pub mod pressure;
pub mod viscosity;

use super::particles::Kind;
use super::real::Real;
use super::vector::Vector;

/// A method's own validation of its parameters (the message names the key). Methods with
/// nothing to check take the default.
pub trait Check {
    /// Checks the parameters' ranges.
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

/// The simulation's numbers a method resolves its parameters against, once per simulation.
#[derive(Clone, Copy, Debug)]
pub struct Resolve<'a> {
    /// Smoothing length h (m).
    pub h: f64,
    /// Support radius of the kernel (m).
    pub support: f64,
    /// Reference sound speed c0 (m/s).
    pub c0: f64,
    /// Rest density of each fluid kind (kg/m^D).
    pub rest_density: &'a [f64],
    /// Kinematic viscosity of each fluid kind (m^2/s).
    pub viscosity: &'a [f64],
}

impl Resolve<'_> {
    /// Dynamic viscosity `μ = ρ0 ν` of each fluid kind (Pa s).
    pub fn dynamic_viscosity(&self) -> [f64; MAX_KINDS] {
        let mut mu = [0.0; MAX_KINDS];
        for ((m, nu), rho0) in mu.iter_mut().zip(self.viscosity).zip(self.rest_density) {
            *m = nu * rho0;
        }
        mu
    }
}

/// Most fluid kinds a scene has (the light and the heavy fluid).
pub const MAX_KINDS: usize = 2;

/// What the pair loop reads of every particle at an evaluation (slices in cell order).
#[derive(Clone, Copy)]
pub struct Fields<'a, const D: usize, R: Real = f64> {
    /// Masses (kg, kg/m in 2-D).
    pub mass: &'a [R],
    /// Reciprocal masses `1/m`.
    pub inv_mass: &'a [R],
    /// Densities.
    pub rho: &'a [R],
    /// Pressures (Pa).
    pub p: &'a [R],
    /// Fluid kind or boundary.
    pub kind: &'a [Kind],
    /// Volumes `m/ρ`.
    pub vol: &'a [R],
    /// `p/ρ^2`.
    pub p_rho2: &'a [R],
    /// Near-pressures (the report's Clavet force; zero otherwise).
    pub near: &'a [R],
    /// Velocities (m/s).
    pub vel: &'a [Vector<D, R>],
}

/// One neighbour pair `(i, j)` inside the support, as the pair loop computes it once for
/// every term: `r_ij = x_i - x_j` (nearest image), `∇_i W_ij = (dW/dr / r) r_ij`,
/// `η^2 = 0.01 h^2`.
#[derive(Clone, Copy, Debug)]
pub struct Pair<const D: usize, R: Real = f64> {
    /// The neighbour's index.
    pub j: usize,
    /// `r_ij = x_i - x_j`.
    pub rij: Vector<D, R>,
    /// `|r_ij|^2`.
    pub r2: R,
    /// `|r_ij|`.
    pub r: R,
    /// `1 / |r_ij|` (computed only where a method's pair term uses it).
    pub inv_r: R,
    /// `∇_i W_ij`.
    pub grad: Vector<D, R>,
    /// `r_ij · ∇_i W_ij`.
    pub r_dot_grad: R,
    /// `1 / (r^2 + η^2)`.
    pub inv_r2_eta2: R,
    /// `v_ij = v_i - v_j`.
    pub vij: Vector<D, R>,
}

impl<const D: usize, R: Real> Pair<D, R> {
    /// The same pair seen from `j` (`i` its neighbour): `r_ji = -r_ij`, `∇_j W_ji = -∇_i W_ij`,
    /// `v_ji = -v_ij`, the rest unchanged. Negation is exact, so each field is the one `j`'s
    /// side computes from `x_j - x_i` and `v_j - v_i` (up to the sign of a zero component).
    #[inline(always)]
    pub fn reversed(&self, i: usize) -> Self {
        Pair {
            j: i,
            rij: -self.rij,
            grad: -self.grad,
            vij: -self.vij,
            ..*self
        }
    }

    /// The terms `-m_j s ∇_i W_ij` of `i` and `-m_i s ∇_j W_ji` of `j` for a factor `s`
    /// symmetric in `i` and `j` (the form of Monaghan's pressure and viscosity), each to the
    /// bit its own side's (`∇_j W_ji = -∇_i W_ij` exactly).
    #[inline(always)]
    pub fn symmetric_terms(&self, mass: &[R], i: usize, s: R) -> (Vector<D, R>, Vector<D, R>) {
        (self.grad * (-mass[self.j] * s), -self.grad * (-mass[i] * s))
    }
}

/// Declares a method family from one registration line per method (`module::Type`): the
/// `pub mod` of each method's file, the family's string-tagged enum (a newtype variant per
/// method, named by its type, tag in snake case: `Monaghan1992` is `"monaghan1992"`), a
/// visitor trait, `visit` (which calls the visitor with the concrete method type, so generic
/// code is monomorphised per method) and `check` (the method's own validation).
macro_rules! method_family {
    (
        $(#[$meta:meta])*
        enum $Family:ident: $Trait:ident, $Visitor:ident {
            $( $module:ident :: $Method:ident ),+ $(,)?
        }
    ) => {
        $( pub mod $module; pub use $module::$Method; )+

        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum $Family {
            $(
                #[doc = concat!("[`", stringify!($Method), "`].")]
                $Method($Method),
            )+
        }

        #[doc = concat!("Generic code run with the concrete method of a [`", stringify!($Family), "`].")]
        pub trait $Visitor<const D: usize, R: $crate::sim::real::Real = f64> {
            /// What the visit returns.
            type Output;
            /// Runs with the method's concrete type.
            fn visit<M: $Trait<D, R>>(self, method: &M) -> Self::Output;
        }

        impl $Family {
            /// Calls `v` with the concrete method (the dispatch happens here, once).
            pub fn visit<const D: usize, R: $crate::sim::real::Real, V: $Visitor<D, R>>(
                &self,
                v: V,
            ) -> V::Output {
                match self {
                    $( $Family::$Method(m) => v.visit(m), )+
                }
            }

            /// The method's own validation.
            pub fn check(&self) -> Result<(), String> {
                match self {
                    $( $Family::$Method(m) => $crate::sim::forces::Check::check(m), )+
                }
            }
        }
    };
}
pub(crate) use method_family;
