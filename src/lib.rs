//! # sphlab
//!
//! An experiment harness for Smoothed Particle Hydrodynamics (SPH). It reproduces the 2-D
//! methods of the student report "Smoothed Particle Hydrodynamics: towards salt diapirs"
//! (Moloney; see `docs/methods.md`) exactly as written, and beside them offers validated
//! weakly compressible SPH, so experiments can show where and why each method fails.
//!
//! The flow of data: an experiment definition ([`experiment`]) expands into runs; each run
//! builds a [`scene`] with a [`sim::method::Method`] into a [`sim::step::Simulation`], steps
//! it, measures [`diagnostics`] and writes them through [`output`].
//!
//! ## Methods and their sources
//! - Kernels ([`sim::kernel`]): poly6 (Müller et al. 2003), linear (report eq. 2.4), Clavet
//!   2005 quadratic and cubic, spiky, cubic spline (Monaghan 1992), Wendland C2 (Wendland
//!   1995), each normalised in 2-D and 3-D.
//! - Density: summation (eq. 1.12), number density (Solenthaler & Pajarola 2008), continuity
//!   with δ-SPH diffusion (Molteni & Colagrossi 2009).
//! - Equations of state ([`sim::eos`]): linear (eq. 1.10), Tait (eq. 1.11).
//! - Pressure ([`sim::forces::pressure`]): the report's standard form (eq. 1.9), Monaghan
//!   (1992) symmetric, Solenthaler & Pajarola (2008) volume form, the report's Clavet force
//!   with near-pressure (eq. 2.1).
//! - Viscosity ([`sim::forces::viscosity`]): Müller et al. (2003) Laplacian (eq. 1.13),
//!   Morris et al. (1997), Clavet (eq. 2.2), Monaghan (1992) artificial viscosity.
//! - Walls ([`sim::forces::boundary`]): Lennard-Jones wall particles (Liu & Liu 2003,
//!   eq. 1.14), dynamic boundary particles (Crespo et al. 2007), generalised walls (Adami et
//!   al. 2012).
//! - Integrators ([`sim::method::Integrator`]): forward Euler (eqs. 1.15-1.16), symplectic
//!   Euler, kick-drift-kick leapfrog, symplectic position Verlet; fixed or CFL time step.
//! - Neighbour search ([`sim::neighbours`]): counting-sorted cell grid, all-pairs oracle.

// Range checks are written `!(x > 0.0)` on purpose: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

pub mod bench;
pub mod diagnostics;
pub mod experiment;
pub mod output;
pub mod physics;
pub mod scene;
pub mod setup;
pub mod sim;
pub mod slurm;
pub mod validation;
