//! The operation counts of the generated kernels, pinned: for every metric shipped in
//! `kernels/metrics/` and `examples/wormhole/metrics/`, every function `metricgen stats --json`
//! reports, its CSE'd `total` (prelude excluded) and its divisions, exactly. A count that goes
//! up fails (the optimiser gave back what it had won); one that goes down fails too, asking
//! for its pin to be lowered, so that the pins stay exact and the next regression shows. A
//! function or metric that appears without a pin, or a pin whose function or metric is gone,
//! fails. The message lists the table as it should read.
//!
//! For comparison, SymPy's `cse` needs 698 operations for the Kerr-Schild Christoffels, 193
//! for its Hamiltonian right-hand side, 9,531 for its Riemann components, and 146 for the
//! Boyer-Lindquist Christoffels.
use std::path::{Path, PathBuf};
use std::process::Command;

/// `(metric file relative to the workspace root, [(function, CSE'd total, divisions)])`, in
/// the order `metricgen stats` lists them.
const PINS: &[(&str, &[(&str, u64, u64)])] = &[
    (
        "kernels/metrics/kerr.metric",
        &[
            ("metric", 42, 3),
            ("inverse_metric", 42, 3),
            ("metric_derivatives", 264, 4),
            ("christoffel", 517, 6),
            ("geodesic_acceleration", 389, 3),
            ("hamiltonian_rhs", 126, 3),
            ("riemann", 2053, 10),
            ("geodesic_deviation", 2296, 6),
            ("is_captured", 4, 0),
            ("kerr_schild_term", 92, 4),
        ],
    ),
    (
        "kernels/metrics/kerr_bl.metric",
        &[
            ("metric", 27, 2),
            ("inverse_metric", 31, 3),
            ("metric_derivatives", 63, 2),
            ("christoffel", 109, 3),
            ("geodesic_acceleration", 133, 3),
            ("hamiltonian_rhs", 119, 3),
            ("riemann", 304, 3),
            ("geodesic_deviation", 455, 3),
            ("is_captured", 5, 0),
        ],
    ),
    (
        "kernels/metrics/kerr_moving.metric",
        &[
            ("metric", 87, 3),
            ("inverse_metric", 87, 3),
            ("metric_derivatives", 736, 3),
            ("christoffel", 989, 3),
            ("geodesic_acceleration", 884, 3),
            ("hamiltonian_rhs", 516, 3),
            ("riemann", 4014, 5),
            ("geodesic_deviation", 4263, 5),
            ("is_captured", 4, 0),
            ("kerr_schild_term", 463, 3),
        ],
    ),
    (
        "kernels/metrics/kerr_newman.metric",
        &[
            ("metric", 47, 3),
            ("inverse_metric", 47, 3),
            ("metric_derivatives", 250, 4),
            ("christoffel", 474, 4),
            ("geodesic_acceleration", 373, 4),
            ("hamiltonian_rhs", 124, 4),
            ("riemann", 2046, 4),
            ("geodesic_deviation", 2309, 4),
            ("is_captured", 6, 0),
            ("kerr_schild_term", 94, 5),
        ],
    ),
    (
        "kernels/metrics/kerr_orbit.metric",
        &[
            ("metric", 87, 3),
            ("inverse_metric", 96, 4),
            ("metric_derivatives", 791, 3),
            ("christoffel", 1162, 4),
            ("geodesic_acceleration", 998, 4),
            ("hamiltonian_rhs", 643, 4),
            ("riemann", 4762, 6),
            ("geodesic_deviation", 5053, 6),
            ("is_captured", 4, 0),
            ("kerr_schild_term", 510, 3),
        ],
    ),
    (
        "kernels/metrics/kerr_pair.metric",
        &[
            ("metric", 84, 6),
            ("inverse_metric", 154, 7),
            ("metric_derivatives", 555, 8),
            ("christoffel", 1080, 9),
            ("geodesic_acceleration", 799, 9),
            ("hamiltonian_rhs", 291, 9),
            ("riemann", 3831, 9),
            ("geodesic_deviation", 4080, 9),
            ("is_captured", 15, 0),
        ],
    ),
    (
        "kernels/metrics/kerr_tilted.metric",
        &[
            ("metric", 67, 3),
            ("inverse_metric", 67, 3),
            ("metric_derivatives", 347, 3),
            ("christoffel", 596, 3),
            ("geodesic_acceleration", 463, 3),
            ("hamiltonian_rhs", 251, 3),
            ("riemann", 2090, 5),
            ("geodesic_deviation", 2347, 5),
            ("is_captured", 4, 0),
            ("kerr_schild_term", 212, 3),
        ],
    ),
    (
        "kernels/metrics/minkowski.metric",
        &[
            ("metric", 0, 0),
            ("inverse_metric", 0, 0),
            ("metric_derivatives", 0, 0),
            ("christoffel", 0, 0),
            ("geodesic_acceleration", 0, 0),
            ("hamiltonian_rhs", 0, 0),
            ("riemann", 0, 0),
            ("geodesic_deviation", 0, 0),
        ],
    ),
    (
        "kernels/metrics/reissner_nordstrom.metric",
        &[
            ("metric", 12, 2),
            ("inverse_metric", 12, 3),
            ("metric_derivatives", 24, 2),
            ("christoffel", 19, 3),
            ("geodesic_acceleration", 45, 3),
            ("hamiltonian_rhs", 37, 3),
            ("riemann", 26, 2),
            ("geodesic_deviation", 85, 3),
            ("is_captured", 5, 0),
        ],
    ),
    (
        "kernels/metrics/schwarzschild.metric",
        &[
            ("metric", 8, 2),
            ("inverse_metric", 9, 3),
            ("metric_derivatives", 19, 2),
            ("christoffel", 15, 3),
            ("geodesic_acceleration", 41, 3),
            ("hamiltonian_rhs", 32, 3),
            ("riemann", 20, 3),
            ("geodesic_deviation", 75, 3),
            ("is_captured", 1, 0),
        ],
    ),
    (
        "kernels/metrics/schwarzschild_ks.metric",
        &[
            ("metric", 36, 2),
            ("inverse_metric", 42, 2),
            ("metric_derivatives", 106, 1),
            ("christoffel", 331, 2),
            ("geodesic_acceleration", 242, 5),
            ("hamiltonian_rhs", 88, 2),
            ("riemann", 583, 2),
            ("geodesic_deviation", 783, 2),
            ("is_captured", 7, 0),
            ("kerr_schild_term", 36, 1),
        ],
    ),
    (
        "kernels/metrics/schwarzschild_moving.metric",
        &[
            ("metric", 50, 0),
            ("inverse_metric", 50, 0),
            ("metric_derivatives", 436, 1),
            ("christoffel", 754, 1),
            ("geodesic_acceleration", 598, 1),
            ("hamiltonian_rhs", 252, 1),
            ("riemann", 2470, 1),
            ("geodesic_deviation", 2720, 1),
            ("is_captured", 1, 0),
            ("kerr_schild_term", 187, 1),
        ],
    ),
    (
        "kernels/metrics/schwarzschild_orbit.metric",
        &[
            ("metric", 50, 0),
            ("inverse_metric", 59, 1),
            ("metric_derivatives", 483, 1),
            ("christoffel", 844, 2),
            ("geodesic_acceleration", 687, 2),
            ("hamiltonian_rhs", 365, 2),
            ("riemann", 2942, 2),
            ("geodesic_deviation", 3185, 2),
            ("is_captured", 1, 0),
            ("kerr_schild_term", 234, 1),
        ],
    ),
    (
        "kernels/metrics/schwarzschild_pair.metric",
        &[
            ("metric", 76, 2),
            ("inverse_metric", 159, 3),
            ("metric_derivatives", 169, 2),
            ("christoffel", 514, 3),
            ("geodesic_acceleration", 410, 3),
            ("hamiltonian_rhs", 207, 3),
            ("riemann", 775, 3),
            ("geodesic_deviation", 1036, 3),
            ("is_captured", 27, 0),
        ],
    ),
    (
        "examples/wormhole/metrics/wormhole.metric",
        &[
            ("metric", 6, 0),
            ("inverse_metric", 7, 2),
            ("metric_derivatives", 12, 0),
            ("christoffel", 10, 2),
            ("geodesic_acceleration", 26, 2),
            ("hamiltonian_rhs", 22, 2),
            ("riemann", 10, 1),
            ("geodesic_deviation", 36, 2),
            ("escaped", 1, 0),
        ],
    ),
    (
        "examples/wormhole/metrics/wormhole_iso.metric",
        &[
            ("metric", 10, 1),
            ("inverse_metric", 11, 2),
            ("metric_derivatives", 16, 1),
            ("christoffel", 16, 2),
            ("geodesic_acceleration", 42, 2),
            ("hamiltonian_rhs", 31, 2),
            ("riemann", 62, 1),
            ("geodesic_deviation", 132, 2),
            ("escaped", 8, 0),
        ],
    ),
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shipped metric files, relative to the workspace root.
fn metric_files() -> Vec<String> {
    let mut files = Vec::new();
    for dir in ["kernels/metrics", "examples/wormhole/metrics"] {
        let mut here: Vec<String> = std::fs::read_dir(root().join(dir))
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".metric"))
            .map(|n| format!("{dir}/{n}"))
            .collect();
        here.sort();
        files.extend(here);
    }
    files
}

