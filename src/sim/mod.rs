//! The SPH engine: particles, kernels, equations of state, forces, neighbour search,
//! integration and the stability monitor. It knows nothing of TOML files, CSV or Rerun.

pub mod dfsph;
pub mod domain;
pub mod eos;
pub mod forces;
pub mod kernel;
pub mod method;
pub mod neighbours;
pub mod particles;
pub mod sedimentation;
pub mod stability;
pub mod step;
pub mod stokes;
pub mod vector;
