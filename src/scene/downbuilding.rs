//! `downbuilding`: salt under a sediment cover that grows during the run (Fernandez & Kaus
//! 2015; the report's §3.3-3.4).

use super::stokes_box::StokesBox;
use super::{
    check_stokes, distribution, fits, positive, Built, Context, Distribution, Fill, Probe,
    SceneKind,
};
use crate::sim::method::Method;
use crate::sim::sedimentation::Sedimentation;
use crate::sim::vector::Vector;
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
    /// Dimension, 2 or 3; default 2.
    #[serde(skip_serializing_if = "super::is_2d")]
    pub dim: usize,
    /// Extent along `z` in 3-D (m); default `width`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breadth: Option<f64>,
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
            dim: 2,
            breadth: None,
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

impl Downbuilding {
    /// The interface noise: a sum of the modes `cos(m π x / width)` for `m = 1..=modes`
    /// (in 3-D `cos(m π x / width) cos(n π z / breadth)` for `m, n = 0..=modes`, not both
    /// 0) with uniform random weights in `[-1, 1]` from the stream `scene.interface`, scaled
    /// so its largest displacement (on a grid of `64 modes` points, in 3-D `8 modes` per
    /// axis) is `amplitude`.
    fn noise<const D: usize>(&self, seed: u64) -> impl Fn(Vector<D>) -> f64 {
        let (width, breadth, modes) = (self.width, self.breadth(), self.modes);
        let mut rng = distribution::named_rng(seed, "scene.interface");
        let pairs: Vec<(u32, u32)> = if D == 3 {
            (0..=modes)
                .flat_map(|n| (0..=modes).map(move |m| (m, n)))
                .filter(|&mn| mn != (0, 0))
                .collect()
        } else {
            (1..=modes).map(|m| (m, 0)).collect()
        };
        let weights: Vec<(f64, f64, f64)> = pairs
            .iter()
            .map(|&(m, n)| (rng.random_range(-1.0..=1.0), m as f64, n as f64))
            .collect();
        let shape = move |x: f64, z: f64| -> f64 {
            weights
                .iter()
                .map(|&(w, m, n)| {
                    let along = w * (m * PI * x / width).cos();
                    if n == 0.0 {
                        along
                    } else {
                        along * (n * PI * z / breadth).cos()
                    }
                })
                .sum()
        };
        let samples = if D == 3 { 8 } else { 64 } * modes.max(1) as usize;
        let planes = if D == 3 { samples } else { 0 };
        let peak = (0..=samples)
            .flat_map(|i| (0..=planes).map(move |k| (i, k)))
            .map(|(i, k)| {
                let z = breadth * k as f64 / samples as f64;
                shape(width * i as f64 / samples as f64, z).abs()
            })
            .fold(0.0, f64::max);
        let scale = if peak > 0.0 {
            self.amplitude / peak
        } else {
            0.0
        };
        move |x: Vector<D>| scale * shape(x[0], if D == 3 { x[D - 1] } else { 0.0 })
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

    fn container_size(&self) -> [f64; 2] {
        [self.width, self.height]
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
        if self.dim == 3 && self.sedimentation_rate > 0.0 {
            return Err(format!(
                "scene.sedimentation_rate = {} with scene.dim = 3: the deposit fills \
                 columns along x only (src/sim/sedimentation.rs); 3-D down-building runs \
                 without sedimentation",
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
            breadth: self.breadth(),
            top: self.height,
        }
    }

    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
        let (rho0, dx) = (ctx.rest_density, fill.dx);
        let (width, salt) = (self.width, self.salt);
        let shape = self.noise::<D>(ctx.seed);
        let y_int = move |x: Vector<D>| salt + shape(x);
        let fluid = salt + self.overburden;
        let mut built = StokesBox {
            width,
            breadth: self.breadth(),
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