/// `(function, CSE'd total, divisions)` for every function `metricgen stats FILE --json`
/// reports.
fn stats(file: &str) -> Vec<(String, u64, u64)> {
    let out = Command::new(env!("CARGO_BIN_EXE_metricgen"))
        .arg("stats")
        .arg(root().join(file))
        .arg("--json")
        .output()
        .expect("run metricgen");
    assert!(
        out.status.success(),
        "metricgen stats {file} --json: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("metricgen stats {file} --json: {e}"));
    let count = |f: &serde_json::Value, key: &str| {
        f["cse"][key]
            .as_u64()
            .unwrap_or_else(|| panic!("{file}: no cse.{key} in {f}"))
    };
    v["functions"]
        .as_array()
        .unwrap_or_else(|| panic!("{file}: no functions in {v}"))
        .iter()
        .map(|f| {
            let name = f["name"].as_str().expect("function name").to_string();
            (name, count(f, "total"), count(f, "div"))
        })
        .collect()
}

#[test]
fn operation_counts_match_their_pins() {
    let files = metric_files();
    assert!(files.len() >= 9, "metric files: {files:?}");
    let mut problems = Vec::new();
    let mut table = String::new();
    for file in &files {
        let got = stats(file);
        let pins = PINS.iter().find(|(f, _)| f == file).map(|(_, p)| *p);
        if pins.is_none() {
            problems.push(format!("{file}: no pins; add its table below"));
        }
        let pins = pins.unwrap_or(&[]);
        table += &format!("    (\n        \"{file}\",\n        &[\n");
        for (name, total, div) in &got {
            table += &format!("            (\"{name}\", {total}, {div}),\n");
            let Some(&(_, pin_total, pin_div)) = pins.iter().find(|(n, _, _)| n == name) else {
                problems.push(format!(
                    "{file} {name}: no pin; add (\"{name}\", {total}, {div})"
                ));
                continue;
            };
            for (what, n, pin) in [("total", *total, pin_total), ("div", *div, pin_div)] {
                if n > pin {
                    problems.push(format!(
                        "{file} {name}: {what} {n}, more than its pin {pin}"
                    ));
                } else if n < pin {
                    problems.push(format!(
                        "{file} {name}: {what} {n}, below its pin {pin}: lower the pin for {file} {name} {what} to {n}"
                    ));
                }
            }
        }
        table += "        ],\n    ),\n";
        for (name, _, _) in pins {
            if !got.iter().any(|(n, _, _)| n == name) {
                problems.push(format!(
                    "{file} {name}: pinned, but metricgen emits no such function; remove its pin"
                ));
            }
        }
    }
    for (file, _) in PINS {
        if !files.iter().any(|f| f == file) {
            problems.push(format!(
                "{file}: pinned, but no such metric file; remove its pins"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "{}\n\nPINS as it should read:\n{table}",
        problems.join("\n")
    );
}
