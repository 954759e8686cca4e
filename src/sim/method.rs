//! The SPH method of a run: which kernel, density, equation of state, pressure force,
//! viscosity, walls, integrator and time step. Every choice is a string-tagged enum so that an
//! experiment definition names methods (`eos = { tait = { gamma = 7 } }`), never numbers.
//! Each field documents its default; the defaults are the cheapest sound choice.

use super::dfsph::Dfsph;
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

/// How density is obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Density {
    /// Summation `ρ_i = Σ_j m_j W_ij` (report eq. 1.12), self term included.
    Summation {},
    /// Number-density summation of Solenthaler & Pajarola (2008): `δ_i = Σ_j W_ij`,
    /// `ρ_i = m_i δ_i`, so a light particle next to heavy ones is not given their mass. It
    /// removes the spurious tension at density-contrast interfaces.
    NumberDensity {},
    /// Continuity equation (Monaghan 1992) in the form of Colagrossi & Landrini (2003),
    /// `dρ_i/dt = ρ_i Σ_j (m_j/ρ_j) (v_i - v_j) · ∇_i W_ij`, integrated in time; the choice of
    /// weakly compressible SPH.
    Continuity {},
}

/// Density diffusion added to the continuity equation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum DensityDiffusion {
    /// δ-SPH term of Molteni & Colagrossi (2009), written as Brookshaw's Laplacian:
    /// `D_i = 2 δ h c0 Σ_j (ρ_i - ρ_j) (r_ij · ∇_i W_ij) / (r_ij^2 + 0.01 h^2) m_j/ρ_j`,
    /// summed over neighbours of the same fluid only (walls and other fluids excluded).
    MolteniColagrossi2009 {
        /// Diffusion coefficient δ; default 0.1 (DualSPHysics).
        #[serde(default = "default_delta")]
        delta: f64,
    },
}

fn default_delta() -> f64 {
    0.1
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

impl Default for Eos {
    fn default() -> Self {
        Eos::Tait {
            gamma: 7.0,
            k: None,
        }
    }
}

/// The pressure force.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Pressure {
    /// The report's standard form (eq. 1.9) divided by `ρ_i` to give an acceleration:
    /// `a_i = -(1/ρ_i) Σ_j p_j (m_j/ρ_j) ∇_i W_ij`. Not symmetric: momentum is not conserved.
    Standard {},
    /// Symmetric form `a_i = -Σ_j m_j (p_i/ρ_i^2 + p_j/ρ_j^2) ∇_i W_ij` (Monaghan 1992),
    /// which conserves linear momentum exactly.
    Monaghan1992 {},
    /// Volume form of Solenthaler & Pajarola (2008) for density contrast:
    /// `a_i = -(1/m_i) Σ_j (p_i V_i^2 + p_j V_j^2) ∇_i W_ij`, `V = m/ρ`.
    SolenthalerPajarola2008 {},
    /// The report's Clavet pressure (eq. 2.1) with near-pressure, as a force:
    /// `a_i = (1/m_i) Σ_j (p_j L_ij + p_j^near L_ij^2) r̂_ji`, with `L` the linear kernel
    /// (eq. 2.4) and `r̂_ji` the unit vector from j to i, so positive pressure repels (the sign
    /// of Clavet et al. 2005). Near-pressure `p^near_i = k_near ρ^near_i`,
    /// `ρ^near_i = m_i Σ_j W_ij^2` with the density kernel.
    Clavet2005 {
        /// Near-pressure stiffness (report units); default 0 (no near-pressure).
        #[serde(default)]
        k_near: f64,
    },
}

