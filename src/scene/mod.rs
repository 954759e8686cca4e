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
pub mod scales;
pub mod stokes_box;
pub mod walls;

use crate::physics::Physics;
use crate::sim::domain::{Domain, Mirror, Walls};
use crate::sim::eos::EquationOfState;
use crate::sim::method::Method;
use crate::sim::particles::Particles;
use crate::sim::sedimentation::Sedimentation;
pub use distribution::Distribution;
pub use layered::{finite_depth_growth_rate, viscous_growth_rate};
pub use scales::Scales;
use serde::{Deserialize, Serialize};
pub use van_keken::two_layer_growth_rate;
pub use walls::WallStyle;

/// The sizing methods of [`SceneKind`] for a struct with the fields `n_particles`, `spacing`,
/// `distribution`, `dim` and `breadth`, with `$count` fluid particles by default.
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
                dim: self.dim,
                breadth: self.breadth,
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

            fn build_kind<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
                match self {
                    $(Scene::$variant(s) => s.build::<D>(ctx, fill),)*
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
    TaylorGreen => taylor_green::TaylorGreen = "taylor_green",
}

/// The keys every scene takes: `n_particles`, `spacing`, `distribution`, `dim`, `breadth`.
#[derive(Clone, Copy, Debug)]
pub struct Sizing<'a> {
    /// Fluid particles wanted.
    pub n_particles: Option<usize>,
    /// Particle spacing (m); not together with `n_particles`.
    pub spacing: Option<f64>,
    /// Initial placement.
    pub distribution: &'a Distribution,
    /// Dimension, 2 or 3.
    pub dim: usize,
    /// Extent along `z` in 3-D (m); default the fluid's width.
    pub breadth: Option<f64>,
}

/// `dim = 2`, the default: skipped when a configuration is written out.
pub fn is_2d(dim: &usize) -> bool {
    *dim == 2
}

/// `modes_z = 0`, the default: skipped when a configuration is written out.
pub fn is_zero(modes: &u32) -> bool {
    *modes == 0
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
    /// Width and height of the container the particles live in (m), walls and headroom
    /// excluded (in 3-D the breadth is [`SceneKind::breadth`]).
    fn container_size(&self) -> [f64; 2];
    /// The extent along `z` in 3-D (m): `breadth`, by default the fluid's width.
    fn breadth(&self) -> f64 {
        self.sizing().breadth.unwrap_or(self.fit_width())
    }
    /// Why the kind has no 3-D form; `None` when it has one.
    fn no_3d_form(&self) -> Option<&'static str> {
        None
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
    /// Checks that the scene can take `physics`; the message names the key.
    fn check_physics(&self, _physics: &Physics) -> Result<(), String> {
        Ok(())
    }
    /// The speed (m/s) the default sound speed is `physics.sound_speed_factor` times: the
    /// free-fall speed `sqrt(2 g H)` over the fluid height, unless the scene knows its flow's.
    fn sound_reference(&self, g: f64) -> f64 {
        (2.0 * g * self.fluid_height()).sqrt()
    }
    /// The scales of the scene's flow (length, expected speed, depth, the smallest length it
    /// asks about), for the regime check: by default a flow falling under gravity over the
    /// fluid height, whose smallest length is the fluid's width or height.
    fn scales(&self, physics: &Physics) -> Scales {
        let (w, h) = (self.fit_width(), self.fluid_height());
        Scales::free_fall(
            physics,
            self.length(),
            h,
            (w.min(h), "the fluid's width or depth"),
        )
    }
    /// The scene-specific diagnostics at spacing `dx`.
    fn probe(&self, dx: f64) -> Probe;
    /// The growth rate (1/s) that linear theory gives the scene's instability under
    /// `physics`, where it has one.
    fn reference_growth_rate(&self, _physics: &crate::physics::Physics) -> Option<f64> {
        None
    }
    /// Builds the particles in `D` dimensions (2, or 3 where the kind has a 3-D form: `y` is
    /// up in both, `z` runs across the breadth). `ctx.walls` must already reflect the
    /// method's support radius.
    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D>
    where
        Self: Sized;
}

impl Scene {
    /// The dimension of the scene (`scene.dim`, 2 or 3).
    pub fn dim(&self) -> usize {
        self.kind().sizing().dim
    }

    /// The volume (m^3; area in 2-D, m^2) of the initial fluid.
    pub fn fluid_volume(&self) -> f64 {
        let k = self.kind();
        match self.dim() {
            3 => k.fluid_area() * k.breadth(),
            _ => k.fluid_area(),
        }
    }

