//! Kernel properties, for every kernel of [`KernelKind::ALL`] in 2-D and in 3-D:
//! normalisation and vanishing gradient sum on a lattice much finer than the support (with a
//! random lattice origin, so no symmetry of the lattice hides an error), positivity inside the
//! support, compact support of `W` and `dW/dr`, `dW/dr` against a central difference of `W`,
//! and `W` from `r^2` against `W(r)`.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use sphlab::sim::kernel::{Kernel, KernelKind};
use sphlab::with_kernel;

/// True for the kernels with a cusp at the origin (`dW/dr != 0` at `r = 0`): linear, both
/// Clavet kernels and spiky. Their lattice sums converge more slowly than those of the smooth
/// kernels, so they get a finer lattice and looser tolerances.
fn cusped(kind: KernelKind) -> bool {
    matches!(
        kind,
        KernelKind::Linear
            | KernelKind::Clavet2005Quadratic
            | KernelKind::Clavet2005Cubic
            | KernelKind::Spiky
    )
}

/// Support over lattice spacing in `D` dimensions.
fn ratio(kind: KernelKind, d: usize) -> f64 {
    match (cusped(kind), d) {
        (false, 2) => 8.0,
        (false, _) => 5.0,
        (true, 2) => 16.0,
        (true, _) => 10.0,
    }
}

/// Tolerance of `Σ W dV = 1`. The smooth kernels (poly6, cubic spline, Wendland) converge
/// fast on a lattice: over 30 random origins the errors stayed below 1e-4 at support/dx = 8
/// (2-D) and 5 (3-D). The cusped ones stayed below 5e-4 at 16 and 10.
fn sum_tolerance(kind: KernelKind) -> f64 {
    if cusped(kind) {
        1e-3
    } else {
        2e-4
    }
}

/// Tolerance of `|Σ ∇W dV| / Σ |∇W| dV`: a lattice point near the origin contributes an
/// unbalanced gradient of a cusped kernel (observed up to 7e-3), while the smooth kernels stay
/// below 4e-4.
fn gradient_tolerance(kind: KernelKind) -> f64 {
    if cusped(kind) {
        1.5e-2
    } else {
        2e-3
    }
}

/// `Σ W dV` and (`|Σ ∇W dV|`, `Σ |∇W| dV`) over the lattice `origin + dx n`.
fn lattice_sums<const D: usize, K: Kernel<D>>(k: &K, dx: f64, origin: [f64; D]) -> (f64, f64, f64) {
    let support = k.support();
    let m = (support / dx).ceil() as i64 + 1;
    let side = (2 * m + 1) as usize;
    let dv = dx.powi(D as i32);
    let (mut sum_w, mut sum_abs) = (0.0, 0.0);
    let mut sum_grad = [0.0; D];
    for flat in 0..side.pow(D as u32) {
        let mut t = flat;
        let mut x = [0.0; D];
        for (c, o) in x.iter_mut().zip(origin) {
            *c = o + dx * ((t % side) as i64 - m) as f64;
            t /= side;
        }
        let r = x.iter().map(|c| c * c).sum::<f64>().sqrt();
        sum_w += k.w(r) * dv;
        if r > 0.0 {
            let dw = k.dw(r);
            sum_abs += dw.abs() * dv;
            for (g, c) in sum_grad.iter_mut().zip(x) {
                *g += dw * c / r * dv;
            }
        }
    }
    let grad = sum_grad.iter().map(|g| g * g).sum::<f64>().sqrt();
    (sum_w, grad, sum_abs)
}

fn check_lattice<const D: usize, K: Kernel<D>>(kind: KernelKind, k: K, seed: u64) {
    let dx = k.support() / ratio(kind, D);
    let mut rng = Pcg64::seed_from_u64(seed);
    for trial in 0..5 {
        let origin: [f64; D] = std::array::from_fn(|_| rng.random_range(0.0..dx));
        let (sum_w, grad, abs) = lattice_sums::<D, K>(&k, dx, origin);
        let err = (sum_w - 1.0).abs();
        eprintln!(
            "STAT {kind:?} {D} {} {err:.3e} {:.3e}",
            k.support(),
            grad / abs
        );
        assert!(
            err < sum_tolerance(kind),
            "{kind:?} in {D}-D (trial {trial}, origin {origin:?}): Σ W dV = {sum_w}, \
             error {err:.2e} over {:.0e}",
            sum_tolerance(kind)
        );
        assert!(
            abs > 0.0,
            "{kind:?} in {D}-D: the gradient vanishes everywhere"
        );
        let rel = grad / abs;
        assert!(
            rel < gradient_tolerance(kind),
            "{kind:?} in {D}-D (trial {trial}, origin {origin:?}): |Σ ∇W dV| / Σ |∇W| dV = \
             {rel:.2e} over {:.0e}",
            gradient_tolerance(kind)
        );
    }
}

