//! Every shipped experiment definition is valid and runs in `--quick` mode (a few steps per
//! run): no run ends in `error`, and each writes its summary.

use std::path::PathBuf;
use std::process::Command;

fn shipped() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("experiments/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 9,
        "expected the shipped experiments, found {files:?}"
    );
    files
}

/// Overrides for a quick run beyond the shorter run: the 3-D Stokes diapir solves for about
/// 50 s a step at its 20 particles per height, so it runs at 10 with h = dx (a kernel support
/// across its 0.2 m buoyant layer, as the run's checks require; a second for its three runs).
fn coarser(file: &std::path::Path) -> &'static [&'static str] {
    match file.file_name().and_then(|n| n.to_str()) {
        Some("diapir_3d.toml") => &["--set", "scene.spacing=0.1", "--set", "method.h_factor=1.0"],
        _ => &[],
    }
}

#[test]
fn every_shipped_experiment_runs_quick() {
    let out = std::env::temp_dir().join(format!("sphlab-experiments-{}", std::process::id()));
    for file in shipped() {
        let status = Command::new(env!("CARGO_BIN_EXE_sphlab"))
            .arg("run")
            .arg(&file)
            .args(["--quick", "--set", "run.quick_steps=3"])
            .args(coarser(&file))
            .arg("--out")
            .arg(&out)
            .output()
            .expect("sphlab runs");
        let stderr = String::from_utf8_lossy(&status.stderr);
        assert!(status.status.success(), "{}: {stderr}", file.display());
        assert!(
            !stderr.contains(" error\n") || stderr.contains(", 0 error"),
            "{stderr}"
        );
        let name = std::fs::read_to_string(&file)
            .unwrap()
            .lines()
            .find_map(|l| {
                l.strip_prefix("name = ")
                    .map(|n| n.trim_matches('"').to_string())
            })
            .expect("a name line");
        let summary = std::fs::read_to_string(out.join(&name).join("summary.csv"))
            .unwrap_or_else(|e| panic!("{}: no summary: {e}", file.display()));
        assert!(
            !summary.contains(",error,"),
            "{}: a run ended in error:\n{summary}",
            file.display()
        );
        assert!(summary.contains(",true,"), "quick runs are marked quick");
    }
    let _ = std::fs::remove_dir_all(&out);
}
