//! Writes `.rrd` recordings with [`RerunSink`] and reads them back with the `rerun` CLI
//! (`pip install rerun-sdk==0.36.3`): `rerun rrd verify` must accept them (footer included)
//! and `rerun rrd print` must show the expected entities, timelines and number of frames.

use std::path::{Path, PathBuf};

use crate::harness::rerun as run_cli;
use sphlab::output::rerun::{Colouring, FrameKind, KindStyle, RerunSink, Target};

/// One chunk summary line of `rerun rrd print -v`, e.g.
/// `Chunk(chunk_…) with 7 rows (1.5 KiB) - /particles/light - data columns: [/particles/light@Points2D:positions …]`.
struct ChunkLine {
    rows: usize,
    entity: String,
    columns: String,
}

fn chunk_lines(print: &str) -> Vec<ChunkLine> {
    print
        .lines()
        .filter(|line| line.starts_with("Chunk("))
        .map(|line| {
            let (_, rest) = line.split_once(" with ").expect("chunk line has ` with `");
            let (rows, rest) = rest.split_once(" rows").expect("chunk line has ` rows`");
            let mut parts = rest.splitn(3, " - ");
            parts.next();
            ChunkLine {
                rows: rows.parse().expect("row count is a number"),
                entity: parts.next().expect("chunk line has an entity").to_owned(),
                columns: parts.next().unwrap_or("").to_owned(),
            }
        })
        .collect()
}

/// Rows holding `component` at `entity`, summed over chunks. Each `log` call is one row; the
/// batcher may group rows into any number of chunks (depending on timing), so rows, not chunks,
/// count frames.
fn rows_with(chunks: &[ChunkLine], entity: &str, component: &str) -> usize {
    chunks
        .iter()
        .filter(|c| c.entity == entity && c.columns.contains(component))
        .map(|c| c.rows)
        .sum()
}

/// A fresh directory under the system temp dir, unique per process and test.
fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab-rerun-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("creating the scratch dir");
    dir
}

fn kinds() -> Vec<KindStyle> {
    vec![
        KindStyle {
            name: "light".into(),
            class_id: 1,
            color: [70, 150, 255, 255],
        },
        KindStyle {
            name: "heavy".into(),
            class_id: 2,
            color: [220, 90, 40, 255],
        },
    ]
}

const DIAGNOSTICS: [&str; 3] = ["kinetic_energy", "max_density_error", "mass"];

fn open(path: &Path, colouring: Colouring) -> RerunSink {
    open_dim(path, colouring, 2)
}

fn open_dim(path: &Path, colouring: Colouring, dim: usize) -> RerunSink {
    RerunSink::create(
        "sphlab_test",
        "rerun-files-test",
        &Target::File(path.to_owned()),
        "[scene]\nname = \"test\"\n",
        &kinds(),
        &DIAGNOSTICS,
        colouring,
        dim,
    )
    .expect("creating the sink")
}

/// Logs frame `n`: the light kind moves, heavy values cover the colour range.
fn log_step(sink: &RerunSink, n: u64) {
    let y = n as f32 * 0.01;
    let light = [[0.1, 0.5 - y], [0.2, 0.5 - y], [0.3, 0.5 - y]];
    let heavy = [[0.1, 0.1], [0.2, 0.1]];
    let light_values = [1000.0, 1001.0, f32::NAN];
    let heavy_values = [990.0, 1010.0];
    let frames = [
        FrameKind {
            positions: &light,
            values: Some(&light_values),
        },
        FrameKind {
            positions: &heavy,
            values: n.is_multiple_of(2).then_some(&heavy_values[..]),
        },
    ];
    let time = n as f64 * 1e-3;
    sink.log_frame(n * 10, time, &frames, 0.01, (990.0, 1010.0))
        .expect("logging a frame");
    let density_error = if n == 3 { f64::NAN } else { 0.01 };
    sink.log_diagnostics(
        n * 10,
        time,
        &[
            ("kinetic_energy", n as f64),
            ("max_density_error", density_error),
            ("mass", 1.0),
        ],
    )
    .expect("logging diagnostics");
}

