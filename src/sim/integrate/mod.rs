//! Time integration, one file per scheme, and the time-step policy ([`time_step`]).
//!
//! Each scheme is a unit type implementing [`Scheme`]; the definition's tag
//! (`integrator = "symplectic"`) is the [`Integrator`] enum, declared from one registration
//! line per scheme. A scheme advances a [`Simulation`] by one step, calling its evaluation
//! ([`Simulation::evaluate`]) where it needs the rates.

pub mod time_step;

use super::method::Method;
use super::real::Real;
use super::step::Simulation;

/// A time-integration scheme.
pub trait Scheme: Copy {
    /// True when the scheme steps the SPH evaluation (densities, pressures, forces) of
    /// [`crate::sim::evaluate`]; false for schemes with their own (relaxation, creeping flow).
    const EVALUATES: bool = true;
    /// True when the scheme runs in `f32` as well as in `f64` (`method.precision`); the
    /// relaxation, creeping-flow and DFSPH schemes run in `f64` only.
    const F32: bool = true;
    /// Checks the method's other parts against the scheme (the message names the key).
    fn check(self, _method: &Method) -> Result<(), String> {
        Ok(())
    }
    /// Computes what step 0 is measured with: by default the rates of the initial state.
    fn start<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        sim.evaluate();
    }
    /// Advances `sim` by one step of the size the time-step policy gives.
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>);
    /// The step allowed by the CFL policy: by default the explicit limits of
    /// [`time_step::explicit`].
    fn cfl<const D: usize, R: Real>(self, sim: &Simulation<D, R>, cfl: &time_step::Cfl) -> f64 {
        time_step::explicit(sim, cfl)
    }
}

/// Declares [`Integrator`], the definition's tag of a scheme, from one registration line per
/// scheme (`Variant => module::Type`), with the `pub mod` of each scheme's file and the
/// dispatch of every [`Scheme`] function.
macro_rules! integrators {
    ($( $(#[$attr:meta])* $Variant:ident => $module:ident :: $Type:ident ),+ $(,)?) => {
        $( pub mod $module; )+

        /// Time integration (`method.integrator`); default `symplectic`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum Integrator {
            $(
                $(#[$attr])*
                #[doc = concat!("[`", stringify!($module), "::", stringify!($Type), "`].")]
                $Variant,
            )+
        }

        impl Integrator {
            /// See [`Scheme::EVALUATES`].
            pub fn evaluates(self) -> bool {
                match self { $( Integrator::$Variant => <$module::$Type as Scheme>::EVALUATES, )+ }
            }
            /// See [`Scheme::F32`].
            pub fn f32(self) -> bool {
                match self { $( Integrator::$Variant => <$module::$Type as Scheme>::F32, )+ }
            }
            /// See [`Scheme::check`].
            pub fn check(self, method: &Method) -> Result<(), String> {
                match self { $( Integrator::$Variant => $module::$Type.check(method), )+ }
            }
            /// See [`Scheme::start`].
            pub fn start<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
                match self { $( Integrator::$Variant => $module::$Type.start(sim), )+ }
            }
            /// See [`Scheme::advance`].
            pub fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
                match self { $( Integrator::$Variant => $module::$Type.advance(sim), )+ }
            }
            /// See [`Scheme::cfl`].
            pub fn cfl<const D: usize, R: Real>(
                self,
                sim: &Simulation<D, R>,
                cfl: &time_step::Cfl,
            ) -> f64 {
                match self { $( Integrator::$Variant => $module::$Type.cfl(sim, cfl), )+ }
            }
        }
    };
}

integrators! {
    ForwardEuler => forward_euler::ForwardEuler,
    SymplecticEuler => symplectic_euler::SymplecticEuler,
    Leapfrog => leapfrog::Leapfrog,
    Clavet2005 => clavet2005::Clavet2005,
    Symplectic => verlet::SymplecticVerlet,
    Stokes => creeping_flow::CreepingFlow,
    Dfsph => bender_koschier2015::BenderKoschier2015,
}
