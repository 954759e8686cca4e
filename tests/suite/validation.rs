//! `sphlab validate`: the metrics' building blocks against exact answers, and the quick
//! validation end to end, with bounds that catch regressions (WCSPH at the quick cases' finest
//! resolution) and errors that fall from the coarsest to the finest resolution.

use crate::charts_common::require_python;
use crate::harness::{col, expect_exit, read_csv, scratch, write};
use sphlab::sim::eos::EquationOfState;
use sphlab::sim::method::Eos;
use sphlab::validation::{fit_cosh_growth, fit_initial_growth, interpolate, main_peak, reference};
use std::path::Path;

#[test]
fn internal_energy_is_the_integral_of_p_over_rho_squared() {
    let rho0 = 1000.0;
    for eos in [
        Eos::Linear { k: None },
        Eos::Tait {
            gamma: 1.0,
            k: None,
        },
        Eos::Tait {
            gamma: 3.0,
            k: None,
        },
        Eos::Tait {
            gamma: 7.0,
            k: None,
        },
    ] {
        let e = EquationOfState::new(&eos, 40.0);
        assert_eq!(e.internal_energy(rho0, rho0), 0.0, "{eos:?}: e(ρ0) = 0");
        for rho in [950.0, 990.0, 1003.0, 1050.0] {
            // de/dρ = p/ρ² by central differences.
            let d = 1e-3;
            let slope =
                (e.internal_energy(rho + d, rho0) - e.internal_energy(rho - d, rho0)) / (2.0 * d);
            let expected = e.pressure(rho, rho0) / (rho * rho);
            assert!(
                (slope - expected).abs() < 1e-6 * expected.abs().max(1e-3),
                "{eos:?} at ρ = {rho}: de/dρ = {slope}, p/ρ² = {expected}"
            );
            assert!(
                e.internal_energy(rho, rho0) > 0.0,
                "{eos:?}: e > 0 off rest"
            );
        }
    }
}

#[test]
fn reference_data_parse_with_their_sources() {
    for (text, x, y, n) in [
        (reference::MARTIN_MOYCE_FRONT, "T", "Z", 15),
        (reference::MARTIN_MOYCE_RESIDUAL, "tau", "H", 17),
        (reference::KOSHIZUKA_OKA_FRONT, "T", "Z", 9),
        (reference::HE_1999, "t_star", "y_bubble", 10),
        (reference::HE_1999, "t_star", "y_spike", 10),
        (reference::VAN_KEKEN_1A_CURVE, "t", "vrms", 321),
        (reference::VAN_KEKEN_1A_CURVE, "t", "amplitude", 321),
    ] {
        assert!(text.starts_with("# "), "the source line comes first");
        let points = reference::points(text, x, y);
        assert_eq!(points.len(), n, "{x}, {y}");
        assert!(points.windows(2).all(|w| w[0].0 < w[1].0), "sorted by {x}");
    }
}

#[test]
fn interpolation_and_cosh_growth_fit_are_exact_on_exact_data() {
    let curve = [(0.0, 1.0), (1.0, 3.0), (2.0, 4.0)];
    assert_eq!(interpolate(&curve, 0.5), Some(2.0));
    assert_eq!(interpolate(&curve, 2.0), Some(4.0));
    assert_eq!(interpolate(&curve, 0.0), Some(1.0));
    assert_eq!(interpolate(&curve, 2.5), None);
    assert_eq!(interpolate(&curve, -0.5), None);
    let sigma = 10.18;
    let flat: Vec<(f64, f64)> = (0..40).map(|i| (0.01 * i as f64, 0.025)).collect();
    assert_eq!(fit_cosh_growth(&flat), None, "no growth phase, no rate");
    let a: Vec<(f64, f64)> = (0..60)
        .map(|i| {
            let t = 0.005 * i as f64;
            (0.1 + t, 0.025 * (sigma * t).cosh())
        })
        .collect();
    let fit = fit_cosh_growth(&a).expect("enough points");
    assert!(
        (fit - sigma).abs() < 1e-6,
        "fitted σ = {fit}, exact {sigma}"
    );
}

