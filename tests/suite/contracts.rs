//! The CSV contracts, each defined once in the code (`diagnostics::COLUMNS`,
//! `experiment::summary::COLUMNS`, `validation::COLUMNS`, `bench::COLUMNS`): the columns
//! named in the issues keep their names and order; the documentation of the columns is
//! generated from the definitions (`SPHLAB_BLESS=1 cargo test --release --test suite
//! contracts` rewrites it); and a real run analysed by the real analysis reads and draws
//! every column the writer wrote.

use crate::charts_common::{assert_chart, require_python};
use crate::harness::{expect_exit, read_csv, scratch, write};
use sphlab::output::csv::{header, markdown_names, markdown_table, Column};
use std::path::Path;
use std::process::Command;

/// `diagnostics.csv` as the issues named it: these stay, in this order, at the start.
const DIAGNOSTICS: [&str; 35] = [
    "step",
    "time",
    "dt",
    "wall_time",
    "mean_density",
    "max_density_error",
    "mean_density_error",
    "kinetic_energy",
    "potential_energy",
    "momentum_x",
    "momentum_y",
    "max_speed",
    "mean_neighbours",
    "interface_height",
    "interface_max",
    "spike_height",
    "overturn",
    "front",
    "column_height",
    "pressure_rms_error",
    "bottom_pressure_error",
    "internal_energy",
    "leaked_fraction",
    "density_rms_error",
    "vrms",
    "solver_iterations",
    "solver_seconds",
    "divergence_error",
    "solver_unknowns",
    "solver_nonzeros",
    "symbolic_reused",
    "surface_height",
    "surface_diapirs",
    "diapir_spacing",
    "buried_fraction",
];

/// `summary.csv` after `run_id` and the swept keys (and `result.csv` after `run_id`).
const SUMMARY: [&str; 23] = [
    "scene",
    "method",
    "n_particles",
    "n_fluid",
    "steps",
    "sim_time",
    "wall_time_s",
    "particle_steps_per_s",
    "status",
    "failure_step",
    "failure_time",
    "failure_reason",
    "quick",
    "final_mean_density_error",
    "max_mean_density_error",
    "final_kinetic_energy",
    "energy_drift",
    "growth_rate",
    "time_to_lid",
    "atwood",
    "surface_diapirs",
    "diapir_spacing",
    "buried_fraction",
];

/// `validation.csv`.
const VALIDATION: [&str; 28] = [
    "case",
    "method",
    "resolution",
    "n_particles",
    "bottom_pressure_error",
    "pressure_rms_error",
    "density_error",
    "front_rms_error",
    "koshizuka_front_rms_error",
    "residual_height_rms_error",
    "bubble_error",
    "spike_error",
    "growth_rate_error",
    "mass_error",
    "energy_drift_error",
    "vrms_peak_error",
    "t_peak_error",
    "vrms_curve_error",
    "vrms_peak",
    "t_peak",
    "growth_rate",
    "primary_error",
    "wall_time_s",
    "particle_steps_per_s",
    "run_id",
    "status",
    "spacing",
    "quick",
];

/// The benchmark CSV.
const BENCH: [&str; 21] = [
    "scene",
    "method",
    "dim",
    "n_particles",
    "n_fluid",
    "threads",
    "steps",
    "wall_s",
    "particle_steps_per_s",
    "ns_per_particle_step",
    "mean_neighbours",
    "peak_rss_mb",
    "recording",
    "sim_seconds_per_hour",
    "case",
    "front_rms_error",
    "solver_seconds_per_step",
    "solver_iterations_per_step",
    "solver_unknowns",
    "solver_nonzeros",
    "vrms0_error",
];

/// Asserts that `contract` is where the definition starts, and that the definition's names
/// are distinct snake_case words with a definition each.
fn assert_keeps<R>(table: &str, columns: &[Column<R>], contract: &[&str]) {
    let names = header(columns);
    assert!(
        names.len() >= contract.len() && names[..contract.len()] == *contract,
        "{table}: the contract columns {contract:?} must start the definition {names:?}"
    );
    for (i, c) in columns.iter().enumerate() {
        assert!(
            !c.name.is_empty()
                && c.name
                    .chars()
                    .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_'),
            "{table}: column name `{}`",
            c.name
        );
        assert!(!c.doc.is_empty(), "{table}: `{}` has no definition", c.name);
        assert!(
            !columns[..i].iter().any(|d| d.name == c.name),
            "{table}: `{}` twice",
            c.name
        );
    }
}