/// Parameters of the double-density relaxation of Clavet et al. (2005), used with
/// `integrator = "clavet2005"` (`[method.relaxation]`). Densities are Clavet's
/// dimensionless neighbour sums `ρ_i = Σ_j (1 - r/h)^2`, `ρ^near_i = Σ_j (1 - r/h)^3`; the
/// pressures `P = k (ρ - ρ0)`, `P^near = k_near ρ^near` are in m/s^2 so that the
/// displacement `D = dt^2 (P (1 - q) + P^near (1 - q)^2)` is in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relaxation {
    /// Stiffness k (m/s^2); required.
    pub k: f64,
    /// Near stiffness (m/s^2); default `10 k`.
    #[serde(default)]
    pub k_near: Option<f64>,
    /// Rest density ρ0 in Clavet's dimensionless units (`ρ_i = Σ_j (1 - r/h)^2`); default 10.
    #[serde(default = "default_clavet_rho0")]
    pub rest_density: f64,
}

fn default_clavet_rho0() -> f64 {
    10.0
}

impl Default for Pressure {
    fn default() -> Self {
        Pressure::Monaghan1992 {}
    }
}

/// Viscosity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Viscosity {
    /// Laplacian viscosity of Müller et al. (2003) (report eq. 1.13, made Galilean invariant):
    /// `a_i = (μ_i/ρ_i) Σ_j m_j (v_j - v_i)/ρ_j ∇²W_visc(r_ij)`, `∇²W_visc = 40 (H - r)/(π H^5)`
    /// in 2-D and `45 (H - r)/(π H^6)` in 3-D; `μ = ρ0 ν` from each fluid's viscosity.
    Mueller2003 {},
    /// Laminar viscosity of Morris et al. (1997):
    /// `a_i = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) (r_ij · ∇_i W_ij)/(r_ij^2 + 0.01 h^2) v_ij`,
    /// `μ = ρ0 ν` from each fluid's rest density and kinematic viscosity (a wall neighbour
    /// takes the fluid particle's μ).
    Morris1997 {},
    /// The report's Clavet viscosity (eq. 2.2) as a force: for approaching pairs
    /// (`u = v_ij · r̂_ij > 0`, `r̂_ij` from i to j) `a_i -= (1/m_i) (σ u + β u^2) L_ij r̂_ij`.
    Clavet2005 {
        /// Linear coefficient σ (report units); default 0.
        #[serde(default)]
        sigma: f64,
        /// Quadratic coefficient β (report units); default 0.
        #[serde(default)]
        beta: f64,
    },
    /// Artificial viscosity of Monaghan (1992): for approaching pairs,
    /// `Π_ij = (-α c0 μ_ij + β μ_ij^2) / ρ̄_ij`, `μ_ij = h v_ij·r_ij / (r_ij^2 + 0.01 h^2)`,
    /// `a_i -= Σ_j m_j Π_ij ∇_i W_ij`.
    Monaghan1992 {
        /// α; default 0.01 (DualSPHysics).
        #[serde(default = "default_alpha")]
        alpha: f64,
        /// β; default 0.
        #[serde(default)]
        beta: f64,
    },
}

fn default_alpha() -> f64 {
    0.01
}

/// How the cut-off of the Lennard-Jones wall force is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LjCutoff {
    /// As written in the report (eq. 1.14): the force acts for `r0 <= r <= h` and vanishes
    /// closer than `r0`, so a particle that gets within `r0` of a wall particle is no longer
    /// pushed back.
    Report,
    /// As in Liu & Liu (2003): the force acts for `r <= r0` only.
    Liu2003,
}

