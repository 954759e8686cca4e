//! Scenes: parameterised builders in physical units (m, kg, s), sized by particle count or
//! spacing. Each builds fluid and boundary particles, the domain, and the container used by
//! the leak check. Fluid type 0 is the first (or light) fluid, type 1 the heavy one.
//!
//! One file per scene kind: a parameter struct (the keys of `[scene]` besides `kind`, with
//! their defaults in `impl Default`) implementing [`SceneKind`]. Adding a scene is that file
//! plus one line in the `scenes!` list below (and its section in
//! `docs/experiment-format.md`). Shared parts: [`distribution`] (initial placement),
//! [`walls`] (wall particles), [`assembly`] (fluid regions in a walled tank) and
//! [`stokes_box`] (two layers between mirror sides, for the creeping-flow solver).

pub mod assembly;
pub mod distribution;
pub mod stokes_box;
pub mod walls;

use crate::sim::domain::{Domain, Mirror, Walls};
use crate::sim::eos::EquationOfState;
use crate::sim::method::Method;
use crate::sim::particles::Particles;
use crate::sim::sedimentation::Sedimentation;
pub use distribution::Distribution;
use serde::{Deserialize, Serialize};
pub use walls::WallStyle;

/// The sizing methods of [`SceneKind`] for a struct with the fields `n_particles`, `spacing`
/// and `distribution`, with `$count` fluid particles by default.
macro_rules! sizing {
    ($count:expr) => {
        fn default_count(&self) -> usize {
            $count
        }

        fn sizing(&self) -> $crate::scene::Sizing<'_> {
            $crate::scene::Sizing {
                n_particles: self.n_particles,
                spacing: self.spacing,
                distribution: &self.distribution,
            }
        }
    };
}

/// Registers the scene kinds: `Variant => module::Type = "tag"`, one line each. Declares the
/// module, and writes the [`Scene`] enum (internally tagged by `kind`) and its dispatch.
macro_rules! scenes {
    ($($variant:ident => $module:ident :: $ty:ident = $tag:literal,)*) => {
        $(
            pub mod $module;
            pub use $module::$ty;
        )*

        /// The scene of an experiment (`[scene]`, `kind = "..."`). Every length is in metres.
        /// Set either `n_particles` (fluid particles) or `spacing`; the other follows from
        /// the fluid area.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind")]
        pub enum Scene {
            $(
                #[doc = concat!("`kind = \"", $tag, "\"`: see [`", stringify!($ty), "`].")]
                #[serde(rename = $tag)]
                $variant($ty),
            )*
        }

        impl Scene {
            /// The tag of every scene kind, in registration order.
            pub const KINDS: &'static [&'static str] = &[$($tag),*];

            /// The tag of the scene (`dam_break`, ...).
            pub fn tag(&self) -> &'static str {
                match self {
                    $(Scene::$variant(_) => $tag,)*
                }
            }

            /// The scene's parameters behind the common trait.
            pub fn kind(&self) -> &dyn SceneKind {
                match self {
                    $(Scene::$variant(s) => s,)*
                }
            }

            fn build_kind(&self, ctx: &Context, fill: &Fill<'_>) -> Built<2> {
                match self {
                    $(Scene::$variant(s) => s.build(ctx, fill),)*
                }
            }
        }
    };
}

scenes! {
    Box => r#box::BoxScene = "box",
    DamBreak => dam_break::DamBreak = "dam_break",
    SlopedBed => sloped_bed::SlopedBed = "sloped_bed",
    Layered => layered::Layered = "layered",
    Hydrostatic => hydrostatic::Hydrostatic = "hydrostatic",
    RayleighTaylor => rayleigh_taylor::RayleighTaylor = "rayleigh_taylor",
    VanKeken => van_keken::VanKeken = "van_keken",
    Downbuilding => downbuilding::Downbuilding = "downbuilding",
}

/// The sizing keys every scene takes: `n_particles`, `spacing`, `distribution`.
#[derive(Clone, Copy, Debug)]
pub struct Sizing<'a> {
    /// Fluid particles wanted.
    pub n_particles: Option<usize>,
    /// Particle spacing (m); not together with `n_particles`.
    pub spacing: Option<f64>,
    /// Initial placement.
    pub distribution: &'a Distribution,
}

/// How a builder fills its fluid regions, resolved from the sizing keys.
#[derive(Clone, Copy, Debug)]
pub struct Fill<'a> {
    /// Particle spacing (m).
    pub dx: f64,
    /// Initial placement.
    pub distribution: &'a Distribution,
    /// Particle count of a random distribution.
    pub n_random: usize,
}