fn check_pointwise<const D: usize, K: Kernel<D>>(kind: KernelKind, k: K) {
    let s = k.support();
    let n = 2000;
    // Positive inside the support (strictly: every kernel here is positive on [0, s)).
    for i in 0..n {
        let r = s * i as f64 / n as f64;
        let w = k.w(r);
        assert!(
            w > 0.0,
            "{kind:?} in {D}-D: W({r}) = {w} inside the support {s}"
        );
        // The value from r^2 (poly6 without the square root) is W(r) to rounding.
        let w2 = k.w_of_r2(r * r);
        assert!(
            (w2 - w).abs() <= 1e-12 * k.w(0.0),
            "{kind:?} in {D}-D: W from r^2 = {w2}, W({r}) = {w}"
        );
        assert!(
            k.dw(r) <= 0.0,
            "{kind:?} in {D}-D: dW/dr({r}) = {} > 0: the kernel must not increase",
            k.dw(r)
        );
    }
    // Zero at and beyond the support.
    for f in [1.0, 1.0 + 1e-12, 1.0001, 1.5, 2.0, 10.0] {
        let r = s * f;
        assert_eq!(
            k.w(r),
            0.0,
            "{kind:?} in {D}-D: W({r}) != 0 with support {s}"
        );
        assert_eq!(
            k.dw(r),
            0.0,
            "{kind:?} in {D}-D: dW/dr({r}) != 0 with support {s}"
        );
    }
    // dW/dr against a central difference of W, away from the origin and the support (the
    // linear kernel's cusp and kink lie there).
    let e = 1e-6 * s;
    let scale = (0..=n)
        .map(|i| k.dw(s * i as f64 / n as f64).abs())
        .fold(0.0, f64::max);
    for i in 1..n {
        let r = s * i as f64 / n as f64;
        if r < 2.0 * e || r > s - 2.0 * e {
            continue;
        }
        let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
        let dw = k.dw(r);
        assert!(
            (fd - dw).abs() <= 1e-6 * scale,
            "{kind:?} in {D}-D: at r = {r}: dW/dr = {dw}, central difference {fd} \
             (scale {scale})"
        );
    }
}

/// Smoothing length giving a unit support.
fn unit_support_h(kind: KernelKind) -> f64 {
    1.0 / kind.support_factor()
}

#[test]
fn kernels_integrate_to_one_and_gradients_cancel_in_2d() {
    for (seed, kind) in KernelKind::ALL.into_iter().enumerate() {
        let h = unit_support_h(kind);
        with_kernel!(kind, 2, h, |k| check_lattice::<2, _>(kind, k, seed as u64));
    }
}

#[test]
fn kernels_integrate_to_one_and_gradients_cancel_in_3d() {
    for (seed, kind) in KernelKind::ALL.into_iter().enumerate() {
        let h = unit_support_h(kind);
        with_kernel!(kind, 3, h, |k| check_lattice::<3, _>(
            kind,
            k,
            100 + seed as u64
        ));
    }
}

#[test]
fn kernel_normalisation_holds_at_any_smoothing_length() {
    // The constants scale as h^-D: check at a small and a large h, not only at support 1.
    for kind in KernelKind::ALL {
        for h in [0.013, 3.7] {
            with_kernel!(kind, 2, h, |k| check_lattice::<2, _>(kind, k, 7));
            with_kernel!(kind, 3, h, |k| check_lattice::<3, _>(kind, k, 8));
        }
    }
}

#[test]
fn kernels_are_positive_compact_and_dw_is_the_derivative() {
    for kind in KernelKind::ALL {
        for h in [0.05, 1.0] {
            with_kernel!(kind, 2, h, |k| check_pointwise::<2, _>(kind, k));
            with_kernel!(kind, 3, h, |k| check_pointwise::<3, _>(kind, k));
        }
    }
}

#[test]
fn support_matches_the_kernel_kind() {
    for kind in KernelKind::ALL {
        let h = 0.1;
        let s2 = with_kernel!(kind, 2, h, |k| Kernel::<2>::support(&k));
        let s3 = with_kernel!(kind, 3, h, |k| Kernel::<3>::support(&k));
        let want = kind.support_factor() * h;
        assert!(
            (s2 - want).abs() < 1e-15,
            "{kind:?}: 2-D support {s2}, want {want}"
        );
        assert!(
            (s3 - want).abs() < 1e-15,
            "{kind:?}: 3-D support {s3}, want {want}"
        );
    }
}