#[test]
fn vrms_peak_and_initial_growth_are_exact_on_exact_data() {
    // A parabola sampled off its vertex (t = 10.3, y = 2): the parabola through the three
    // samples around the maximum is the curve itself.
    let curve: Vec<(f64, f64)> = (0..30)
        .map(|i| {
            let t = i as f64;
            (t, 2.0 - 0.01 * (t - 10.3).powi(2))
        })
        .collect();
    let (t, y) = main_peak(&curve).expect("the curve falls below 90 % of its maximum");
    assert!(
        (t - 10.3).abs() < 1e-9 && (y - 2.0).abs() < 1e-12,
        "({t}, {y})"
    );
    let rising: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, i as f64)).collect();
    assert_eq!(main_peak(&rising), None, "no peak before the curve falls");
    // An early bump that falls by more than 10 % is a transient, not the peak.
    let mut bumped = vec![(0.0, 1.5), (1.0, 1.6), (2.0, 1.0)];
    bumped.extend(curve.iter().map(|&(t, y)| (t + 3.0, y)));
    let (t, _) = main_peak(&bumped).expect("a peak");
    assert!((t - 13.3).abs() < 1e-9, "{t}");
    // The initial growth rate: exact on an exponential, and on a growth that accelerates
    // (ln y quadratic in t), whose straight-line slope would be too steep.
    let sigma = 0.01094;
    let growth: Vec<(f64, f64)> = (0..50)
        .map(|i| (5.0 * i as f64, 3e-4 * (sigma * 5.0 * i as f64).exp()))
        .collect();
    let fit = fit_initial_growth(&growth, 100.0).expect("21 points");
    assert!((fit - sigma).abs() < 1e-12, "{fit}");
    let accelerating: Vec<(f64, f64)> = (0..21)
        .map(|i| {
            let t = 2.0 + 2.5 * i as f64;
            let s = t - 2.0;
            (t, (-8.0 + sigma * s + 2e-5 * s * s).exp())
        })
        .collect();
    let fit = fit_initial_growth(&accelerating, 100.0).expect("21 points");
    assert!((fit - sigma).abs() < 1e-10, "{fit}");
    assert_eq!(
        fit_initial_growth(&growth, 10.0),
        None,
        "three points are too few"
    );
}

#[test]
fn the_van_keken_reference_solution_meets_the_benchmark() {
    // The curve of analysis/van_keken_reference.py, compiled in: its first peak lies within
    // 0.1 % of the benchmark's (HS 81x81) and its time within 0.3 %, and the initial growth
    // rate measured on it as sphlab validate measures a run's lies within 0.5 % of linear
    // theory (a straight line through ln vrms over the same span gives +4.1 %).
    let curve = reference::points(reference::VAN_KEKEN_1A_CURVE, "t", "vrms");
    let r = reference::VAN_KEKEN_1A;
    let (t, v) = main_peak(&curve).expect("the curve peaks and falls");
    assert!((v / r.vrms_peak - 1.0).abs() < 1e-3, "peak {v}");
    assert!((t / r.t_peak - 1.0).abs() < 3e-3, "at {t}");
    let growth = fit_initial_growth(&curve, 0.25 * t).expect("the early curve");
    assert!(
        (growth / r.growth_rate - 1.0).abs() < 5e-3,
        "growth {growth}"
    );
    // vrms at t = 0 is linear theory's (analysis/van_keken_linear.py).
    assert!((curve[0].1 / 1.853e-4 - 1.0).abs() < 1e-3, "{:?}", curve[0]);
}

#[test]
fn the_two_layer_linear_theory_gives_the_growth_rates_of_van_keken_1b_and_1c() {
    // analysis/van_keken_linear.py with the buoyant layer 1, 0.1 and 0.01 times as viscous
    // as the upper one: the growth rates sphlab validate measures 1a, 1b and 1c against.
    require_python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis/van_keken_linear.py");
    for (ratio, lower) in [(1.0, "1"), (10.0, "0.1"), (100.0, "0.01")] {
        let out = std::process::Command::new("python3")
            .arg(&script)
            .args(["0.9142", "1", "0.2", "0.02", lower])
            .output()
            .expect("run analysis/van_keken_linear.py");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{text}");
        let growth: f64 = text
            .lines()
            .find_map(|l| l.strip_prefix("growth_rate,"))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("{text}"));
        let expected = reference::van_keken_linear_growth(ratio).expect("a tabulated ratio");
        assert!((growth / expected - 1.0).abs() < 1e-7, "{ratio}: {growth}");
    }
}

/// The rows of validation.csv as (case, method, resolution, column value) lookups.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn value(&self, row: &[String], column: &str) -> Option<f64> {
        row[col(&self.header, column)].parse().ok()
    }

    /// `(resolution, value of column)` of the completed runs of a case and method, sorted by
    /// resolution.
    fn series(&self, case: &str, method: &str, column: &str) -> Vec<(f64, f64)> {
        let mut s: Vec<(f64, f64)> = self
            .rows
            .iter()
            .filter(|r| {
                r[col(&self.header, "case")] == case && r[col(&self.header, "method")] == method
            })
            .filter_map(|r| Some((self.value(r, "resolution")?, self.value(r, column)?)))
            .collect();
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        s
    }
}

