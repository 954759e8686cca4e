//! Tests of `analysis/validation.py`, the charts and tables of `sphlab validate`.
//!
//! Each test writes a fake validation folder (validation.csv and
//! dam_break/comparison.csv) under the temp dir, runs the script on it with
//! `python3`, and checks the files, the SVG structure contract of analysis/README.md
//! (one `<g id="series:<label>">` per series; points = `<use>` elements for markers,
//! else the M/L commands of the `<path d>`), the convergence orders and
//! validation.md. Python 3.11 with numpy and matplotlib is required: a missing one
//! fails the test with the install command, it never skips.

use crate::charts_common::{
    assert_chart, assert_script_error, group_text, require_python, scratch_dir, without_defs,
};
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

/// Resolutions of every method with a resolution study.
const RESOLUTIONS: [u32; 3] = [20, 40, 80];

/// Reference points of the fake Martin & Moyce surge front (T, Z).
const FRONT_REFERENCE: [(f64, f64); 4] = [(0.5, 1.1), (1.0, 1.5), (1.5, 2.1), (2.0, 2.8)];

/// One row of the fake validation.csv.
struct FakeRun {
    case: &'static str,
    method: &'static str,
    resolution: u32,
    status: &'static str,
    /// The primary error (None: the run failed).
    primary: Option<f64>,
}

impl FakeRun {
    /// A completed run with primary error `c * resolution^-order`.
    fn new(case: &'static str, method: &'static str, n: u32, c: f64, order: f64) -> Self {
        FakeRun {
            case,
            method,
            resolution: n,
            status: "completed",
            primary: Some(c * f64::from(n).powf(-order)),
        }
    }

    fn run_id(&self) -> String {
        format!("{}-{}-{}", self.case, self.method, self.resolution)
    }

    fn n_particles(&self) -> u32 {
        2 * self.resolution * self.resolution
    }

    /// The row, in the columns of validation.csv: the case's own error columns follow the
    /// primary error, the other metrics are empty.
    fn csv_row(&self) -> String {
        let error = |factor: f64| {
            self.primary
                .map_or(String::new(), |e| format!("{}", factor * e))
        };
        let n = f64::from(self.resolution);
        let (first, second) = if self.case == "hydrostatic" {
            ("bottom_pressure_error", "pressure_rms_error")
        } else {
            ("front_rms_error", "koshizuka_front_rms_error")
        };
        let cells: Vec<String> = sphlab::validation::columns()
            .iter()
            .map(|c| match c.as_str() {
                "case" => self.case.to_string(),
                "method" => self.method.to_string(),
                "resolution" => format!("{n}"),
                "n_particles" => format!("{}", self.n_particles()),
                "primary_error" => error(1.0),
                "wall_time_s" => format!("{}", 1e-5 * n.powi(3)),
                "particle_steps_per_s" => "1000000".to_string(),
                "run_id" => self.run_id(),
                "status" => self.status.to_string(),
                "spacing" => format!("{}", 1.0 / n),
                "quick" => "true".to_string(),
                c if c == first => error(1.0),
                c if c == second => error(1.5),
                _ => String::new(),
            })
            .collect();
        cells.join(",")
    }
}

/// Two cases, two methods with three resolutions each (dam_break wcsph_summation at 80
/// unstable), and one hydrostatic `report` run with a single resolution (order n/a).
fn fake_runs() -> Vec<FakeRun> {
    let mut runs = Vec::new();
    for n in RESOLUTIONS {
        runs.push(FakeRun::new("hydrostatic", "wcsph", n, 3.0, 2.0));
        runs.push(FakeRun::new("hydrostatic", "wcsph_summation", n, 0.5, 1.0));
        runs.push(FakeRun::new("dam_break", "wcsph", n, 2.0, 1.5));
        let mut summation = FakeRun::new("dam_break", "wcsph_summation", n, 0.4, 1.0);
        if n == 80 {
            summation.status = "unstable";
            summation.primary = None;
        }
        runs.push(summation);
    }
    runs.push(FakeRun::new("hydrostatic", "report", 20, 0.1, 1.0));
    runs
}

