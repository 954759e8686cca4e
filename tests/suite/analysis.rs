//! Tests of the analysis tool `analysis/analyse.py` (what `sphlab analyse` runs).
//!
//! Each test writes a small fake experiment folder (experiment.toml, summary.csv,
//! runs/<id>/diagnostics.csv) under the temp dir, runs the script on it with
//! `python3`, and checks the charts, the SVG structure contract of
//! analysis/README.md (one `<g id="series:<label>">` per series; points = `<use>`
//! elements for scatter series, M/L commands of the `<path d>` for line series) and
//! report.md. Python 3.11 with numpy and matplotlib is required: a missing one fails
//! the test with the install command, it never skips.

use crate::charts_common::{
    assert_chart, assert_script_error, group_text, require_python, scratch_dir, without_defs,
};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const DIAGNOSTICS_HEADER: &str = "step,time,dt,wall_time,mean_density,max_density_error,\
mean_density_error,kinetic_energy,potential_energy,momentum_x,momentum_y,max_speed,\
mean_neighbours,interface_height,interface_max,spike_height,overturn,front,column_height,\
pressure_rms_error,bottom_pressure_error";

const SUMMARY_FIXED_HEADER: &str = "scene,method,n_particles,n_fluid,steps,sim_time,\
wall_time_s,particle_steps_per_s,status,failure_step,failure_time,failure_reason,quick,\
final_mean_density_error,max_mean_density_error,final_kinetic_energy,energy_drift,\
growth_rate,time_to_lid,atwood";

/// Output interval of the fake diagnostics (s).
const OUTPUT_DT: f64 = 0.01;

/// One fake run of a fake experiment.
struct FakeRun {
    id: &'static str,
    /// The swept values as CSV cells, in the order of the experiment's swept keys.
    swept: Vec<String>,
    status: &'static str,
    n_particles: u32,
    /// particle_steps_per_s.
    speed: f64,
    /// final_mean_density_error.
    error: f64,
    /// Rows of diagnostics.csv.
    rows: usize,
    /// (atwood, growth_rate) of a two-fluid scene.
    two_fluid: Option<(f64, f64)>,
}

impl FakeRun {
    /// A completed single-fluid run with 5 diagnostics rows.
    fn new(id: &'static str, swept: &[&str], speed: f64, error: f64) -> Self {
        FakeRun {
            id,
            swept: swept.iter().map(|s| s.to_string()).collect(),
            status: "completed",
            n_particles: 400,
            speed,
            error,
            rows: 5,
            two_fluid: None,
        }
    }

    /// The same run, unstable after `rows` output steps.
    fn unstable(mut self, rows: usize) -> Self {
        self.status = "unstable";
        self.rows = rows;
        self
    }

    /// The last simulated time.
    fn sim_time(&self) -> f64 {
        OUTPUT_DT * (self.rows - 1) as f64
    }

    /// One diagnostics row; the scene-specific cells are empty unless two-fluid.
    fn diagnostics_row(&self, i: usize) -> String {
        let t = OUTPUT_DT * i as f64;
        let k = i as f64;
        let blow_up = if self.status == "unstable" {
            10f64.powi(i as i32)
        } else {
            1.0
        };
        let mut cells = vec![
            format!("{}", 10 * i),
            format!("{t}"),
            "0.001".to_string(),
            format!("{}", 0.05 * k),
            format!("{}", 1000.0 + k),
            format!("{}", 0.01 * (k + 1.0) * blow_up),
            format!("{}", 0.001 * (k + 1.0) * blow_up),
            format!("{}", 0.5 * k * k * blow_up),
            format!("{}", -100.0 + k),
            format!("{}", 0.1 * k),
            format!("{}", -0.2 * k),
            format!("{}", 0.3 * k * blow_up),
            "20.5".to_string(),
        ];
        let scene_cells = match self.two_fluid {
            Some((atwood, _)) => vec![
                format!("{}", 0.2 + atwood * 0.01 * k),
                format!("{}", 0.25 + atwood * 0.02 * k),
                format!("{}", 0.2 - 0.01 * k),
                format!("{}", 0.05 * k),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ],
            None => vec![String::new(); 8],
        };
        cells.extend(scene_cells);
        cells.join(",")
    }

