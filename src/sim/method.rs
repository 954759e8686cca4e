//! The SPH method of a run: which kernel, density, equation of state, pressure force,
//! viscosity, walls, integrator and time step. Every choice is a string-tagged enum so that an
//! experiment definition names methods (`eos = { tait = { gamma = 7 } }`), never numbers; each
//! method is a type in its family's folder (`forces/pressure/monaghan1992.rs`,
//! `integrate/verlet.rs`, ...), re-exported here. Each field documents its default; the
//! defaults are the cheapest sound choice.

use super::dfsph::Dfsph;
pub use super::forces::boundary::{Boundary, LennardJones, LjCutoff};
pub use super::forces::density::diffusion::DensityDiffusion;
pub use super::forces::density::Density;
pub use super::forces::pressure::Pressure;
pub use super::forces::viscosity::Viscosity;
pub use super::integrate::clavet2005::Relaxation;
pub use super::integrate::time_step::TimeStep;
pub use super::integrate::Integrator;
use super::kernel::KernelKind;
use super::stokes::Stokes;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize};

/// Accepts a bare tag (`"leapfrog"`) as shorthand for a tag with default parameters
/// (`{ leapfrog = {} }`), and a one-key table for a tag with parameters.
pub fn tag_or_table<'de, T: DeserializeOwned, De: Deserializer<'de>>(
    d: De,
) -> Result<T, De::Error> {
    let v = toml::Value::deserialize(d)?;
    let v = match v {
        toml::Value::String(s) => {
            let mut t = toml::Table::new();
            t.insert(s, toml::Value::Table(toml::Table::new()));
            toml::Value::Table(t)
        }
        v => v,
    };
    T::deserialize(v).map_err(serde::de::Error::custom)
}

/// Like [`tag_or_table`] for optional parts: `"none"` (or absence) means the part is off.
pub fn optional_tag<'de, T: DeserializeOwned, De: Deserializer<'de>>(
    d: De,
) -> Result<Option<T>, De::Error> {
    let v = toml::Value::deserialize(d)?;
    if v.as_str() == Some("none") {
        return Ok(None);
    }
    tag_or_table(v).map(Some).map_err(serde::de::Error::custom)
}

/// The tag of a method part as written in a definition (`"tait"`, `"leapfrog"`).
pub fn tag_of<T: Serialize>(part: &T) -> String {
    match toml::Value::try_from(part) {
        Ok(toml::Value::String(s)) => s,
        Ok(toml::Value::Table(t)) => t.keys().next().cloned().unwrap_or_default(),
        _ => String::new(),
    }
}

/// Equation of state `p(ρ)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Eos {
    /// Linear `p = k (ρ - ρ0)` (report eq. 1.10).
    Linear {
        /// Stiffness k (m^2/s^2); default `c0^2` from the sound speed.
        #[serde(default)]
        k: Option<f64>,
    },
    /// Tait `p = k ρ0/γ ((ρ/ρ0)^γ - 1)` (report eq. 1.11; Monaghan 1994, Batchelor 1967), so
    /// that `B = k ρ0 / γ`; `γ = 1` is the linear equation.
    Tait {
        /// Exponent γ > 0; default 7 (water).
        #[serde(default = "default_gamma")]
        gamma: f64,
        /// Stiffness k (m^2/s^2); default `c0^2`, i.e. `B = c0^2 ρ0 / γ`.
        #[serde(default)]
        k: Option<f64>,
    },
}

fn default_gamma() -> f64 {
    7.0
}

/// The floating-point type of the particle state and of the explicit step's arithmetic
/// (`method.precision`). Times, step sizes, the scene's geometry and the diagnostics are
/// `f64` in both; `f32` halves the state's memory and rounds every particle and pair
/// quantity to 24 bits (relative rounding `6e-8` against `1e-16`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Double precision (the default).
    #[default]
    F64,
    /// Single precision, for the explicit schemes (not the relaxation, creeping-flow or
    /// DFSPH schemes) with the kernels [`Precision::F32_KERNELS`] and the pressure forces
    /// [`Precision::F32_PRESSURES`].
    F32,
}

