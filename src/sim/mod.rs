//! The SPH engine: particles, kernels, equations of state, forces by family, the evaluation,
//! neighbour search, integration schemes and the stability monitor. It knows nothing of TOML
//! files, CSV or Rerun.

pub mod dfsph;
pub mod domain;
pub mod eos;
pub mod evaluate;
pub mod forces;
pub mod integrate;
pub mod kernel;
pub mod method;
pub mod neighbours;
pub(crate) mod parallel;
pub mod particles;
pub mod real;
pub mod sedimentation;
pub mod stability;
pub mod step;
pub mod stokes;
pub mod vector;

/// Smallest work unit handed to a rayon worker; results do not depend on it.
pub(crate) const MIN_CHUNK: usize = 256;