/// One scene kind: its parameters (the struct implementing this) and what the harness needs
/// of them. Lengths are in metres.
pub trait SceneKind {
    /// Fluid particles when neither `n_particles` nor `spacing` is given.
    fn default_count(&self) -> usize;
    /// The sizing keys.
    fn sizing(&self) -> Sizing<'_>;
    /// Width of the initial fluid region, which a lattice should fill exactly (m).
    fn fit_width(&self) -> f64;
    /// Height of the fluid column (m): sets the default sound speed and wall strength.
    fn fluid_height(&self) -> f64;
    /// Area of the initial fluid (m^2): its width times its height.
    fn fluid_area(&self) -> f64 {
        self.fit_width() * self.fluid_height()
    }
    /// The characteristic length (m) that resolutions are measured in (particles per
    /// length): depth, column width, box width or height.
    fn length(&self) -> f64;
    /// Checks the ranges of the scene's own keys; the message names the key.
    fn validate(&self) -> Result<(), String>;
    /// Checks that the scene is large enough for a kernel of support radius `support` (m).
    fn check_support(&self, _support: f64) -> Result<(), String> {
        Ok(())
    }
    /// Checks that `method` can model the scene; the message names the keys.
    fn check_method(&self, _method: &Method) -> Result<(), String> {
        Ok(())
    }
    /// The scene-specific diagnostics at spacing `dx`.
    fn probe(&self, dx: f64) -> Probe;
    /// Builds the particles. `ctx.walls` must already reflect the method's support radius.
    fn build(&self, ctx: &Context, fill: &Fill<'_>) -> Built<2>
    where
        Self: Sized;
}

impl Scene {
    /// Particle spacing (m): `spacing` if set, else `sqrt(area / n_particles)` rounded so that
    /// a whole number of lattice columns fills the fluid's width.
    pub fn spacing(&self) -> f64 {
        let k = self.kind();
        let s = k.sizing();
        s.spacing.unwrap_or_else(|| {
            let n = s.n_particles.unwrap_or(k.default_count());
            let raw = (k.fluid_area() / n as f64).sqrt();
            let w = k.fit_width();
            w / (w / raw).round().max(1.0)
        })
    }

    /// Height of the fluid column (m): sets the default sound speed and wall strength.
    pub fn fluid_height(&self) -> f64 {
        self.kind().fluid_height()
    }

    /// The characteristic length (m) that resolutions are measured in.
    pub fn length(&self) -> f64 {
        self.kind().length()
    }

    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        let s = self.kind().sizing();
        if s.n_particles == Some(0) {
            return Err("scene.n_particles must be >= 1 (no particles)".into());
        }
        if let Some(dx) = s.spacing {
            if !(dx > 0.0) {
                return Err(format!("scene.spacing must be > 0, got {dx}"));
            }
        }
        if s.n_particles.is_some() && s.spacing.is_some() {
            return Err("scene.n_particles and scene.spacing are both set: give one".into());
        }
        if let Distribution::Jittered { amplitude } = s.distribution {
            if !(0.0..0.5).contains(amplitude) {
                return Err(format!(
                    "scene.distribution.jittered.amplitude must be in [0, 0.5), got {amplitude}"
                ));
            }
        }
        self.kind().validate()
    }

    /// Area of the initial fluid (m^2).
    pub fn fluid_area(&self) -> f64 {
        self.kind().fluid_area()
    }

    /// Width and height of the container the particles live in (m), walls and headroom
    /// excluded: what sizes the wall layers and the neighbour grid before the scene is built.
    pub fn container_size(&self) -> [f64; 2] {
        match self {
            Scene::Box(s) => [s.width, s.height],
            Scene::Hydrostatic(s) => [s.width, s.height],
            Scene::RayleighTaylor(s) => [s.width, s.height],
            Scene::Downbuilding(s) => [s.width, s.height],
            Scene::DamBreak(s) => [s.tank_width, s.tank_height],
            Scene::SlopedBed(s) => [
                s.tank_width,
                s.tank_height.max(s.slope * (s.tank_width - s.slope_start)),
            ],
            Scene::Layered(s) => [s.width, s.light_thickness + s.heavy_thickness],
            Scene::VanKeken(s) => [s.width, if s.lid { s.height } else { 2.0 * s.height }],
        }
    }

    /// Checks that the scene is large enough for a kernel of support radius `support` (m).
    pub fn check_support(&self, support: f64) -> Result<(), String> {
        self.kind().check_support(support)
    }

    /// Checks that `method` can model the scene.
    pub fn check_method(&self, method: &Method) -> Result<(), String> {
        self.kind().check_method(method)
    }

