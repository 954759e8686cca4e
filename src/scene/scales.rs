//! The scales of the flow a scene sets up: what the regime check
//! (`crate::experiment::regime`) turns into Reynolds, Froude and Mach numbers and a
//! resolution, to say what a model of the scene needs.

use crate::physics::Physics;

/// The numbers a scene knows about its flow ([`super::SceneKind::scales`]). Lengths in m,
/// speeds in m/s; the speed is an order-of-magnitude estimate, named by `velocity_basis`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// Length of the flow (m), over which the Reynolds and Froude numbers are taken.
    pub length: f64,
    /// Expected flow speed (m/s).
    pub velocity: f64,
    /// How `velocity` is estimated, for the messages.
    pub velocity_basis: &'static str,
    /// Depth of fluid at hydrostatic rest (m): a weakly compressible model compresses it by
    /// about `g depth / c²`.
    pub depth: f64,
    /// The smallest length the scene asks about (m): a layer, a column, a vortex.
    pub smallest: f64,
    /// What that length is, for the messages.
    pub smallest_name: &'static str,
    /// Heavy over light rest density of two fluids; `None` with one fluid.
    pub density_ratio: Option<f64>,
    /// Kinematic viscosity of the Reynolds number (m²/s): the least viscous fluid's where
    /// inertia sets the speed, the more viscous fluid's where viscosity does (the one in the
    /// speed's estimate).
    pub viscosity: f64,
}

/// The magnitude of gravity (m/s²).
pub fn gravity(physics: &Physics) -> f64 {
    physics.gravity.iter().map(|g| g * g).sum::<f64>().sqrt()
}

/// The smallest and largest kinematic viscosity of the two fluids (m²/s).
fn viscosities(physics: &Physics) -> (f64, f64) {
    let (a, b) = (
        physics.viscosity,
        physics.viscosity * physics.viscosity_ratio,
    );
    (a.min(b), a.max(b))
}

impl Scales {
    /// A flow driven by gravity over a fluid of depth `depth` (a column collapsing, water
    /// settling): the free-fall speed `sqrt(2 g depth)` (the speed the default sound speed is
    /// scaled by), or the viscous `g depth² / ν` where that is smaller.
    pub fn free_fall(
        physics: &Physics,
        length: f64,
        depth: f64,
        smallest: (f64, &'static str),
    ) -> Scales {
        let g = gravity(physics);
        let (nu_min, nu_max) = viscosities(physics);
        let inertial = (2.0 * g * depth).sqrt();
        let viscous = g * depth * depth / nu_max.max(f64::MIN_POSITIVE);
        let (velocity, velocity_basis, viscosity) = if viscous < inertial {
            (viscous, "the viscous fall g H²/ν", nu_max)
        } else {
            (inertial, "the free fall sqrt(2 g H)", nu_min)
        };
        Scales {
            length,
            velocity,
            velocity_basis,
            depth,
            smallest: smallest.0,
            smallest_name: smallest.1,
            density_ratio: None,
            viscosity,
        }
    }

    /// A flow driven by buoyancy: a buoyant layer `buoyant` thick under a fluid
    /// `density_ratio` times denser, perturbed at wavelength `wavelength`, in a fluid `depth`
    /// deep. The speed is the inertial `sqrt(A g λ)` (Atwood number `A`) or, where smaller, the
    /// Stokes speed of the buoyant layer `Δρ g b² / μ` (`μ = ρ0 ν` of the more viscous fluid).
    pub fn buoyant(
        physics: &Physics,
        (length, depth): (f64, f64),
        (wavelength, buoyant): (f64, f64),
        density_ratio: f64,
        smallest: (f64, &'static str),
    ) -> Scales {
        let g = gravity(physics);
        let (nu_min, nu_max) = viscosities(physics);
        let atwood = ((density_ratio - 1.0) / (density_ratio + 1.0)).abs();
        let inertial = (atwood * g * wavelength).sqrt();
        let viscous =
            (density_ratio - 1.0).abs() * g * buoyant * buoyant / nu_max.max(f64::MIN_POSITIVE);
        let (velocity, velocity_basis, viscosity) = if viscous < inertial {
            (
                viscous,
                "the Stokes speed Δρ g b²/μ of the buoyant layer",
                nu_max,
            )
        } else {
            (inertial, "the buoyant rise sqrt(A g λ)", nu_min)
        };
        Scales {
            length,
            velocity,
            velocity_basis,
            depth,
            smallest: smallest.0,
            smallest_name: smallest.1,
            density_ratio: Some(density_ratio),
            viscosity,
        }
    }
}