    /// Particle spacing (m): `spacing` if set, else `sqrt(area / n_particles)` (in 3-D
    /// `cbrt(volume / n_particles)`) rounded so that a whole number of lattice columns fills
    /// the fluid's width.
    pub fn spacing(&self) -> f64 {
        let k = self.kind();
        let s = k.sizing();
        s.spacing.unwrap_or_else(|| {
            let n = s.n_particles.unwrap_or(k.default_count()) as f64;
            let raw = match s.dim {
                3 => (self.fluid_volume() / n).cbrt(),
                _ => (k.fluid_area() / n).sqrt(),
            };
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
        match (s.dim, self.kind().no_3d_form()) {
            (2, _) => {
                if let Some(b) = s.breadth {
                    return Err(format!(
                        "scene.breadth ({b}) is the extent along z of a 3-D scene: set \
                         scene.dim = 3 or remove it"
                    ));
                }
            }
            (3, Some(why)) => {
                return Err(format!(
                    "scene.dim = 3: scene.kind = \"{}\" has no 3-D form ({why})",
                    self.tag()
                ))
            }
            (3, None) => positive(&[("breadth", self.kind().breadth())])?,
            (d, _) => return Err(format!("scene.dim must be 2 or 3, got {d}")),
        }
        self.kind().validate()
    }

    /// The container the particles live in (m), walls and headroom excluded: width and
    /// height, and in 3-D the breadth; what sizes the wall layers and the neighbour grid
    /// before the scene is built.
    pub fn container_size(&self) -> Vec<f64> {
        let k = self.kind();
        let mut size = k.container_size().to_vec();
        if self.dim() == 3 {
            size.push(k.breadth());
        }
        size
    }

    /// Checks that the scene is large enough for a kernel of support radius `support` (m).
    pub fn check_support(&self, support: f64) -> Result<(), String> {
        self.kind().check_support(support)
    }

    /// Checks that `method` can model the scene.
    pub fn check_method(&self, method: &Method) -> Result<(), String> {
        self.kind().check_method(method)
    }

    /// Checks that the scene can take `physics`.
    pub fn check_physics(&self, physics: &Physics) -> Result<(), String> {
        self.kind().check_physics(physics)
    }

    /// The scales of the scene's flow, for the regime check.
    pub fn scales(&self, physics: &Physics) -> Scales {
        self.kind().scales(physics)
    }

    /// Builds the particles in `D = scene.dim` dimensions. `ctx.walls` must already reflect
    /// the method's support radius.
    pub fn build<const D: usize>(&self, ctx: &Context) -> Built<D> {
        assert_eq!(D, self.dim(), "a scene is built in its own dimension");
        let k = self.kind();
        let s = k.sizing();
        // A random distribution sized by spacing draws as many particles as a lattice holds.
        let n_random = match (s.n_particles, s.spacing) {
            (Some(n), _) => n,
            (None, Some(dx)) => {
                let cell = assembly::cell_volume::<D>(dx);
                (self.fluid_volume() / cell).round().max(1.0) as usize
            }
            (None, None) => k.default_count(),
        };
        let fill = Fill {
            dx: self.spacing(),
            distribution: s.distribution,
            n_random,
        };
        self.build_kind::<D>(ctx, &fill)
    }
}

/// The factor `cos(angle modes_z z / breadth)` by which a 3-D interface perturbation varies
/// along `z`; 1 in 2-D and when `modes_z` is 0 (the 2-D perturbation extruded).
pub fn across_factor<const D: usize>(
    modes_z: u32,
    angle: f64,
    breadth: f64,
) -> impl Fn(crate::sim::vector::Vector<D>) -> f64 + Copy {
    let k = across_wavenumber(modes_z, angle, breadth);
    move |x| {
        if D == 3 && modes_z > 0 {
            (k * x[2]).cos()
        } else {
            1.0
        }
    }
}

/// The wavenumber `k_z = angle modes_z / breadth` of [`across_factor`] (0 when the
/// perturbation is the same at every `z`; the diagnostics ignore it in 2-D).
pub fn across_wavenumber(modes_z: u32, angle: f64, breadth: f64) -> f64 {
    angle * modes_z as f64 / breadth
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
        /// Domain breadth along `z` in 3-D (m).
        breadth: f64,
        /// Height of the lid or top wall (m).
        top: f64,
        /// Wavenumbers `[k_x, k_z]` (1/m) of the seeded interface mode
        /// `cos(k_x x) cos(k_z z)`, `x` from the left wall and `z` from the front; `k_z = 0`
        /// where the mode does not vary across the breadth (always in 2-D).
        mode: [f64; 2],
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
        /// Domain breadth along `z` in 3-D (m).
        breadth: f64,
        /// Top of the box, where sedimentation stops (m).
        top: f64,
    },
    /// Hydrostatic tank of depth `depth` (m): pressure against `ρ0 g (H - y)`.
    Hydrostatic {
        /// Water depth (m).
        depth: f64,
    },
    /// Taylor-Green vortex of period `length` (m) and amplitude `velocity` (m/s): the velocity
    /// against the decaying analytical field.
    TaylorGreen {
        /// Side of the periodic square (m).
        length: f64,
        /// Velocity amplitude at `t = 0` (m/s).
        velocity: f64,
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
