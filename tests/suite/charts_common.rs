//! Helpers shared by the tests of the Python analysis scripts (`analysis.rs`,
//! `validation_charts.rs`): scratch folders, the Python check, and reading the SVG structure
//! contract of analysis/README.md (one `<g id="series:<label>">` per series).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The command that installs the scripts' dependencies.
pub const INSTALL_HINT: &str = "pip install -r analysis/requirements.txt";

/// A fresh scratch folder, unique per process, script and test.
pub fn scratch_dir(script: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab-{script}-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("create scratch folder");
    dir
}

/// Fail (never skip) with the install command when python3, numpy or matplotlib lack.
pub fn require_python() {
    let probe = Command::new("python3")
        .args(["-c", "import numpy, matplotlib, tomllib"])
        .output();
    match probe {
        Ok(out) if out.status.success() => {}
        Ok(out) => panic!(
            "python3 cannot import numpy/matplotlib/tomllib ({}); run `{INSTALL_HINT}` \
             (Python >= 3.11)",
            String::from_utf8_lossy(&out.stderr).trim()
        ),
        Err(err) => {
            panic!("cannot run python3 ({err}); install Python >= 3.11 and run `{INSTALL_HINT}`")
        }
    }
}

/// Assert that `<stem>.svg` and `<stem>.png` exist and look like SVG and PNG files.
pub fn assert_chart(analysis: &Path, stem: &str) {
    let svg = fs::read_to_string(analysis.join(format!("{stem}.svg")))
        .unwrap_or_else(|e| panic!("{stem}.svg missing: {e}"));
    assert!(svg.contains("<svg"), "{stem}.svg is not an SVG");
    let png = fs::read(analysis.join(format!("{stem}.png")))
        .unwrap_or_else(|e| panic!("{stem}.png missing: {e}"));
    assert!(png.starts_with(b"\x89PNG"), "{stem}.png is not a PNG");
}

/// The text from an opening `<g ` tag at the start of `s` to its matching `</g>`.
pub fn group_text(s: &str) -> &str {
    let mut depth = 0usize;
    let mut i = 0;
    loop {
        let open = s[i..].find("<g ").map(|p| p + i);
        let close = s[i..]
            .find("</g>")
            .map(|p| p + i)
            .expect("unclosed <g> in SVG");
        match open {
            Some(o) if o < close => {
                depth += 1;
                i = o + 3;
            }
            _ => {
                depth -= 1;
                i = close + 4;
                if depth == 0 {
                    return &s[..i];
                }
            }
        }
    }
}

/// `text` without its `<defs>...</defs>` blocks (marker shapes, not data points).
pub fn without_defs(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("<defs>") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("</defs>").expect("unclosed <defs>") + start;
        rest = &rest[end + "</defs>".len()..];
    }
    out.push_str(rest);
    out
}

/// Asserts that a script run ended with exit code 2 and an error naming every one of
/// `words`, without a Python traceback.
pub fn assert_script_error(out: &Output, words: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr:\n{stderr}");
    for word in words {
        assert!(
            stderr.contains(word),
            "error should name '{word}':\n{stderr}"
        );
    }
    assert!(
        !stderr.contains("Traceback"),
        "no traceback expected:\n{stderr}"
    );
}
