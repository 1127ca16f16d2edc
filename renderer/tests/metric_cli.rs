//! `render` with a `[metric]` scene: the metric file compiled at run time, its name in the
//! summary, and an error in the file printed as `metricgen` prints it (`file:line:col`, the
//! line, a caret), exit status 1 and nothing written.

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_render");

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("renderer-metric-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SMALL: &str =
    "[image]\nwidth = 8\nheight = 6\nfov_deg = 60.0\n[camera]\nposition = [20.0, 0.0, 2.0]\n";

#[test]
fn renders_a_metric_file_and_names_it_in_the_summary() {
    let dir = tempdir("ok");
    let metric =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../kernels/metrics/kerr.metric");
    std::fs::copy(metric, dir.join("spinning.metric")).unwrap();
    let scene = format!(
        "[metric]\nfile = \"spinning.metric\"\nparameters = {{ M = 1.0, a = 0.7 }}\n{SMALL}"
    );
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    // From another folder: the file is found beside the scene.
    let out = Command::new(BIN)
        .current_dir(std::env::temp_dir())
        .arg(dir.join("scene.toml"))
        .arg("-o")
        .arg(dir.join("out.png"))
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .arg("--quiet")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"metric\": \"kerr\""), "{summary}");
    assert!(summary.contains("\"jit:kerr\""), "{summary}");
    assert!(dir.join("out.png").exists());
}

#[test]
fn an_error_in_the_metric_file_is_located_with_a_caret() {
    let dir = tempdir("syntax");
    std::fs::write(
        dir.join("bad.metric"),
        "metric bad\ncoordinates t x y z\nlet r = sqrt(x^2 + y^2 +)\ng_ab = eta_ab\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        format!("[metric]\nfile = \"bad.metric\"\n{SMALL}"),
    )
    .unwrap();
    let out = Command::new(BIN)
        .arg(dir.join("scene.toml"))
        .arg("-o")
        .arg(dir.join("out.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!dir.join("out.png").exists(), "nothing is written");
    let lines: Vec<&str> = stderr.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("bad.metric:3:") && l.contains(": error: "))
        .unwrap_or_else(|| panic!("no located error in:\n{stderr}"));
    let col: usize = lines[at]["bad.metric:3:".len()..]
        .split(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(lines[at + 1], "let r = sqrt(x^2 + y^2 +)", "{stderr}");
    assert_eq!(lines[at + 2].find('^'), Some(col - 1), "{stderr}");
}