/// dam_break/comparison.csv: for every dam_break run the surge front at its output times
/// (6, or 3 when unstable) and at the 4 reference points; for the wcsph runs also the
/// residual height at 5 output times and 3 reference points.
fn comparison_csv(runs: &[FakeRun]) -> String {
    let mut lines = vec!["run_id,method,resolution,series,x,reference,simulated".to_string()];
    for run in runs.iter().filter(|r| r.case == "dam_break") {
        let prefix = format!("{},{},{}", run.run_id(), run.method, run.resolution);
        let outputs = if run.status == "unstable" { 3 } else { 6 };
        for i in 0..outputs {
            let t = 0.5 * f64::from(i);
            let z = 1.0 + 0.45 * t * t;
            lines.push(format!("{prefix},front_martin_moyce,{t},,{z}"));
        }
        for (t, z) in FRONT_REFERENCE {
            lines.push(format!("{prefix},front_martin_moyce,{t},{z},{}", 1.05 * z));
        }
        if run.method == "wcsph" {
            for i in 0..5 {
                let tau = 0.4 * f64::from(i);
                lines.push(format!(
                    "{prefix},residual_height_martin_moyce,{tau},,{}",
                    1.0 - 0.1 * tau
                ));
            }
            for (tau, h) in [(0.5, 0.95), (1.0, 0.88), (1.5, 0.8)] {
                lines.push(format!(
                    "{prefix},residual_height_martin_moyce,{tau},{h},{}",
                    h - 0.01
                ));
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Write validation.csv and dam_break/comparison.csv of `runs` into `dir`.
fn write_folder(dir: &Path, runs: &[FakeRun]) {
    let rows: Vec<String> = runs.iter().map(FakeRun::csv_row).collect();
    let header = sphlab::validation::columns().join(",");
    let validation = format!("{header}\n{}\n", rows.join("\n"));
    fs::write(dir.join("validation.csv"), validation).unwrap();
    fs::create_dir_all(dir.join("dam_break")).unwrap();
    fs::write(dir.join("dam_break/comparison.csv"), comparison_csv(runs)).unwrap();
}

/// Run validation.py on `dir` with extra arguments.
fn validation(dir: &Path, extra: &[&str]) -> Output {
    require_python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis/validation.py");
    Command::new("python3")
        .arg(script)
        .arg(dir)
        .args(extra)
        .output()
        .expect("run python3 analysis/validation.py")
}

/// Run validation.py with `extra` arguments and assert success.
fn validation_ok(dir: &Path, extra: &[&str]) {
    let out = validation(dir, extra);
    assert!(
        out.status.success(),
        "validation.py failed ({}):\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// One `series:` group of an SVG.
#[derive(Debug)]
struct Series {
    /// The label, XML-escaped as in the SVG.
    label: String,
    /// `<use>` elements (markers), or else M/L commands of the paths.
    points: usize,
    /// The first `stroke-width` of the group outside `<defs>` (the line width).
    stroke_width: Option<f64>,
}

/// The series of one group's text.
fn parse_series(label: String, group: &str) -> Series {
    let body = without_defs(group);
    let uses = body.matches("<use ").count();
    let points = if uses > 0 {
        uses
    } else {
        body.split(" d=\"")
            .skip(1)
            .map(|tail| {
                let d = &tail[..tail.find('"').unwrap()];
                d.chars().filter(|c| matches!(c, 'M' | 'L')).count()
            })
            .sum()
    };
    let stroke_width = body.split("stroke-width: ").nth(1).map(|tail| {
        let end = tail.find([';', '"']).unwrap();
        tail[..end].trim().parse().unwrap()
    });
    Series {
        label,
        points,
        stroke_width,
    }
}

/// Every `series:` group of `<stem>.svg`, in document order.
fn series(analysis: &Path, stem: &str) -> Vec<Series> {
    let svg = fs::read_to_string(analysis.join(format!("{stem}.svg"))).unwrap();
    let marker = "<g id=\"series:";
    svg.match_indices(marker)
        .map(|(start, _)| {
            let label_start = start + marker.len();
            let label_end = svg[label_start..].find('"').unwrap() + label_start;
            let label = svg[label_start..label_end].to_string();
            parse_series(label, group_text(&svg[start..]))
        })
        .collect()
}

/// The series labelled `label`; panics when it is absent.
fn find<'a>(all: &'a [Series], label: &str) -> &'a Series {
    all.iter()
        .find(|s| s.label == label)
        .unwrap_or_else(|| panic!("no series '{label}' in {all:?}"))
}

/// The labels and point counts of `all`, sorted, for whole-chart comparisons.
fn counts(all: &[Series]) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = all.iter().map(|s| (s.label.clone(), s.points)).collect();
    out.sort();
    out
}

/// `[(label, points)]` as owned, sorted pairs.
fn owned(pairs: &[(&str, usize)]) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = pairs.iter().map(|(l, n)| (l.to_string(), *n)).collect();
    out.sort();
    out
}

/// The (order, points) of one row of convergence.csv; order None when empty (n/a).
fn convergence_row(csv: &str, case: &str, method: &str) -> (Option<f64>, usize) {
    let prefix = format!("{case},{method},");
    let line = csv
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no row {prefix} in convergence.csv:\n{csv}"));
    let cells: Vec<&str> = line.split(',').collect();
    assert_eq!(cells.len(), 4, "{line}");
    let order = (!cells[2].is_empty()).then(|| cells[2].parse().unwrap());
    (order, cells[3].parse().unwrap())
}

const CHARTS: [&str; 6] = [
    "error_cost_hydrostatic",
    "error_cost_dam_break",
    "convergence_hydrostatic",
    "convergence_dam_break",
    "comparison_front_martin_moyce",
    "comparison_residual_height_martin_moyce",
];

#[test]
fn validation_folder_gives_charts_convergence_orders_and_tables() {
    let dir = scratch_dir("validation", "charts");
    let runs = fake_runs();
    write_folder(&dir, &runs);
    validation_ok(&dir, &[]);
    let analysis = dir.join("analysis");
    for stem in CHARTS {
        assert_chart(&analysis, stem);
    }

    // Error against cost: the unstable run (no primary error) is left out of its line.
    let cost = series(&analysis, "error_cost_dam_break");
    assert_eq!(
        counts(&cost),
        owned(&[("wcsph", 3), ("wcsph_summation", 2)])
    );
    let cost = series(&analysis, "error_cost_hydrostatic");
    assert_eq!(
        counts(&cost),
        owned(&[("report", 1), ("wcsph", 3), ("wcsph_summation", 3)])
    );

    // Convergence: error = c N^-p gives order p; one resolution gives n/a.
    let convergence = series(&analysis, "convergence_hydrostatic");
    assert_eq!(
        counts(&convergence),
        owned(&[
            ("report (order n/a)", 1),
            ("wcsph (order 2.00)", 3),
            ("wcsph_summation (order 1.00)", 3),
        ])
    );
    let convergence = series(&analysis, "convergence_dam_break");
    assert_eq!(
        counts(&convergence),
        owned(&[
            ("wcsph (order 1.50)", 3),
            ("wcsph_summation (order 1.00)", 2)
        ])
    );
    let csv = fs::read_to_string(analysis.join("convergence.csv")).expect("convergence.csv");
    assert!(csv.starts_with("case,method,order,points\n"), "{csv}");
    let (order, points) = convergence_row(&csv, "hydrostatic", "wcsph");
    let order = order.expect("hydrostatic wcsph has an order");
    assert!((order - 2.0).abs() <= 0.01, "order {order}, expected 2");
    assert_eq!(points, 3);
    assert_eq!(convergence_row(&csv, "dam_break", "wcsph_summation").1, 2);
    assert_eq!(convergence_row(&csv, "hydrostatic", "report"), (None, 1));

    // Comparisons: the reference once (deduplicated over the runs), one line per run,
    // the finest resolution of each method the boldest.
    let front = series(&analysis, "comparison_front_martin_moyce");
    assert_eq!(
        counts(&front),
        owned(&[
            ("Martin &amp; Moyce (1952)", FRONT_REFERENCE.len()),
            ("wcsph, resolution 20", 6),
            ("wcsph, resolution 40", 6),
            ("wcsph, resolution 80", 6),
            ("wcsph_summation, resolution 20", 6),
            ("wcsph_summation, resolution 40", 6),
            ("wcsph_summation, resolution 80", 3),
        ])
    );
    for method in ["wcsph", "wcsph_summation"] {
        let widths: Vec<f64> = RESOLUTIONS
            .iter()
            .map(|n| {
                let line = find(&front, &format!("{method}, resolution {n}"));
                line.stroke_width.expect("line width")
            })
            .collect();
        assert!(
            widths.windows(2).all(|w| w[0] < w[1]),
            "{method}: widths {widths:?} should grow with the resolution"
        );
    }
    let height = series(&analysis, "comparison_residual_height_martin_moyce");
    assert_eq!(
        counts(&height),
        owned(&[
            ("Martin &amp; Moyce (1952)", 3),
            ("wcsph, resolution 20", 5),
            ("wcsph, resolution 40", 5),
            ("wcsph, resolution 80", 5),
        ])
    );

    // validation.md: every run, per-case error columns, the orders, the figures.
    let md = fs::read_to_string(analysis.join("validation.md")).expect("validation.md");
    assert!(md.starts_with("# Validation\n"), "{md}");
    for run in &runs {
        let start = format!(
            "| {} | {} | {} | {} | ",
            run.case,
            run.method,
            run.resolution,
            run.n_particles()
        );
        let row = md
            .lines()
            .find(|l| l.starts_with(&start))
            .unwrap_or_else(|| panic!("no row {start} in validation.md:\n{md}"));
        assert!(row.ends_with(&format!("| {} |", run.status)), "{row}");
    }
    let row = md
        .lines()
        .find(|l| l.starts_with("| hydrostatic | wcsph | 20 | 800 |"))
        .unwrap();
    assert!(
        row.contains("| 0.75 % | 0.75 % |"),
        "3/20^2 = 0.75 %: {row}"
    );
    let headers: Vec<&str> = md.lines().filter(|l| l.starts_with("| case |")).collect();
    assert_eq!(headers.len(), 3, "two result tables and the orders:\n{md}");
    assert!(headers[0].contains("| front rms error | koshizuka front rms error |"));
    assert!(!headers[0].contains("bottom pressure"), "{}", headers[0]);
    assert!(headers[1].contains("| bottom pressure error | pressure rms error |"));
    assert!(md.contains("| hydrostatic | wcsph | 2.00 | 3 |"), "{md}");
    assert!(md.contains("| hydrostatic | report | n/a | 1 |"), "{md}");
    for stem in CHARTS {
        assert!(
            md.contains(&format!("]({stem}.png)")),
            "{stem} not in validation.md"
        );
    }
    for link in md.split("](").skip(1) {
        let target = &link[..link.find(')').unwrap()];
        assert!(
            analysis.join(target).exists(),
            "validation.md links missing {target}"
        );
    }

    // --out replaces <dir>/analysis, and the SVG files are byte-identical.
    let again = dir.join("again");
    validation_ok(&dir, &["--out", again.to_str().unwrap()]);
    for stem in CHARTS {
        let a = fs::read(analysis.join(format!("{stem}.svg"))).unwrap();
        let b = fs::read(again.join(format!("{stem}.svg"))).unwrap();
        assert!(a == b, "{stem}.svg differs between two runs");
    }
    fs::remove_dir_all(&dir).unwrap();
}

/// Run validation.py expecting exit code 2 and an error naming every one of `words`.
fn assert_input_error(dir: &Path, words: &[&str]) {
    assert_script_error(&validation(dir, &[]), words);
}

#[test]
fn missing_column_bad_number_and_missing_file_are_reported() {
    let dir = scratch_dir("validation", "errors");
    let runs = fake_runs();
    write_folder(&dir, &runs);
    let path = dir.join("validation.csv");
    let text = fs::read_to_string(&path).unwrap();

    fs::write(&path, text.replacen(",primary_error,", ",primary,", 1)).unwrap();
    assert_input_error(&dir, &["validation.csv", "'primary_error'"]);

    let first_row = runs[0].csv_row();
    let bad_row = first_row.replacen(",1000000,", ",fast,", 1);
    assert_ne!(first_row, bad_row);
    fs::write(&path, text.replacen(&first_row, &bad_row, 1)).unwrap();
    assert_input_error(
        &dir,
        &["validation.csv", "'particle_steps_per_s'", "row 1", "fast"],
    );

    fs::remove_file(&path).unwrap();
    assert_input_error(&dir, &["validation.csv", "not found"]);
    fs::remove_dir_all(&dir).unwrap();
}