impl Precision {
    /// The kernels `f32` is compiled with (see [`crate::sim::evaluate::Compiled`]).
    pub const F32_KERNELS: [KernelKind; 2] = [KernelKind::WendlandC2, KernelKind::CubicSpline];
    /// The pressure forces `f32` is compiled with, by tag.
    pub const F32_PRESSURES: [&'static str; 2] = ["monaghan1992", "solenthaler_pajarola2008"];

    /// The tag as written in a definition (`"f64"`, `"f32"`).
    pub fn tag(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

impl Default for Eos {
    fn default() -> Self {
        Eos::Tait {
            gamma: 7.0,
            k: None,
        }
    }
}

/// A complete SPH method. Defaults give weakly compressible SPH: Wendland C2, continuity
/// density, Tait γ = 7, the symmetric pressure force, Adami walls, symplectic position Verlet, CFL
/// time step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Method {
    /// Kernel for density and pressure gradients; default `wendland_c2`.
    #[serde(default = "default_kernel")]
    pub kernel: KernelKind,
    /// Smoothing length over particle spacing; default 1.3. Ignored when `h` is set.
    #[serde(default = "default_h_factor")]
    pub h_factor: f64,
    /// Absolute smoothing length (m), as in the report's fixed-h set-up; default none.
    #[serde(default)]
    pub h: Option<f64>,
    /// Skin of the neighbour lists, as a fraction of the kernel's support radius; default
    /// 0.1. The lists hold the particles within the support plus the skin and are rebuilt
    /// (with the particles sorted by cell) once a particle has moved half the skin; 0 rebuilds
    /// them at every evaluation. Not used by the relaxation and creeping-flow integrators.
    #[serde(default = "default_skin")]
    pub neighbour_skin: f64,
    /// Density; default `continuity`.
    #[serde(default, deserialize_with = "tag_or_table")]
    pub density: Density,
    /// Density diffusion (continuity only); default none.
    #[serde(default, deserialize_with = "optional_tag")]
    pub density_diffusion: Option<DensityDiffusion>,
    /// Equation of state; default Tait γ = 7.
    #[serde(default, deserialize_with = "tag_or_table")]
    pub eos: Eos,
    /// Pressure force; default `monaghan1992`.
    #[serde(default, deserialize_with = "tag_or_table")]
    pub pressure: Pressure,
    /// Viscosity; default none (costs nothing).
    #[serde(default, deserialize_with = "optional_tag")]
    pub viscosity: Option<Viscosity>,
    /// Walls; default `adami2012`. Only used when the scene has walls.
    #[serde(default, deserialize_with = "tag_or_table")]
    pub boundary: Boundary,
    /// Integrator; default `symplectic`.
    #[serde(default = "default_integrator")]
    pub integrator: Integrator,
    /// Time step; default `cfl`.
    #[serde(default, deserialize_with = "tag_or_table")]
    pub time_step: TimeStep,
    /// Clavet (2005) relaxation parameters, for `integrator = "clavet2005"`; default none.
    #[serde(default)]
    pub relaxation: Option<Relaxation>,
    /// Creeping-flow solver parameters, for `integrator = "stokes"`; default
    /// [`Stokes::default`].
    #[serde(default)]
    pub stokes: Option<Stokes>,
    /// DFSPH solver parameters, for `integrator = "dfsph"`; default [`Dfsph::default`].
    #[serde(default)]
    pub dfsph: Option<Dfsph>,
    /// Floating-point type of the particle state and the explicit step; default `f64`.
    #[serde(default, skip_serializing_if = "is_f64")]
    pub precision: Precision,
}

fn is_f64(p: &Precision) -> bool {
    *p == Precision::F64
}

fn default_kernel() -> KernelKind {
    KernelKind::WendlandC2
}
fn default_h_factor() -> f64 {
    1.3
}
fn default_skin() -> f64 {
    0.1
}
fn default_integrator() -> Integrator {
    Integrator::Symplectic
}

impl Default for Method {
    fn default() -> Self {
        Method {
            kernel: default_kernel(),
            h_factor: default_h_factor(),
            h: None,
            neighbour_skin: default_skin(),
            density: Density::default(),
            density_diffusion: None,
            eos: Eos::default(),
            pressure: Pressure::default(),
            viscosity: None,
            boundary: Boundary::default(),
            integrator: default_integrator(),
            time_step: TimeStep::default(),
            relaxation: None,
            stokes: None,
            dfsph: None,
            precision: Precision::F64,
        }
    }
}

impl Method {
    /// Checks ranges and combinations; the message names the key and what is allowed.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.h_factor > 0.0) {
            return Err(format!(
                "method.h_factor must be > 0, got {}",
                self.h_factor
            ));
        }
        if let Some(h) = self.h {
            if !(h > 0.0) {
                return Err(format!("method.h must be > 0, got {h}"));
            }
        }
        if !(0.0..=1.0).contains(&self.neighbour_skin) {
            return Err(format!(
                "method.neighbour_skin must be in [0, 1] (a fraction of the support radius), got {}",
                self.neighbour_skin
            ));
        }
        match &self.eos {
            Eos::Tait { gamma, k } => {
                if !(*gamma > 0.0) {
                    return Err(format!("method.eos.tait.gamma must be > 0, got {gamma}"));
                }
                check_positive("method.eos.tait.k", *k)?;
            }
            Eos::Linear { k } => check_positive("method.eos.linear.k", *k)?,
        }
        if self.density_diffusion.is_some() && !self.density.is_rate() {
            return Err(
                "method.density_diffusion needs method.density = \"continuity\" (it diffuses the \
                 density rate)"
                    .into(),
            );
        }
        if let Some(d) = &self.density_diffusion {
            d.check()?;
        }
        self.density.check()?;
        self.pressure.check()?;
        if let Some(v) = &self.viscosity {
            v.check()?;
        }
        if self.boundary.dynamic() && !self.density.is_rate() {
            return Err("method.boundary = \"crespo2007\" needs method.density = \
                        \"continuity\" (dynamic boundary particles evolve their density)"
                .into());
        }
        self.boundary.check()?;
        if self.relaxation.is_some() && self.integrator != Integrator::Clavet2005 {
            return Err("method.relaxation is only used with method.integrator = \
                        \"clavet2005\""
                .into());
        }
        if self.stokes.is_some() && self.integrator != Integrator::Stokes {
            return Err("method.stokes is only used with method.integrator = \"stokes\"".into());
        }
        if self.dfsph.is_some() && self.integrator != Integrator::Dfsph {
            return Err("method.dfsph is only used with method.integrator = \"dfsph\"".into());
        }
        self.integrator.check(self)?;
        if self.precision == Precision::F32 {
            self.check_f32()?;
        }
        self.time_step.check()
    }