#[test]
fn contract_columns_keep_their_names_and_order() {
    assert_keeps(
        "diagnostics.csv",
        sphlab::diagnostics::COLUMNS,
        &DIAGNOSTICS,
    );
    assert_keeps(
        "summary.csv",
        sphlab::experiment::summary::COLUMNS,
        &SUMMARY,
    );
    assert_keeps("validation.csv", sphlab::validation::COLUMNS, &VALIDATION);
    assert_keeps("bench.csv", sphlab::bench::COLUMNS, &BENCH);
    // The headline metric of every validation case is one of its columns.
    for case in sphlab::validation::Case::ALL {
        for name in case.primary() {
            assert!(
                sphlab::output::csv::find(sphlab::validation::COLUMNS, name).is_some(),
                "{}: primary metric `{name}` is not a column",
                case.name()
            );
        }
    }
}

/// `names` as Markdown prose, wrapped at about 96 characters, starting on a new line.
fn wrapped(names: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in names.split(' ') {
        if !line.is_empty() && line.len() + 1 + word.len() > 96 {
            out += &format!("\n{line}");
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line += word;
    }
    format!("{out}\n{line}")
}

/// Checks (or, with `SPHLAB_BLESS=1`, rewrites) the generated parts of `file`: the text
/// between `<!-- generated: NAME -->` and the next `<!-- end generated -->` for each
/// `(NAME, text)` of `parts`. Returns the parts that differ.
fn check_generated(file: &str, parts: &[(&str, String)]) -> Vec<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let mut text = std::fs::read_to_string(&path).expect("a documentation file");
    let end = "<!-- end generated -->";
    let mut stale = Vec::new();
    for (name, want) in parts {
        let start = format!("<!-- generated: {name} -->");
        let from = text
            .find(&start)
            .unwrap_or_else(|| panic!("{file}: no `{start}` marker"))
            + start.len();
        let to = from
            + text[from..]
                .find(end)
                .unwrap_or_else(|| panic!("{file}: `{start}` has no `{end}`"));
        if text[from..to] != *want {
            stale.push(format!("{file}: {name}"));
            text.replace_range(from..to, want);
        }
    }
    if !stale.is_empty() && std::env::var_os("SPHLAB_BLESS").is_some() {
        std::fs::write(&path, text).expect("rewriting the documentation");
        return Vec::new();
    }
    stale
}

#[test]
fn column_documentation_is_generated_from_the_definitions() {
    let table = |t: String| format!("\n\n{t}\n");
    let names = |n: String| wrapped(&n);
    let diagnostics = sphlab::diagnostics::COLUMNS;
    let summary = sphlab::experiment::summary::COLUMNS;
    let validation = sphlab::validation::COLUMNS;
    let bench = sphlab::bench::COLUMNS;
    let mut stale = check_generated(
        "docs/experiment-format.md",
        &[
            ("diagnostics.csv table", table(markdown_table(diagnostics))),
            ("summary.csv table", table(markdown_table(summary))),
            ("validation.csv table", table(markdown_table(validation))),
            ("bench.csv table", table(markdown_table(bench))),
        ],
    );
    stale.extend(check_generated(
        "README.md",
        &[
            ("diagnostics.csv names", names(markdown_names(diagnostics))),
            ("summary.csv names", names(markdown_names(summary))),
            ("validation.csv names", names(markdown_names(validation))),
            ("bench.csv names", names(markdown_names(bench))),
        ],
    ));
    assert!(
        stale.is_empty(),
        "the column documentation differs from the definitions in {stale:?}: regenerate it \
         with SPHLAB_BLESS=1 cargo test --release --test suite contracts"
    );
}

/// Four quick runs that between them give (nearly) every diagnostics column a value: a dam
/// break (front, residual column), a hydrostatic tank (pressure and density errors), a
/// down-building box on the creeping-flow integrator (interface, surface, solver), a
/// Taylor-Green vortex (the velocity against the analytical field) and a layered box on
/// DFSPH (its solves, the seeded mode's amplitude).
const EVERY_PROBE: &str = r#"
name = "every_probe"
[scene]
kind = "dam_break"
spacing = 0.1
[run]
quick_steps = 4
diagnostics_every = 2
[output]
recording = false

[[variant]]
name = "dam_break"

[[variant]]
name = "hydrostatic"
scene = { kind = "hydrostatic", spacing = 0.05 }