/// Asserts the finest value is below `bound` and below the coarsest.
fn assert_bound_and_falls(t: &Table, case: &str, method: &str, column: &str, bound: f64) {
    let s = t.series(case, method, column);
    assert!(
        s.len() >= 3,
        "{case}/{method}: three resolutions, got {s:?}"
    );
    let (coarse, fine) = (s[0].1, s[s.len() - 1].1);
    assert!(
        fine < bound,
        "{case}/{method}: {column} {:.2} % at the finest quick resolution (bound {:.0} %): {s:?}",
        100.0 * fine,
        100.0 * bound
    );
    assert!(
        fine < coarse,
        "{case}/{method}: {column} does not fall from the coarsest to the finest: {s:?}"
    );
}

#[test]
fn quick_validation_meets_its_bounds_and_converges() {
    let dir = scratch("validate-quick");
    let definitions = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/validation");
    let out = dir.join("out");
    let stderr = expect_exit(
        &dir,
        &[
            "validate",
            "--quick",
            "--definitions",
            definitions.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        0,
    );
    let (header, rows) = read_csv(&out.join("validation.csv"));
    assert_eq!(header, sphlab::validation::columns());
    let t = Table { header, rows };
    for case in [
        "hydrostatic",
        "dam_break",
        "rayleigh_taylor",
        "conservation",
        "van_keken",
        "taylor_green",
    ] {
        assert!(
            t.rows.iter().any(|r| r[0] == case),
            "no rows for {case}: {stderr}"
        );
    }
    assert!(t.rows.iter().all(|r| r[col(&t.header, "quick")] == "true"));
    // The WCSPH variants complete at every quick resolution (so the bounds below check runs).
    for (case, method) in [
        ("hydrostatic", "wcsph"),
        ("hydrostatic", "wcsph_f32"),
        ("dam_break", "wcsph"),
        ("dam_break", "wcsph_f32"),
        ("rayleigh_taylor", "wcsph"),
        ("conservation", "wcsph"),
        ("conservation", "wcsph_inviscid"),
    ] {
        let statuses: Vec<&str> = t
            .rows
            .iter()
            .filter(|r| r[0] == case && r[1] == method)
            .map(|r| r[col(&t.header, "status")].as_str())
            .collect();
        assert_eq!(statuses, ["completed"; 3], "{case}/{method}: {stderr}");
    }
    // Regression bounds, WCSPH at the finest quick resolution.
    // Rayleigh-Taylor: errors of the bubble and spike displacements, large at these coarse
    // resolutions (45 % at W/dx = 31 when this bound was set).
    assert_bound_and_falls(&t, "rayleigh_taylor", "wcsph", "primary_error", 0.55);
    assert_bound_and_falls(&t, "conservation", "wcsph_inviscid", "primary_error", 0.01);
    assert_bound_and_falls(&t, "dam_break", "wcsph", "residual_height_rms_error", 0.05);
    let front = t.series("dam_break", "wcsph", "front_rms_error");
    assert!(
        front.iter().all(|p| p.1 < 0.15),
        "dam-break front within 15 % of Martin & Moyce: {front:?}"
    );
    let bottom = t.series("hydrostatic", "wcsph", "bottom_pressure_error");
    assert!(
        bottom.iter().all(|p| p.1 < 0.03),
        "hydrostatic bottom pressure within 3 %: {bottom:?}"
    );
    assert_bound_and_falls(&t, "hydrostatic", "wcsph", "density_error", 1e-3);
    // The same method in single precision (`precision = "f32"`) meets the same bounds. Its
    // dam-break front is the f64 one to 0.1 % (measured: the first four digits agree at each
    // quick resolution); the tank at rest is more sensitive, its density increments
    // `ρ̇ dt` being a few ulps of `ρ` in f32 (bottom pressure 1.02 / 1.49 / 1.39 % in f32
    // against 1.02 / 1.52 / 1.66 % in f64 when this was set).
    assert_bound_and_falls(
        &t,
        "dam_break",
        "wcsph_f32",
        "residual_height_rms_error",
        0.05,
    );
    assert_bound_and_falls(&t, "hydrostatic", "wcsph_f32", "density_error", 1e-3);
    let bottom32 = t.series("hydrostatic", "wcsph_f32", "bottom_pressure_error");
    assert!(
        bottom32.len() == 3 && bottom32.iter().all(|p| p.1 < 0.03),
        "hydrostatic bottom pressure within 3 % in f32: {bottom32:?}"
    );
    let (f64s, f32s) = (
        t.series("dam_break", "wcsph", "front_rms_error"),
        t.series("dam_break", "wcsph_f32", "front_rms_error"),
    );
    assert_eq!(f64s.len(), f32s.len(), "{f64s:?} {f32s:?}");
    for (a, b) in f64s.iter().zip(&f32s) {
        assert!(
            (a.1 - b.1).abs() <= 1e-3 * a.1,
            "dam-break front error in f32 {b:?} against f64 {a:?}"
        );
    }
    // Taylor-Green: WCSPH (h = 2 dx) falls from 8.2 % to 6.1 % between 16 and 20 particles
    // per period when this bound was set.
    let tg = t.series("taylor_green", "wcsph", "velocity_l2_error");
    assert!(
        tg.len() == 2 && tg[1].1 < tg[0].1 && tg[1].1 < 0.08,
        "taylor_green/wcsph: {tg:?}"
    );
    // Mass stays in the tank with WCSPH.
    for (_, m) in t.series("conservation", "wcsph", "mass_error") {
        assert_eq!(m, 0.0, "WCSPH loses no fluid through the walls");
    }
    // The comparison curves and the charts.
    for case in ["dam_break", "rayleigh_taylor"] {
        let (h, rows) = read_csv(&out.join(case).join("comparison.csv"));
        let reference = col(&h, "reference");
        assert!(
            rows.iter().any(|r| !r[reference].is_empty()),
            "{case}: reference points in comparison.csv"
        );
    }
    // van Keken et al. 1997 case 1a, the quick target: the first vrms peak, its time
    // and the initial growth rate each within 20 % at the finest quick resolution (measured
    // at 40 per height, h = 2.5 dx, shifting A = 6: -0.1 %, +1.6 %, +3.1 %), and the peak and
    // its time within the full target's 5 % (at 30 per height: -1.6 %, +4.8 %); 1b and 1c
    // complete, their growth rates within 20 % of the two-layer linear theory's at 40 per
    // height (measured: -0.4 % and +15 %).
    for variant in ["1a", "1b", "1c"] {
        let s = t.series("van_keken", variant, "vrms_peak");
        assert_eq!(s.len(), 2, "van_keken/{variant}: {s:?} {stderr}");
        let g = t.series("van_keken", variant, "growth_rate_error");
        let fine = g.last().map(|p| p.1);
        assert!(fine.is_some_and(|e| e < 0.2), "van_keken/{variant}: {g:?}");
    }
    for column in ["vrms_peak_error", "t_peak_error", "growth_rate_error"] {
        let s = t.series("van_keken", "1a", column);
        let fine = s.last().expect("two resolutions").1;
        assert!(fine.abs() < 0.2, "van_keken/1a {column}: {s:?}");
        if column != "growth_rate_error" {
            assert!(
                s.iter().all(|p| p.1.abs() < 0.05),
                "van_keken/1a {column}: {s:?}"
            );
        }
    }
    assert!(out.join("analysis/validation.md").is_file());
    assert!(out.join("analysis/convergence_dam_break.svg").is_file());
}

#[test]
fn validate_refuses_unknown_cases_and_definitions_without_a_validation_table() {
    let dir = scratch("validate-bad");
    let definitions = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/validation");
    let defs = definitions.to_str().unwrap();
    let err = expect_exit(
        &dir,
        &["validate", "--definitions", defs, "--case", "sloshing"],
        2,
    );
    assert!(
        err.contains("no case `sloshing`") && err.contains("dam_break"),
        "{err}"
    );
    let cases = dir.join("cases");
    std::fs::create_dir_all(&cases).unwrap();
    write(
        &cases,
        "plain.toml",
        "name = \"plain\"\n[scene]\nkind = \"box\"\n[sweep]\n\"scene.spacing\" = [0.1]\n",
    );
    let err = expect_exit(
        &dir,
        &["validate", "--definitions", cases.to_str().unwrap()],
        2,
    );
    assert!(
        err.contains("plain.toml") && err.contains("`validation`"),
        "{err}"
    );
    write(
        &cases,
        "plain.toml",
        "name = \"dam_break\"\n[validation]\ncase = \"dam_break\"\n\
         quick = { end_time = 0.1, spacing = [0.1] }\n[scene]\nkind = \"box\"\n\
         [sweep]\n\"scene.spacing\" = [0.1]\n",
    );
    let err = expect_exit(
        &dir,
        &["validate", "--definitions", cases.to_str().unwrap()],
        2,
    );
    assert!(
        err.contains("`scene.kind`") && err.contains("dam_break"),
        "{err}"
    );
    assert!(!dir.join("runs").exists(), "nothing ran");
}