    /// The whole diagnostics.csv.
    fn diagnostics_csv(&self) -> String {
        let rows: Vec<String> = (0..self.rows).map(|i| self.diagnostics_row(i)).collect();
        format!("{DIAGNOSTICS_HEADER}\n{}\n", rows.join("\n"))
    }

    /// The row of summary.csv.
    fn summary_row(&self) -> String {
        let unstable = self.status == "unstable";
        let (failure_step, failure_time, reason) = if unstable {
            let t = self.sim_time();
            (
                format!("{}", 10 * (self.rows - 1)),
                format!("{t}"),
                "max speed above limit",
            )
        } else {
            (String::new(), String::new(), "")
        };
        let (growth, lid, atwood) = match self.two_fluid {
            Some((a, g)) => (format!("{g}"), "0.5".to_string(), format!("{a}")),
            None => (String::new(), String::new(), String::new()),
        };
        let mut cells = vec![self.id.to_string()];
        cells.extend(self.swept.iter().cloned());
        cells.extend([
            if self.two_fluid.is_some() {
                "diapir"
            } else {
                "dam_break"
            }
            .to_string(),
            "wcsph".to_string(),
            format!("{}", self.n_particles + 100),
            format!("{}", self.n_particles),
            format!("{}", 10 * (self.rows - 1)),
            format!("{}", self.sim_time()),
            "1.5".to_string(),
            format!("{}", self.speed),
            self.status.to_string(),
            failure_step,
            failure_time,
            reason.to_string(),
            "true".to_string(),
            format!("{}", self.error),
            format!("{}", 2.0 * self.error),
            "0.1".to_string(),
            "0.01".to_string(),
            growth,
            lid,
            atwood,
        ]);
        cells.join(",")
    }
}

/// Write an experiment folder: experiment.toml, summary.csv and the runs' diagnostics.
fn write_experiment(dir: &Path, definition: &str, swept_keys: &[&str], runs: &[FakeRun]) {
    fs::write(dir.join("experiment.toml"), definition).unwrap();
    let mut header = vec!["run_id"];
    header.extend(swept_keys);
    let mut summary = format!("{},{SUMMARY_FIXED_HEADER}\n", header.join(","));
    for run in runs {
        summary += &run.summary_row();
        summary.push('\n');
        let run_dir = dir.join("runs").join(run.id);
        fs::create_dir_all(&run_dir).unwrap();
        fs::write(run_dir.join("config.toml"), "# resolved configuration\n").unwrap();
        fs::write(run_dir.join("diagnostics.csv"), run.diagnostics_csv()).unwrap();
    }
    fs::write(dir.join("summary.csv"), summary).unwrap();
}

/// Run analyse.py on `dir` with extra arguments.
fn analyse(dir: &Path, extra: &[&str]) -> Output {
    require_python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis/analyse.py");
    Command::new("python3")
        .arg(script)
        .arg(dir)
        .args(extra)
        .output()
        .expect("run python3 analysis/analyse.py")
}

