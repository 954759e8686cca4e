//! The pair viscosities against the continuum Laplacian, in 2-D and in 3-D, on a lattice
//! much finer than the support: a shear flow `v = U sin(k y) x̂` at the crest `sin(k y) = 1`,
//! where `ν ∇²v = -ν k² U x̂`.
//!
//! - Morris et al. (1997) is `ν ∇²v` in any dimension.
//! - Monaghan's (1992) artificial viscosity `Π = -α c0 μ / ρ̄`, `μ = h v·r/(r² + 0.01 h²)`, is
//!   the viscous term `ν ∇²v + 2ν ∇(∇·v)` with `ν = α h c0 / (2(d+2))` (Monaghan 2005,
//!   Rep. Prog. Phys. 68, 1703: `α h c/8` in 2-D, `α h c/10` in 3-D): the continuum limit of the
//!   pair sum, from `∫ x² y² (dW/dr)/r dV = -1/(d+2)`. It acts on approaching pairs only; in a
//!   shear flow the pairs at `(x, y)` and `(-x, y)` have opposite `v·r` and the same `x`-term,
//!   so exactly half of them act: `ν = α h c0 / (4(d+2))`.
//!
//! The dimension factor is what a 3-D definition needs to model the same fluid as a 2-D one
//! with this viscosity: `α_3D = α_2D · 5/4` (experiments/validation/dam_break_3d.toml).

use sphlab::sim::forces::viscosity::monaghan1992::Monaghan1992;
use sphlab::sim::forces::viscosity::morris1997::Morris1997;
use sphlab::sim::forces::viscosity::ViscousForce;
use sphlab::sim::forces::{Fields, Pair, Resolve};
use sphlab::sim::kernel::{Kernel, WendlandC2};
use sphlab::sim::particles::Kind;
use sphlab::sim::vector::Vector;

/// Lattice spacing over `h` fine enough for the pair sums' second moment (at `h = 3 dx` both
/// sums are within 2.5 % of their continuum limits; at the runs' `h = 1.3 dx` Monaghan's is
/// 20 % (2-D) and 14 % (3-D) low on a lattice).
const H: f64 = 3.0;
const WAVELENGTH: f64 = 64.0;
const ALPHA: f64 = 0.01;
const C0: f64 = 10.0;
const NU: f64 = 1.0;

/// The `x` acceleration of the particle at the crest of the shear flow from `M`, over
/// `-k² U` (U = 1): the viscosity the pair sum acts with.
fn effective_viscosity<const D: usize, M: ViscousForce<D>>(method: &M) -> f64 {
    let kernel = WendlandC2::new::<D>(H);
    let support = Kernel::<D>::support(&kernel);
    let k = 2.0 * std::f64::consts::PI / WAVELENGTH;
    let crest = WAVELENGTH / 4.0;
    let speed = |y: f64| Vector::axis(0, (k * y).sin());
    let reach = support.ceil() as i64;
    // Lattice offsets inside the support; index 0 is the particle itself.
    let mut offsets = vec![Vector::<D>::ZERO];
    let mut n = [-reach; D];
    loop {
        let x = Vector(n.map(|c| c as f64));
        if x.norm() > 0.0 && x.norm() < support {
            offsets.push(x);
        }
        let Some(axis) = (0..D).find(|&a| n[a] < reach) else {
            break;
        };
        n[axis] += 1;
        for c in n.iter_mut().take(axis) {
            *c = -reach;
        }
    }
    let count = offsets.len();
    let vel: Vec<Vector<D>> = offsets.iter().map(|x| speed(crest + x[1])).collect();
    let (ones, zeros) = (vec![1.0; count], vec![0.0; count]);
    let kind = vec![Kind::fluid(0); count];
    let fields = Fields {
        mass: &ones,
        inv_mass: &ones,
        rho: &ones,
        p: &zeros,
        kind: &kind,
        vol: &ones,
        p_rho2: &zeros,
        near: &zeros,
        vel: &vel,
    };
    let ready = method.resolve(&Resolve {
        h: H,
        support,
        c0: C0,
        rest_density: &[1.0],
        viscosity: &[NU],
    });
    let own = M::own(&ready, 0, &fields);
    let mut acc = Vector::<D>::ZERO;
    for (j, &x) in offsets.iter().enumerate().skip(1) {
        let rij = -x;
        let (r2, r) = (rij.norm2(), rij.norm());
        let grad = rij * Kernel::<D>::dw_over_r(&kernel, r);
        let pair = Pair {
            j,
            rij,
            r2,
            r,
            inv_r: 1.0 / r,
            grad,
            r_dot_grad: rij.dot(grad),
            inv_r2_eta2: 1.0 / (r2 + 0.01 * H * H),
            vij: vel[0] - vel[j],
        };
        acc += M::accel(&ready, &own, &fields, &pair);
    }
    for axis in 1..D {
        assert!(
            acc[axis].abs() < 1e-12,
            "a shear flow's crest has no {axis} acceleration"
        );
    }
    acc[0] / -(k * k)
}

fn check<const D: usize>() {
    let morris = effective_viscosity::<D, _>(&Morris1997 {});
    assert!(
        (morris / NU - 1.0).abs() < 0.03,
        "Morris (1997) in {D}-D: ν {morris:.4} against {NU}"
    );
    let monaghan = Monaghan1992 {
        alpha: ALPHA,
        beta: 0.0,
    };
    let theory = ALPHA * H * C0 / (4.0 * (D as f64 + 2.0));
    let nu = effective_viscosity::<D, _>(&monaghan);
    assert!(
        (nu / theory - 1.0).abs() < 0.03,
        "Monaghan (1992) in {D}-D: ν {nu:.5} against α h c0 / (4(d+2)) = {theory:.5}"
    );
    // The other dimension's factor is 20-25 % off: the test tells the two apart.
    let other = ALPHA * H * C0 / (4.0 * (5.0 - D as f64 + 2.0));
    assert!((nu / other - 1.0).abs() > 0.15);
}

#[test]
fn monaghans_viscosity_is_alpha_h_c0_over_2_d_plus_2_in_2d() {
    check::<2>();
}

#[test]
fn monaghans_viscosity_is_alpha_h_c0_over_2_d_plus_2_in_3d() {
    check::<3>();
}
