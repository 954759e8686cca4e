//! `downbuilding`: salt under a sediment cover that grows during the run (Fernandez & Kaus
//! 2015; the report's §3.3-3.4).

use super::stokes_box::StokesBox;
use super::{
    check_stokes, distribution, fits, positive, Built, Context, Distribution, Fill, Probe,
    SceneKind,
};
use crate::sim::method::Method;
use crate::sim::sedimentation::Sedimentation;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Down-building: a buoyant salt layer (fluid 0) under a thin sediment overburden (fluid 1)
/// with a free surface, on a no-slip floor between free-slip mirror sides; during the run
/// sediment fills the surface up to a level rising at `sedimentation_rate` (see
/// `sim::sedimentation`), until the level reaches `height`. The interface carries random
/// noise of modes 1 to `modes`, so the Rayleigh-Taylor instability picks its own wavelength.
/// The lattice is fitted to the interface as in `van_keken`. Only `integrator = "stokes"`
/// models it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Downbuilding {
    /// Fluid particles at the start; default 4000.
    pub n_particles: Option<usize>,
    /// Particle spacing (m); overrides `n_particles`.
    pub spacing: Option<f64>,
    /// Initial distribution; default lattice.
    #[serde(deserialize_with = "crate::sim::method::tag_or_table")]
    pub distribution: Distribution,
    /// Box width (m); default 3.
    pub width: f64,
    /// Top of the box, where the sedimentation level stops (m); default 1.
    pub height: f64,
    /// Salt layer thickness (m); default 0.2.
    pub salt: f64,
    /// Initial sediment thickness over the salt (m); default 0.05.
    pub overburden: f64,
    /// Largest displacement of the interface noise (m); default 0.005.
    pub amplitude: f64,
    /// Half-wavelengths across the width of the noise's shortest mode; default 12.
    pub modes: u32,
    /// Sediment over salt density ratio; default 1.1.
    pub density_ratio: f64,
    /// Rise of the sedimentation level (m/s); default 0 (no sedimentation).
    pub sedimentation_rate: f64,
    /// Fit the lattice to the interface; default true.
    pub fitted: bool,
}

impl Default for Downbuilding {
    fn default() -> Self {
        Downbuilding {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            width: 3.0,
            height: 1.0,
            salt: 0.2,
            overburden: 0.05,
            amplitude: 0.005,
            modes: 12,
            density_ratio: 1.1,
            sedimentation_rate: 0.0,
            fitted: true,
        }
    }
}

impl SceneKind for Downbuilding {
    sizing!(4000);

    fn fluid_height(&self) -> f64 {
        self.salt + self.overburden
    }

    fn fit_width(&self) -> f64 {
        self.width
    }

    fn length(&self) -> f64 {
        self.salt
    }

    fn validate(&self) -> Result<(), String> {
        let (salt, overburden, amplitude) = (self.salt, self.overburden, self.amplitude);
        positive(&[
            ("width", self.width),
            ("height", self.height),
            ("salt", salt),
            ("overburden", overburden),
            ("density_ratio", self.density_ratio),
            ("modes", self.modes as f64),
        ])?;
        fits(
            salt + overburden,
            self.height,
            "salt + scene.overburden",
            "height",
        )?;
        if !(amplitude >= 0.0 && amplitude < salt.min(overburden)) {
            return Err(format!(
                "scene.amplitude ({amplitude}) must be >= 0 and below both the salt \
                 ({salt}) and the overburden ({overburden}) thickness"
            ));
        }
        if !(self.sedimentation_rate >= 0.0) {
            return Err(format!(
                "scene.sedimentation_rate must be >= 0, got {}",
                self.sedimentation_rate
            ));
        }
        Ok(())
    }

    fn check_method(&self, method: &Method) -> Result<(), String> {
        check_stokes("downbuilding", method, true)
    }

    fn probe(&self, dx: f64) -> Probe {
        Probe::Surface {
            y0: self.salt,
            bin: dx,
            width: self.width,
            top: self.height,
        }
    }

    fn build(&self, ctx: &Context, fill: &Fill<'_>) -> Built<2> {
        let (rho0, dx) = (ctx.rest_density, fill.dx);
        let (width, salt, modes) = (self.width, self.salt, self.modes);
        // Random noise on the interface: modes 1..=modes with uniform random weights, scaled
        // so the largest displacement is `amplitude`.
        let mut rng = distribution::named_rng(ctx.seed, "scene.interface");
        let weights: Vec<f64> = (0..modes).map(|_| rng.random_range(-1.0..=1.0)).collect();
        let shape = move |x: f64| -> f64 {
            weights
                .iter()
                .enumerate()
                .map(|(m, w)| w * ((m as f64 + 1.0) * PI * x / width).cos())
                .sum()
        };
        let samples = 64 * modes.max(1) as usize;
        let peak = (0..=samples)
            .map(|i| shape(width * i as f64 / samples as f64).abs())
            .fold(0.0, f64::max);
        let scale = if peak > 0.0 {
            self.amplitude / peak
        } else {
            0.0
        };
        let y_int = move |x: f64| salt + scale * shape(x);
        let fluid = salt + self.overburden;
        let mut built = StokesBox {
            width,
            height: fluid,
            interface: salt,
            y_int: &y_int,
            rest: vec![rho0, rho0 * self.density_ratio],
            lid: false,
            fitted: self.fitted,
            top: self.height + 2.0 * dx,
        }
        .build(ctx, fill, self.probe(dx));
        let columns = ((width / dx).round() as usize).max(1);
        let row = fluid / ((fluid / dx).round()).max(1.0);
        built.sedimentation = Some(Sedimentation {
            rate: self.sedimentation_rate,
            level: fluid,
            ceiling: self.height,
            columns,
            column_width: width / columns as f64,
            row,
            kind: 1,
            rest_density: rho0 * self.density_ratio,
            deposited: 0,
        });
        built
    }
}