/// Walls made of immovable boundary particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// Repulsive Lennard-Jones-like force from each boundary particle (Liu & Liu 2003,
    /// report eq. 1.14), as an acceleration:
    /// `a_i += |D ((r0/r)^n1 - (r0/r)^n2)| r_ib / r^2`. Boundary particles take no part in
    /// density, pressure or viscosity.
    Liu2003 {
        /// n1; default 12.
        #[serde(default = "default_n1")]
        n1: i32,
        /// n2; default 4.
        #[serde(default = "default_n2")]
        n2: i32,
        /// Strength D (m^2/s^2); default `5 g H` with H the fluid height.
        #[serde(default)]
        d: Option<f64>,
        /// Cut-off distance r0 (m); default half the particle spacing.
        #[serde(default)]
        r0: Option<f64>,
        /// Where the force acts; default `report`.
        #[serde(default = "default_cutoff")]
        cutoff: LjCutoff,
    },
    /// Dynamic boundary particles (Crespo et al. 2007, as in DualSPHysics): wall particles
    /// evolve density by the continuity equation and take pressure from the equation of
    /// state (clamped at zero), pushing fluid away through the ordinary pressure force; they do
    /// not move.
    Crespo2007 {},
    /// Generalised wall boundary of Adami et al. (2012): wall pressure extrapolated from the
    /// fluid, `p_w = (Σ_f p_f W_wf + g · Σ_f ρ_f r_wf W_wf) / Σ_f W_wf`, wall density from the
    /// inverse equation of state, wall velocity zero; `p_w` is clamped at zero so walls never
    /// pull fluid.
    Adami2012 {},
}

fn default_n1() -> i32 {
    12
}
fn default_n2() -> i32 {
    4
}
fn default_cutoff() -> LjCutoff {
    LjCutoff::Report
}

impl Default for Boundary {
    fn default() -> Self {
        Boundary::Adami2012 {}
    }
}

/// Time integration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Forward Euler exactly as the report (eqs. 1.15-1.16): `v' = v + a dt`, `x' = x + v dt`
    /// with the old velocity.
    ForwardEuler,
    /// Symplectic (semi-implicit) Euler: `v' = v + a dt`, `x' = x + v' dt`.
    SymplecticEuler,
    /// Kick-drift-kick leapfrog (velocity Verlet): `v½ = v + a dt/2`, `x' = x + v½ dt`,
    /// `v' = v½ + a(x') dt/2`; density rates are kicked like velocities. One force
    /// evaluation per step. Second order for position-dependent forces, but the density rate
    /// depends on velocity and its second kick uses `v½`: with continuity density the error is
    /// first order and the fastest acoustic modes grow at a rate proportional to `dt`.
    Leapfrog,
    /// Prediction-relaxation of Clavet et al. (2005), with `q = r/R` and R the kernel's support
    /// radius: `v += g dt`; Clavet viscosity impulses (`viscosity = { clavet2005 = ... }`, other
    /// viscosities and `density`, `eos`, `pressure` are not used);
    /// `x_prev = x`, `x += v dt`; double-density relaxation displaces particles (Jacobi
    /// form, so the result does not depend on particle order or threads:
    /// `Δx_i = -dt^2/2 Σ_j ((P_i + P_j)(1 - q) + (P^near_i + P^near_j)(1 - q)^2) r̂_ij`,
    /// `r̂_ij` from i to j; wall particles count in the densities, mirror the pressures of the fluid particle
    /// they push and do not move);
    /// `v = (x - x_prev) / dt`. Needs `[method.relaxation]`.
    Clavet2005,
    /// Symplectic position Verlet with a midpoint density (drift-kick-drift; Leimkuhler et
    /// al. 1996, the DualSPHysics "symplectic" scheme with the predictor's rates lagged from
    /// the previous evaluation so it costs one evaluation per step):
    /// `x½ = x + v dt/2`, `v½ = v + a_prev dt/2`, `ρ½ = ρ + ρ̇_prev dt/2`; evaluate `a`, `ρ̇`
    /// at the midpoint; `v' = v + a dt`, `ρ' = ρ + ρ̇ dt`, `x' = x½ + v' dt/2`.
    Symplectic,
    /// Creeping flow (Stokes): no inertia; each step solves the Stokes equations for the
    /// velocity at the current positions with implicit viscosity and a stabilised pressure
    /// ([`crate::sim::stokes`], parameters in `[method.stokes]`), then moves the particles
    /// with it (by the midpoint rule, or forward Euler with `midpoint = false`). `density`, `eos`, `pressure`,
    /// `viscosity`, `boundary` and `density_diffusion` are not used: the viscosity of each
    /// fluid is `physics.viscosity` (and `viscosity_ratio` for the second) times
    /// `physics.rest_density`, walls are no-slip. The CFL step is `C h / |v|_max`, bounded by
    /// `max_dt` (required).
    Stokes,
    /// Divergence-free SPH (Bender & Koschier 2015, 2017; [`crate::sim::dfsph`], parameters
    /// in `[method.dfsph]`): incompressible, with an implicit pressure from a constant-density
    /// and a divergence-free solve each step, and a CFL step from the flow speed (no sound
    /// speed). `density`, `eos`, `pressure` and `density_diffusion` are not used; walls are
    /// the scene's wall particles with pressure mirroring (`boundary` must not be
    /// `liu2003`); `viscosity` is none or `morris1997` (explicit), or set
    /// `[method.dfsph] viscosity = "weiler2018"` (implicit).
    Dfsph,
}