/// Run analyse.py, assert success, and return the analysis folder.
fn analyse_ok(dir: &Path) -> PathBuf {
    let out = analyse(dir, &[]);
    assert!(
        out.status.success(),
        "analyse.py failed ({}):\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    dir.join("analysis")
}

/// Assert that no `<stem>.svg` was written.
fn assert_no_chart(analysis: &Path, stem: &str) {
    let path = analysis.join(format!("{stem}.svg"));
    assert!(!path.exists(), "{stem}.svg should not have been written");
}

/// Points of one series group: its `<use>` elements (scatter), or else the M/L
/// commands of the `d` attributes of its paths (line).
fn count_points(group: &str) -> usize {
    let body = without_defs(group);
    let uses = body.matches("<use ").count();
    if uses > 0 {
        return uses;
    }
    body.split(" d=\"")
        .skip(1)
        .map(|tail| {
            tail[..tail.find('"').unwrap()]
                .chars()
                .filter(|c| matches!(c, 'M' | 'L'))
                .count()
        })
        .sum()
}

/// (label, number of points) of every `series:` group of an SVG, in document order.
fn series(analysis: &Path, stem: &str) -> Vec<(String, usize)> {
    let svg = fs::read_to_string(analysis.join(format!("{stem}.svg"))).unwrap();
    let marker = "<g id=\"series:";
    svg.match_indices(marker)
        .map(|(start, _)| {
            let label_start = start + marker.len();
            let label_end = svg[label_start..].find('"').unwrap() + label_start;
            let label = svg[label_start..label_end].to_string();
            (label, count_points(group_text(&svg[start..])))
        })
        .collect()
}

/// The point count of the series labelled `label`; panics when it is absent.
fn points_of(all: &[(String, usize)], label: &str) -> usize {
    all.iter()
        .find(|(l, _)| l == label)
        .unwrap_or_else(|| panic!("no series '{label}' in {all:?}"))
        .1
}

/// Assert that report.md names every run, links only existing figures, and has `figures`.
fn assert_report(analysis: &Path, title: &str, runs: &[FakeRun], figures: &[&str]) {
    let report = fs::read_to_string(analysis.join("report.md")).expect("report.md missing");
    assert!(
        report.starts_with(&format!("# {title}\n")),
        "report title:\n{report}"
    );
    for run in runs {
        assert!(
            report.contains(&format!("| {} |", run.id)),
            "run {} not in the table",
            run.id
        );
    }
    for stem in figures {
        assert!(
            report.contains(&format!("]({stem}.png)")),
            "figure {stem} not in report"
        );
    }
    for link in report.split("](").skip(1) {
        let target = &link[..link.find(')').unwrap()];
        assert!(
            analysis.join(target).exists(),
            "report links missing file {target}"
        );
    }
}

/// The sweep of the first experiment: Tait gamma x integrator, one unstable run.
fn eos_integrator_runs() -> Vec<FakeRun> {
    vec![
        FakeRun::new("g1-euler", &["1", "forward_euler"], 1e5, 1e-3),
        FakeRun::new("g1-symplectic", &["1", "symplectic"], 2e5, 5e-3),
        FakeRun::new("g7-euler", &["7", "forward_euler"], 4e5, 1e-2).unstable(3),
        FakeRun::new("g7-symplectic", &["7", "symplectic"], 3e5, 2e-3),
    ]
}

const EOS_INTEGRATOR_TOML: &str = r#"name = "eos-integrator"
description = "Fake sweep of the Tait exponent and the integrator."

[sweep]
"method.eos.tait.gamma" = [1, 7]
"method.integrator" = ["forward_euler", "symplectic"]
"#;

#[test]
fn sweep_gives_time_series_stability_map_and_speed_accuracy() {
    let dir = scratch_dir("analysis", "sweep");
    let runs = eos_integrator_runs();
    let keys = ["method.eos.tait.gamma", "method.integrator"];
    write_experiment(&dir, EOS_INTEGRATOR_TOML, &keys, &runs);
    let analysis = analyse_ok(&dir);

    let expected = [
        "timeseries_mean_density_error",
        "timeseries_kinetic_energy",
        "timeseries_max_speed",
        "stability_map",
        "speed_accuracy",
    ];
    for stem in expected {
        assert_chart(&analysis, stem);
    }
    for stem in [
        "growth_curves",
        "growth_rate",
        "particle_count",
        "timeseries_interface_height",
    ] {
        assert_no_chart(&analysis, stem);
    }

    let energy = series(&analysis, "timeseries_kinetic_energy");
    let want = [
        ("gamma=1, integrator=forward_euler", 5),
        ("gamma=1, integrator=symplectic", 5),
        ("gamma=7, integrator=forward_euler", 3),
        ("gamma=7, integrator=symplectic", 5),
    ];
    let want: Vec<(String, usize)> = want.iter().map(|(l, n)| (l.to_string(), *n)).collect();
    assert_eq!(energy, want);
    let svg = fs::read_to_string(analysis.join("timeseries_kinetic_energy.svg")).unwrap();
    assert_eq!(
        svg.matches("<g id=\"failure:").count(),
        1,
        "one failure marker"
    );

    let map = series(&analysis, "stability_map");
    assert_eq!(map.iter().map(|(_, n)| n).sum::<usize>(), 4, "{map:?}");
    assert_eq!(points_of(&map, "completed"), 3);
    assert_eq!(points_of(&map, "unstable"), 1);

    // Completed runs (1e5, 1e-3), (2e5, 5e-3), (3e5, 2e-3): the front keeps the first
    // and the last, drawn as a step line of 2 * 2 - 1 vertices.
    let speed = series(&analysis, "speed_accuracy");
    assert_eq!(speed.len(), 2, "{speed:?}");
    assert_eq!(points_of(&speed, "wcsph"), 3);
    assert_eq!(points_of(&speed, "Pareto front"), 3);

    assert_report(&analysis, "eos-integrator", &runs, &expected);
    fs::remove_dir_all(&dir).unwrap();
}

/// Three two-fluid runs over the density ratio.
fn diapir_runs() -> Vec<FakeRun> {
    let mut runs = vec![
        FakeRun::new("ratio-1.5", &["1.5"], 1e5, 1e-3),
        FakeRun::new("ratio-2", &["2"], 1e5, 1e-3),
        FakeRun::new("ratio-3", &["3"], 1e5, 1e-3),
    ];
    for (run, atwood) in runs.iter_mut().zip([0.2, 1.0 / 3.0, 0.5]) {
        run.two_fluid = Some((atwood, 4.0 * f64::sqrt(atwood)));
        run.rows = 6;
    }
    runs
}

const DIAPIR_TOML: &str = r#"name = "diapirs"
description = "Fake density-ratio sweep."

[sweep]
"scene.density_ratio" = [1.5, 2, 3]

[[analysis.chart]]
kind = "growth"

[[analysis.chart]]
kind = "scatter"
x = "atwood"
y = "time_to_lid"
name = "lid_time"
title = "Time to lid"
"#;

#[test]
fn two_fluid_runs_give_growth_charts_and_declared_charts_replace_defaults() {
    let dir = scratch_dir("analysis", "diapir");
    let runs = diapir_runs();
    write_experiment(&dir, DIAPIR_TOML, &["scene.density_ratio"], &runs);
    let analysis = analyse_ok(&dir);

    let expected = [
        "growth_curves",
        "growth_rate",
        "lid_time",
        "timeseries_interface_height",
        "timeseries_kinetic_energy",
    ];
    for stem in expected {
        assert_chart(&analysis, stem);
    }
    // Declared charts replace the default analysis charts (the time series stay).
    assert_no_chart(&analysis, "speed_accuracy");
    assert_no_chart(&analysis, "particle_count");

    let curves = series(&analysis, "growth_curves");
    let labels: Vec<&str> = curves.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(
        labels,
        ["density_ratio=1.5", "density_ratio=2", "density_ratio=3"]
    );
    assert!(curves.iter().all(|(_, n)| *n == 6), "{curves:?}");

    let rate = series(&analysis, "growth_rate");
    assert_eq!(rate.len(), 2, "{rate:?}");
    assert_eq!(points_of(&rate, "wcsph"), 3);
    let trend = rate
        .iter()
        .find(|(l, _)| l.starts_with("linear theory sigma = c*sqrt(A)"));
    let trend = trend.unwrap_or_else(|| panic!("no trend series in {rate:?}"));
    assert!(
        trend.0.contains("c = 4 1/s"),
        "least-squares fit of exact data: {}",
        trend.0
    );
    assert_eq!(trend.1, 50);

    assert_eq!(points_of(&series(&analysis, "lid_time"), "wcsph"), 3);
    assert_report(&analysis, "diapirs", &runs, &expected);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn particle_count_sweep_gives_status_and_cost_panels_deterministically() {
    let dir = scratch_dir("analysis", "count");
    let mut runs = vec![
        FakeRun::new("n400", &["400"], 1e6, 1e-3),
        FakeRun::new("n1600", &["1600"], 8e5, 1e-3),
        FakeRun::new("n6400", &["6400"], 5e5, 1e-3).unstable(4),
    ];
    for (run, n) in runs.iter_mut().zip([400, 1600, 6400]) {
        run.n_particles = n;
    }
    let definition = "name = \"resolution\"\n[sweep]\n\"scene.n_particles\" = [400, 1600, 6400]\n";
    write_experiment(&dir, definition, &["scene.n_particles"], &runs);

    let first = dir.join("first");
    let second = dir.join("second");
    for out in [&first, &second] {
        let result = analyse(&dir, &["--out", out.to_str().unwrap()]);
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
    }
    assert!(
        !dir.join("analysis").exists(),
        "--out must replace <dir>/analysis"
    );
    assert_chart(&first, "particle_count");
    assert_no_chart(&first, "stability_map");
    let panels = series(&first, "particle_count");
    assert_eq!(points_of(&panels, "wcsph: completed"), 2);
    assert_eq!(points_of(&panels, "wcsph: unstable"), 1);
    assert_eq!(points_of(&panels, "wcsph: cost"), 3);
    for stem in [
        "particle_count",
        "timeseries_kinetic_energy",
        "speed_accuracy",
    ] {
        let a = fs::read(first.join(format!("{stem}.svg"))).unwrap();
        let b = fs::read(second.join(format!("{stem}.svg"))).unwrap();
        assert!(a == b, "{stem}.svg differs between two runs");
    }
    assert_report(&first, "resolution", &runs, &["particle_count"]);
    fs::remove_dir_all(&dir).unwrap();
}

/// Run analyse.py expecting exit code 2 and an error naming every one of `words`.
fn assert_input_error(dir: &Path, words: &[&str]) {
    assert_script_error(&analyse(dir, &[]), words);
}

#[test]
fn missing_summary_column_is_reported() {
    let dir = scratch_dir("analysis", "missing-column");
    let runs = eos_integrator_runs();
    let keys = ["method.eos.tait.gamma", "method.integrator"];
    write_experiment(&dir, EOS_INTEGRATOR_TOML, &keys, &runs);
    let summary = fs::read_to_string(dir.join("summary.csv")).unwrap();
    fs::write(
        dir.join("summary.csv"),
        summary.replacen(",status,", ",state,", 1),
    )
    .unwrap();
    assert_input_error(&dir, &["summary.csv", "'status'"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_time_and_missing_folder_are_reported() {
    let dir = scratch_dir("analysis", "malformed");
    let runs = eos_integrator_runs();
    let keys = ["method.eos.tait.gamma", "method.integrator"];
    write_experiment(&dir, EOS_INTEGRATOR_TOML, &keys, &runs);
    let path = dir.join("runs/g1-symplectic/diagnostics.csv");
    let text = fs::read_to_string(&path).unwrap();
    fs::write(&path, text.replacen("\n10,0.01,", "\n10,soon,", 1)).unwrap();
    assert_input_error(
        &dir,
        &["g1-symplectic/diagnostics.csv", "'time'", "row 2", "soon"],
    );

    assert_input_error(
        &dir.join("no-such-experiment"),
        &["no-such-experiment", "not found"],
    );
    fs::remove_dir_all(&dir).unwrap();
}