[[variant]]
name = "downbuilding"
scene = { kind = "downbuilding", spacing = 0.05, width = 1.5, height = 0.6, salt = 0.2, overburden = 0.1, sedimentation_rate = 0.01 }
physics = { gravity = [0.0, -10.0], viscosity = 0.1 }
method = { integrator = "stokes", h_factor = 2.0, time_step = { cfl = { courant = 0.2, max_dt = 1.0 } } }

[[variant]]
name = "taylor_green"
scene = { kind = "taylor_green", spacing = 0.1 }
physics = { gravity = [0.0, 0.0], viscosity = 0.1 }

[[variant]]
name = "dfsph"
scene = { kind = "layered", spacing = 0.05, width = 1.0, light_thickness = 0.2, heavy_thickness = 0.2, perturbation = 0.05, lid = true, density_ratio = 1.3 }
method = { integrator = "dfsph", h_factor = 1.3, time_step = { cfl = { courant = 0.4, max_dt = 0.002 } } }
"#;

/// What the analysis read: a line `run<TAB>id<TAB>summary keys<TAB>diagnostics columns`
/// (keys and columns joined by `,`) per run, and `unit<TAB>column<TAB>unit` per unit it took
/// from `columns.csv`.
const DUMP: &str = r#"
import sys
sys.path.insert(0, sys.argv[1])
import sphdata
exp = sphdata.load_experiment(sys.argv[2])
for r in exp.runs:
    print("run", r.run_id, ",".join(r.row), ",".join(r.diagnostics), sep="\t")
for column, unit in exp.units.items():
    print("unit", column, unit, sep="\t")
"#;

#[test]
fn the_analysis_reads_and_draws_every_column_the_writer_writes() {
    require_python();
    let dir = scratch("contracts-every-column");
    write(&dir, "every.toml", EVERY_PROBE);
    expect_exit(&dir, &["run", "every.toml", "--out", "out", "--quick"], 0);
    let root = dir.join("out/every_probe");
    expect_exit(&dir, &["analyse", root.to_str().unwrap()], 0);

    let (summary_header, _) = read_csv(&root.join("summary.csv"));
    let analysis = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis");
    let out = Command::new("python3")
        .args(["-c", DUMP])
        .arg(&analysis)
        .arg(&root)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dump = String::from_utf8_lossy(&out.stdout).into_owned();
    let lines: Vec<Vec<&str>> = dump.lines().map(|l| l.split('\t').collect()).collect();
    let runs: Vec<&Vec<&str>> = lines.iter().filter(|l| l[0] == "run").collect();
    assert_eq!(runs.len(), 5, "{dump}");
    let mut with_values: Vec<String> = Vec::new();
    for run in runs {
        let id = run[1];
        let keys: Vec<&str> = run[2].split(',').collect();
        assert_eq!(keys, summary_header, "{id}: every summary column is read");
        let (dh, drows) = read_csv(&root.join("runs").join(id).join("diagnostics.csv"));
        let read_columns: Vec<&str> = run[3].split(',').collect();
        assert_eq!(read_columns, dh, "{id}: every diagnostics column is read");
        assert_eq!(dh, header(sphlab::diagnostics::COLUMNS), "{id}");
        for (i, name) in dh.iter().enumerate() {
            if drows.iter().any(|r| !r[i].is_empty()) && !with_values.contains(name) {
                with_values.push(name.clone());
            }
        }
    }
    // Between them the five runs give every diagnostics column a value but
    // `diapir_spacing` (it needs two diapirs at the surface, which takes a long run) and
    // `viscosity_iterations` (DFSPH's implicit viscosity, not yet validated), and
    // each column with a value (but the time axis itself) is drawn against time; the
    // others are not.
    let analysis = root.join("analysis");
    for c in sphlab::diagnostics::COLUMNS {
        let valued = with_values.iter().any(|n| n == c.name);
        assert!(
            valued || c.name == "diapir_spacing" || c.name == "viscosity_iterations",
            "no run gave `{}` a value",
            c.name
        );
        if c.name != "time" && c.name != "step" {
            let chart = format!("timeseries_{}", c.name);
            if valued {
                assert_chart(&analysis, &chart);
            } else {
                assert!(!analysis.join(format!("{chart}.svg")).exists(), "{chart}");
            }
        }
    }
    // The axis units come from columns.csv, i.e. from the definitions.
    for c in sphlab::diagnostics::COLUMNS
        .iter()
        .filter(|c| !c.unit.is_empty())
    {
        let want = ["unit", c.name, c.unit];
        assert!(
            lines.iter().any(|l| l[..] == want[..]),
            "the analysis did not read the unit of `{}`: {dump}",
            c.name
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