/// Time-step policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeStep {
    /// A fixed step.
    Fixed {
        /// Step (s).
        dt: f64,
    },
    /// Adaptive: `dt = min(C h / (c + v_max), C_ν h^2 / ν, C_f sqrt(h / |a|_max))` with
    /// `c = max(sqrt(k), c0)` (Monaghan 1992; Morris et al. 1997), re-evaluated every step;
    /// the viscous limit applies with a physical viscosity (`mueller2003`, `morris1997`).
    /// It does not know the effective stiffness of the report's Clavet force (in report
    /// units): give that method a fixed step or `max_dt`.
    Cfl {
        /// Courant number C; default 0.2 (DualSPHysics).
        #[serde(default = "default_courant")]
        courant: f64,
        /// Viscous coefficient; default 0.125.
        #[serde(default = "default_viscous")]
        viscous: f64,
        /// Force coefficient; default 0.25.
        #[serde(default = "default_force")]
        force: f64,
        /// Upper bound on the step (s); default none.
        #[serde(default)]
        max_dt: Option<f64>,
    },
}

fn default_courant() -> f64 {
    0.2
}
fn default_viscous() -> f64 {
    0.125
}
fn default_force() -> f64 {
    0.25
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Cfl {
            courant: 0.2,
            viscous: 0.125,
            force: 0.25,
            max_dt: None,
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
    /// Density; default `continuity`.
    #[serde(default = "default_density", deserialize_with = "tag_or_table")]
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
}

fn default_kernel() -> KernelKind {
    KernelKind::WendlandC2
}
fn default_h_factor() -> f64 {
    1.3
}
fn default_density() -> Density {
    Density::Continuity {}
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
            density: default_density(),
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
        match &self.eos {
            Eos::Tait { gamma, k } => {
                if !(*gamma > 0.0) {
                    return Err(format!("method.eos.tait.gamma must be > 0, got {gamma}"));
                }
                check_positive("method.eos.tait.k", *k)?;
            }
            Eos::Linear { k } => check_positive("method.eos.linear.k", *k)?,
        }
        if self.density_diffusion.is_some() && self.density != (Density::Continuity {}) {
            return Err(
                "method.density_diffusion needs method.density = \"continuity\" (it diffuses the \
                 density rate)"
                    .into(),
            );
        }
        if let Some(DensityDiffusion::MolteniColagrossi2009 { delta }) = self.density_diffusion {
            if !(delta >= 0.0) {
                return Err(format!(
                    "method.density_diffusion.molteni_colagrossi2009.delta must be >= 0, got {delta}"
                ));
            }
        }
        match &self.boundary {
            Boundary::Crespo2007 {} if self.density != (Density::Continuity {}) => {
                return Err("method.boundary = \"crespo2007\" needs method.density = \
                            \"continuity\" (dynamic boundary particles evolve their density)"
                    .into())
            }
            Boundary::Liu2003 { d, r0, .. } => {
                check_positive("method.boundary.liu2003.d", *d)?;
                check_positive("method.boundary.liu2003.r0", *r0)?;
            }
            _ => {}
        }
        match (self.integrator, &self.relaxation) {
            (Integrator::Clavet2005, None) => {
                return Err(
                    "method.integrator = \"clavet2005\" needs [method.relaxation] \
                            with k (and optionally k_near, rest_density)"
                        .into(),
                )
            }
            (Integrator::Clavet2005, Some(r)) => {
                if !(r.k > 0.0) {
                    return Err(format!("method.relaxation.k must be > 0, got {}", r.k));
                }
                check_positive("method.relaxation.k_near", r.k_near)?;
                if !(r.rest_density > 0.0) {
                    return Err("method.relaxation.rest_density must be > 0".into());
                }
            }
            (_, Some(_)) => {
                return Err("method.relaxation is only used with method.integrator = \
                            \"clavet2005\""
                    .into())
            }
            _ => {}
        }
        match (self.integrator, &self.stokes) {
            (Integrator::Stokes, s) => {
                s.unwrap_or_default().validate()?;
                if let TimeStep::Cfl { max_dt: None, .. } = self.time_step {
                    return Err("method.integrator = \"stokes\" needs \
                                method.time_step.cfl.max_dt (the flow starts from rest-like \
                                speeds, which would allow any step) or a fixed step"
                        .into());
                }
            }
            (_, Some(_)) => {
                return Err("method.stokes is only used with method.integrator = \"stokes\"".into())
            }
            _ => {}
        }
        match (self.integrator, &self.dfsph) {
            (Integrator::Dfsph, d) => {
                let d = d.unwrap_or_default();
                d.validate()?;
                if matches!(self.boundary, Boundary::Liu2003 { .. }) {
                    return Err("method.boundary = \"liu2003\" cannot hold an incompressible \
                                fluid: method.integrator = \"dfsph\" needs wall particles \
                                (\"adami2012\", the default)"
                        .into());
                }
                match (&self.viscosity, d.viscosity) {
                    (None, _) | (Some(Viscosity::Morris1997 {}), None) => {}
                    (Some(Viscosity::Morris1997 {}), Some(_)) => {
                        return Err("method.viscosity = \"morris1997\" and \
                                    method.dfsph.viscosity are both set: give the explicit \
                                    or the implicit viscosity"
                            .into())
                    }
                    (Some(v), _) => {
                        return Err(format!(
                            "method.viscosity = \"{}\" is not a physical viscosity: \
                             method.integrator = \"dfsph\" takes none, \"morris1997\" \
                             (explicit) or method.dfsph.viscosity = \"weiler2018\" (implicit)",
                            tag_of(v)
                        ))
                    }
                }
            }
            (_, Some(_)) => {
                return Err("method.dfsph is only used with method.integrator = \"dfsph\"".into())
            }
            _ => {}
        }
        if let TimeStep::Fixed { dt } = self.time_step {
            if !(dt > 0.0) {
                return Err(format!("method.time_step.fixed.dt must be > 0, got {dt}"));
            }
        }
        if let TimeStep::Cfl {
            courant, max_dt, ..
        } = self.time_step
        {
            if !(courant > 0.0) {
                return Err(format!(
                    "method.time_step.cfl.courant must be > 0, got {courant}"
                ));
            }
            check_positive("method.time_step.cfl.max_dt", max_dt)?;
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

    /// The δ of the density diffusion, when it is on.
    pub fn diffusion_delta(&self) -> Option<f64> {
        self.density_diffusion
            .map(|DensityDiffusion::MolteniColagrossi2009 { delta }| delta)
    }
}

fn check_positive(key: &str, v: Option<f64>) -> Result<(), String> {
    match v {
        Some(x) if !(x > 0.0) => Err(format!("{key} must be > 0, got {x}")),
        _ => Ok(()),
    }
}
