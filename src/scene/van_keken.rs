//! `van_keken`: the Stokes-regime Rayleigh-Taylor box of van Keken et al. (1997).

use super::stokes_box::StokesBox;
use super::{
    check_stokes, fits, positive, Built, Context, Distribution, Fill, Probe, SceneKind,
};
use crate::sim::method::Method;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Stokes-regime Rayleigh-Taylor box of van Keken et al. (1997): a buoyant layer (fluid 0)
/// below the interface `y = interface + amplitude cos(modes π x / width)` under a dense one
/// (fluid 1), no-slip walls at the bottom and (with `lid`) the top, free-slip mirror planes
/// at both sides. Defaults are case 1a. With `lid = false` the top is a free surface. The
/// lattice is stretched (by less than half a spacing over the box) so that whole numbers of
/// rows and columns fill the width and height: a particle and its mirror image are then
/// exactly one spacing apart. Only `integrator = "stokes"` models free-slip sides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VanKeken {
    /// Fluid particles; default 5000.
    pub n_particles: Option<usize>,
    /// Particle spacing (m); overrides `n_particles`.
    pub spacing: Option<f64>,
    /// Initial distribution; default lattice.
    #[serde(deserialize_with = "crate::sim::method::tag_or_table")]
    pub distribution: Distribution,
    /// Box width, half the perturbation's wavelength (m); default 0.9142.
    pub width: f64,
    /// Height of the fluid (m); default 1.
    pub height: f64,
    /// Mean interface height (m); default 0.2.
    pub interface: f64,
    /// Perturbation amplitude (m); default 0.02.
    pub amplitude: f64,
    /// Half-wavelengths of the perturbation across the width; default 1.
    pub modes: u32,
    /// Dense over buoyant density ratio; default 1.01 (1010 over 1000 kg/m^3).
    pub density_ratio: f64,
    /// A no-slip lid at `height`; default true.
    pub lid: bool,
    /// Fit the lattice to the interface; default true. Each column of the lattice is
    /// stretched, linearly below and above, so that the interface runs exactly midway
    /// between two rows: the layers then have the benchmark's smooth interface, not a
    /// staircase one row high (measured at 40 particles per height, h = 2 dx: the staircase
    /// starts the flow at vrms 2.54e-4, the fitted lattice at 1.877e-4, against the 1.853e-4
    /// of linear theory). Applies to the lattice and jittered distributions.
    pub fitted: bool,
}

impl Default for VanKeken {
    fn default() -> Self {
        VanKeken {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            width: 0.9142,
            height: 1.0,
            interface: 0.2,
            amplitude: 0.02,
            modes: 1,
            density_ratio: 1.01,
            lid: true,
            fitted: true,
        }
    }
}

impl SceneKind for VanKeken {
    sizing!(5000);

    fn fluid_height(&self) -> f64 {
        self.height
    }

    fn fit_width(&self) -> f64 {
        self.width
    }

    fn length(&self) -> f64 {
        self.height
    }

    fn validate(&self) -> Result<(), String> {
        let (height, interface, amplitude) = (self.height, self.interface, self.amplitude);
        positive(&[
            ("width", self.width),
            ("height", height),
            ("interface", interface),
            ("density_ratio", self.density_ratio),
            ("modes", self.modes as f64),
        ])?;
        fits(interface, height, "interface", "height")?;
        if interface - amplitude.abs() <= 0.0 || interface + amplitude.abs() >= height {
            return Err(format!(
                "scene.amplitude ({amplitude}) must keep the interface inside the \
                 box: interface ± |amplitude| within (0, height = {height})"
            ));
        }
        Ok(())
    }

    fn check_method(&self, method: &Method) -> Result<(), String> {
        check_stokes("van_keken", method, !self.lid)
    }

    fn probe(&self, dx: f64) -> Probe {
        Probe::Interface {
            y0: self.interface,
            bin: (2.0 * dx).max(self.width / 200.0),
            width: self.width,
            top: self.height,
        }
    }

    fn build(&self, ctx: &Context, fill: &Fill<'_>) -> Built<2> {
        let rho0 = ctx.rest_density;
        let (interface, amplitude) = (self.interface, self.amplitude);
        let k = self.modes as f64 * PI / self.width;
        let y_int = move |x: f64| interface + amplitude * (k * x).cos();
        StokesBox {
            width: self.width,
            height: self.height,
            interface,
            y_int: &y_int,
            rest: vec![rho0, rho0 * self.density_ratio],
            lid: self.lid,
            fitted: self.fitted,
            top: if self.lid {
                self.height
            } else {
                2.0 * self.height
            },
        }
        .build(ctx, fill, self.probe(fill.dx))
    }
}