#[test]
fn recording_verifies_and_holds_entities_and_frames() {
    const FRAMES: u64 = 7;
    let dir = scratch_dir("full");
    let path = dir.join("run.rrd");
    let sink = open(&path, Colouring::Density);
    sink.log_boundary(&[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]], 0.01)
        .expect("logging the boundary");
    for n in 0..FRAMES {
        log_step(&sink, n);
    }
    sink.close().expect("closing the sink");

    run_cli(&["rrd", "verify"], &path);
    let chunks = chunk_lines(&run_cli(&["rrd", "print", "-v"], &path));
    for entity in [
        "/particles",
        "/particles/light",
        "/particles/heavy",
        "/boundary",
        "/config",
        "/diagnostics/kinetic_energy",
        "/diagnostics/max_density_error",
        "/diagnostics/mass",
    ] {
        assert!(
            chunks.iter().any(|c| c.entity == entity),
            "no chunk at {entity} in {}",
            path.display()
        );
    }
    let frames = FRAMES as usize;
    for entity in ["/particles/light", "/particles/heavy"] {
        assert_eq!(
            rows_with(&chunks, entity, "Points2D:positions"),
            frames,
            "{entity}"
        );
    }
    assert_eq!(rows_with(&chunks, "/boundary", "Points2D:positions"), 1);
    assert_eq!(
        rows_with(&chunks, "/diagnostics/kinetic_energy", "Scalars:scalars"),
        frames
    );
    // The NaN at frame 3 is skipped.
    assert_eq!(
        rows_with(&chunks, "/diagnostics/max_density_error", "Scalars:scalars"),
        frames - 1
    );
    assert_eq!(
        rows_with(&chunks, "/diagnostics/mass", "SeriesLines:names"),
        1
    );

    // The frames carry the two timelines and no wall-clock time.
    let header = run_cli(
        &["rrd", "print", "-vv", "--entity", "/particles/light"],
        &path,
    );
    assert!(header.contains("index_name: step"), "{header}");
    assert!(header.contains("index_name: sim_time"), "{header}");
    assert!(!header.contains("log_time"), "{header}");

    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn interrupted_recording_still_verifies() {
    const FRAMES: u64 = 3;
    let dir = scratch_dir("interrupted");
    let path = dir.join("run.rrd");
    let writer = path.clone();
    // The run panics after three frames without calling `close`; unwinding drops the sink.
    let result = std::thread::spawn(move || {
        let sink = open(&writer, Colouring::Kind);
        for n in 0..FRAMES {
            log_step(&sink, n);
        }
        panic!("simulated interruption");
    })
    .join();
    assert!(result.is_err(), "the writer thread should have panicked");

    run_cli(&["rrd", "verify"], &path);
    let chunks = chunk_lines(&run_cli(&["rrd", "print", "-v"], &path));
    assert_eq!(
        rows_with(&chunks, "/particles/light", "Points2D:positions"),
        FRAMES as usize
    );

    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_3d_recording_holds_points3d_with_y_up_and_refuses_2d_points() {
    const FRAMES: u64 = 4;
    let dir = scratch_dir("three-d");
    let path = dir.join("run.rrd");
    let sink = open_dim(&path, Colouring::Kind, 3);
    sink.log_boundary(&[[0.0, 0.0, 0.0], [0.5, 0.0, 0.1]], 0.01)
        .expect("logging the boundary");
    assert!(
        sink.log_boundary(&[[0.0, 0.0]], 0.01).is_err(),
        "2-D points in a 3-D recording"
    );
    for n in 0..FRAMES {
        let y = 0.5 - n as f32 * 0.01;
        let light = [[0.1, y, 0.2], [0.2, y, 0.3]];
        let heavy = [[0.1, 0.1, 0.1]];
        let frames = [
            FrameKind {
                positions: &light,
                values: None,
            },
            FrameKind {
                positions: &heavy,
                values: None,
            },
        ];
        sink.log_frame(n, n as f64 * 1e-3, &frames, 0.01, (0.0, 1.0))
            .expect("logging a frame");
    }
    sink.close().expect("closing the sink");

    run_cli(&["rrd", "verify"], &path);
    let chunks = chunk_lines(&run_cli(&["rrd", "print", "-v"], &path));
    for entity in ["/particles/light", "/particles/heavy"] {
        assert_eq!(
            rows_with(&chunks, entity, "Points3D:positions"),
            FRAMES as usize,
            "{entity}"
        );
        assert_eq!(rows_with(&chunks, entity, "Points2D:positions"), 0);
    }
    assert_eq!(rows_with(&chunks, "/boundary", "Points3D:positions"), 1);
    assert_eq!(rows_with(&chunks, "/", "ViewCoordinates:xyz"), 1);
    assert_eq!(
        rows_with(&chunks, "/particles", "Transform3D"),
        0,
        "no y flip"
    );

    std::fs::remove_dir_all(&dir).ok();
}
