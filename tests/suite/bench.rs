//! `sphlab bench --quick`: the CSV contract (machine line, columns, one row per case) without
//! asserting any timing.

use crate::harness::{col, expect_exit, scratch};
use std::path::Path;

/// The machine line, header and rows of a bench CSV.
fn read_bench(path: &Path) -> (String, Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("bench.csv is written");
    let mut lines = text.lines();
    let machine = lines.next().expect("a machine line").to_string();
    let mut rows = lines.map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    let header = rows.next().expect("a header");
    (machine, header, rows.collect())
}

#[test]
fn quick_bench_writes_every_case_with_the_machine_named() {
    let dir = scratch("bench-quick");
    let out = dir.join("bench.csv");
    let stdout_and_err = expect_exit(
        &dir,
        &["bench", "--quick", "--out", out.to_str().unwrap()],
        0,
    );
    let (machine, header, rows) = read_bench(&out);
    assert!(
        machine.starts_with("# sphlab bench: ") && machine.contains("cores"),
        "{machine}"
    );
    assert_eq!(header, sphlab::output::csv::header(sphlab::bench::COLUMNS));
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let get = |r: &Vec<String>, c: &str| r[col(&header, c)].clone();
    let count = |case: &str, method: &str| {
        rows.iter()
            .filter(|r| get(r, "case") == case && get(r, "method") == method)
            .count()
    };
    // Two sizes x two thread counts for each method.
    assert_eq!(count("scaling", "wcsph"), 4, "{stdout_and_err}");
    assert_eq!(count("scaling", "report"), 4);
    assert_eq!(count("search", "all_pairs"), 1);
    assert_eq!(count("search", "cell_grid"), 1);
    assert_eq!(count("recording", "wcsph"), 4);
    assert_eq!(count("standard", "wcsph"), 1);
    assert_eq!(count("standard", "dfsph"), 1);
    assert_eq!(count("stokes", "stokes"), 2);
    for r in &rows {
        let scene = if get(r, "case") == "stokes" {
            "van_keken"
        } else {
            "dam_break"
        };
        assert_eq!(get(r, "scene"), scene);
        let rate: f64 = get(r, "particle_steps_per_s").parse().expect("a rate");
        assert!(rate > 0.0, "{r:?}");
        assert!(get(r, "steps").parse::<u64>().expect("steps") >= 1);
    }
    let recording: Vec<String> = rows
        .iter()
        .filter(|r| get(r, "case") == "recording")
        .map(|r| get(r, "recording"))
        .collect();
    assert_eq!(recording, ["false", "true", "false", "true"]);
    let standard = rows
        .iter()
        .find(|r| get(r, "case") == "standard")
        .expect("the standard case");
    let sim_per_hour: f64 = get(standard, "sim_seconds_per_hour").parse().unwrap();
    assert!(sim_per_hour > 0.0);
    let front: f64 = get(standard, "front_rms_error")
        .parse()
        .expect("the standard case measures its front");
    assert!(front > 0.0 && front < 0.5, "front error {front}");
    // The creeping-flow rows: cost against N (more unknowns at the finer resolution), and
    // the first solve near linear theory (measured: +8.3 % at 20 per height, +2.2 % at 30).
    let stokes: Vec<&Vec<String>> = rows.iter().filter(|r| get(r, "case") == "stokes").collect();
    let unknowns: Vec<f64> = stokes
        .iter()
        .map(|r| get(r, "solver_unknowns").parse().unwrap())
        .collect();
    assert!(unknowns[1] > unknowns[0], "{unknowns:?}");
    for r in &stokes {
        let seconds: f64 = get(r, "solver_seconds_per_step").parse().unwrap();
        let iterations: f64 = get(r, "solver_iterations_per_step").parse().unwrap();
        let nonzeros: f64 = get(r, "solver_nonzeros").parse().unwrap();
        let error: f64 = get(r, "vrms0_error").parse().unwrap();
        assert!(
            seconds > 0.0 && iterations >= 1.0 && nonzeros > 0.0,
            "{r:?}"
        );
        assert!(error.abs() < 0.15, "{r:?}");
    }
    for r in rows.iter().filter(|r| get(r, "case") != "stokes") {
        assert_eq!(get(r, "solver_unknowns"), "", "{r:?}");
    }
    // 3-D rows beside the 2-D ones, with the cost of a neighbour pair and the memory per
    // particle (no bounds: timings and memory depend on the machine).
    assert_eq!(count("scaling_3d", "wcsph"), 4);
    for r in &rows {
        let dim = if get(r, "case") == "scaling_3d" {
            "3"
        } else {
            "2"
        };
        assert_eq!(get(r, "dim"), dim, "{r:?}");
        if get(r, "case").starts_with("scaling") {
            let pair: f64 = get(r, "ns_per_pair").parse().expect("a cost per pair");
            let neighbours: f64 = get(r, "mean_neighbours").parse().unwrap();
            assert!(pair > 0.0 && neighbours > 0.0, "{r:?}");
            let bytes: f64 = get(r, "bytes_per_particle").parse().expect("bytes");
            assert!(bytes >= 0.0, "{r:?}");
        }
        // The timed steps in laps: the best lap at least the median and the whole rate (the
        // laps' step-weighted harmonic mean).
        let timed = ["scaling", "scaling_3d", "recording"].contains(&get(r, "case").as_str());
        if timed {
            let laps: u64 = get(r, "laps").parse().expect("laps");
            let median: f64 = get(r, "lap_rate_median").parse().expect("a median lap");
            let best: f64 = get(r, "lap_rate_best").parse().expect("a best lap");
            let rate: f64 = get(r, "particle_steps_per_s").parse().unwrap();
            // A blow-up (the report's method at 1e4 and more) ends the laps early.
            assert!((1..=sphlab::bench::LAPS).contains(&laps), "{r:?}");
            if get(r, "method") == "wcsph" {
                assert_eq!(laps, sphlab::bench::LAPS, "{r:?}");
            }
            assert!(median > 0.0 && best >= median && best >= rate, "{r:?}");
        } else {
            assert_eq!(get(r, "laps"), "", "{r:?}");
            assert_eq!(get(r, "lap_rate_best"), "", "{r:?}");
        }
    }
    let neighbours = |case: &str| -> f64 {
        let of: Vec<f64> = rows
            .iter()
            .filter(|r| get(r, "case") == case && get(r, "method") == "wcsph")
            .map(|r| get(r, "mean_neighbours").parse().unwrap())
            .collect();
        of.iter().sum::<f64>() / of.len() as f64
    };
    // A 3-D support at h = 1.3 dx holds about 3.5 times the neighbours of a 2-D one.
    assert!(
        neighbours("scaling_3d") > 2.5 * neighbours("scaling"),
        "{} against {}",
        neighbours("scaling_3d"),
        neighbours("scaling")
    );
}

#[test]
fn bench_case_runs_only_the_named_cases_and_refuses_unknown_ones() {
    let dir = scratch("bench-case");
    let out = dir.join("bench.csv");
    let log = expect_exit(
        &dir,
        &[
            "bench",
            "--quick",
            "--case",
            "search",
            "--case",
            "standard",
            "--out",
            out.to_str().unwrap(),
        ],
        0,
    );
    let (_, header, rows) = read_bench(&out);
    let cases: Vec<&String> = rows.iter().map(|r| &r[col(&header, "case")]).collect();
    assert_eq!(
        cases,
        ["search", "search", "standard", "standard", "standard"],
        "{log}"
    );
    let methods: Vec<&String> = rows.iter().map(|r| &r[col(&header, "method")]).collect();
    assert_eq!(
        &methods[2..],
        ["wcsph", "dfsph", "dfsph_peer_tolerance"],
        "{log}"
    );
    let refused = expect_exit(&dir, &["bench", "--case", "scalling"], 2);
    assert!(
        refused.contains("scalling") && refused.contains("stokes"),
        "{refused}"
    );
}