    /// Builds the particles. `ctx.walls` must already reflect the method's support radius.
    pub fn build(&self, ctx: &Context) -> Built<2> {
        let k = self.kind();
        let s = k.sizing();
        // A random distribution sized by spacing draws as many particles as a lattice holds.
        let n_random = match (s.n_particles, s.spacing) {
            (Some(n), _) => n,
            (None, Some(dx)) => (k.fluid_area() / (dx * dx)).round().max(1.0) as usize,
            (None, None) => k.default_count(),
        };
        let fill = Fill {
            dx: self.spacing(),
            distribution: s.distribution,
            n_random,
        };
        self.build_kind(ctx, &fill)
    }
}

/// Checks that every `(key, value)` is positive: `scene.<key> must be > 0`.
pub fn positive(values: &[(&str, f64)]) -> Result<(), String> {
    for &(key, v) in values {
        if !(v > 0.0) {
            return Err(format!("scene.{key} must be > 0, got {v}"));
        }
    }
    Ok(())
}

/// Checks that `inner` does not exceed `outer`: `scene.<a> must not exceed scene.<b>`.
pub fn fits(inner: f64, outer: f64, a: &str, b: &str) -> Result<(), String> {
    if inner > outer {
        Err(format!(
            "scene.{a} ({inner}) must not exceed scene.{b} ({outer})"
        ))
    } else {
        Ok(())
    }
}

/// Refuses a method other than the creeping-flow integrator for a scene with free-slip
/// sides, and particle shifting under a free surface.
pub fn check_stokes(tag: &str, method: &Method, free_surface: bool) -> Result<(), String> {
    if method.integrator != crate::sim::method::Integrator::Stokes {
        return Err(format!(
            "scene.kind = \"{tag}\" has free-slip sides, which only \
             method.integrator = \"stokes\" models"
        ));
    }
    let shifting = method.stokes_params().shifting;
    if free_surface && shifting > 0.0 {
        return Err(format!(
            "method.stokes.shifting = {shifting} with scene.kind = \"{tag}\", which has a \
             free surface: shifting pushes the particles under a free surface outwards \
             (measured in down-building: mean density error 8 % -> 29 %); it is for closed \
             boxes (van_keken with its lid); set it to 0"
        ));
    }
    Ok(())
}

/// What the builder needs to know of the method and physics.
#[derive(Clone, Debug)]
pub struct Context {
    /// Rest density of the first (light) fluid (kg/m^2).
    pub rest_density: f64,
    /// Magnitude of gravity (m/s^2), for the hydrostatic initial density.
    pub gravity: f64,
    /// The equation of state, for the hydrostatic initial density.
    pub eos: EquationOfState,
    /// Wall particle layout.
    pub walls: WallStyle,
    /// Seed of the run.
    pub seed: u64,
}

/// Which scene-specific diagnostics apply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Probe {
    /// Nothing scene-specific.
    None,
    /// Surge front and residual column of a dam break: column width `a` (m) and the left
    /// wall at `x = 0`.
    DamBreak {
        /// Column width (m).
        a: f64,
    },
    /// Two fluids with an interface initially at height `y0` (m), bins of width `bin` (m).
    Interface {
        /// Initial mean interface height (m).
        y0: f64,
        /// Column width used to find the interface (m).
        bin: f64,
        /// Domain width (m).
        width: f64,
        /// Height of the lid or top wall (m).
        top: f64,
    },
    /// Down-building: the interface (initially at `y0`) and the sediment surface, in columns
    /// of width `bin` (m) across `width` (m).
    Surface {
        /// Initial mean interface height (m).
        y0: f64,
        /// Column width (m).
        bin: f64,
        /// Domain width (m).
        width: f64,
        /// Top of the box, where sedimentation stops (m).
        top: f64,
    },
    /// Hydrostatic tank of depth `depth` (m): pressure against `ρ0 g (H - y)`.
    Hydrostatic {
        /// Water depth (m).
        depth: f64,
    },
}

/// A built scene.
#[derive(Clone, Debug)]
pub struct Built<const D: usize> {
    /// Fluid and boundary particles.
    pub particles: Particles<D>,
    /// The domain (container plus headroom and walls).
    pub domain: Domain<D>,
    /// The container for the leak check.
    pub walls: Walls<D>,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Rest density of each fluid type.
    pub rest_density: Vec<f64>,
    /// Scene-specific diagnostics.
    pub probe: Probe,
    /// Free-slip mirror planes.
    pub mirrors: Vec<Mirror>,
    /// Sediment deposited during the run.
    pub sedimentation: Option<Sedimentation>,
}