    /// The parts `precision = "f32"` is available with: an explicit integrator, and the
    /// kernels and pressure forces `f32` is compiled with.
    fn check_f32(&self) -> Result<(), String> {
        let quoted = |tags: &[String]| {
            tags.iter()
                .map(|t| format!("\"{t}\""))
                .collect::<Vec<_>>()
                .join(" or ")
        };
        if !self.integrator.f32() {
            return Err(format!(
                "method.precision = \"f32\" is not available with method.integrator = \"{}\" \
                 (it runs in f64 only); use precision = \"f64\" or an explicit integrator",
                tag_of(&self.integrator)
            ));
        }
        if !Precision::F32_KERNELS.contains(&self.kernel) {
            let kernels: Vec<String> = Precision::F32_KERNELS.iter().map(tag_of).collect();
            return Err(format!(
                "method.precision = \"f32\" is compiled for method.kernel = {}, not \"{}\"",
                quoted(&kernels),
                tag_of(&self.kernel)
            ));
        }
        let pressure = tag_of(&self.pressure);
        if !Precision::F32_PRESSURES.contains(&pressure.as_str()) {
            let pressures: Vec<String> = Precision::F32_PRESSURES
                .iter()
                .map(|t| t.to_string())
                .collect();
            return Err(format!(
                "method.precision = \"f32\" is compiled for method.pressure = {}, not \"{pressure}\"",
                quoted(&pressures)
            ));
        }
        Ok(())
    }

    /// The creeping-flow parameters in effect with `integrator = "stokes"`.
    pub fn stokes_params(&self) -> Stokes {
        self.stokes.unwrap_or_default()
    }

    /// The DFSPH parameters in effect with `integrator = "dfsph"`.
    pub fn dfsph_params(&self) -> Dfsph {
        self.dfsph.unwrap_or_default()
    }
}

fn check_positive(key: &str, v: Option<f64>) -> Result<(), String> {
    match v {
        Some(x) if !(x > 0.0) => Err(format!("{key} must be > 0, got {x}")),
        _ => Ok(()),
    }
}
