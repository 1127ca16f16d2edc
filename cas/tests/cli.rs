//! The `metricgen` command: evaluation output and located errors on bad input.
use std::io::Write;
use std::process::Command;

fn metricgen(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_metricgen"))
        .args(args)
        .output()
        .expect("run metricgen");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn kerr() -> String {
    format!(
        "{}/../kernels/metrics/kerr.metric",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn eval_prints_json_with_every_component() {
    let (ok, out, err) = metricgen(&[
        "eval",
        &kerr(),
        "--at",
        "0,3,4,5",
        "--set",
        "M=1",
        "--set",
        "a=0.9",
        "--quantity",
        "christoffel",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["quantity"], "christoffel");
    let g = &v["value"];
    assert_eq!(g.as_array().unwrap().len(), 4);
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                assert_eq!(g[a][b][c], g[a][c][b], "Γ^{a}_{b}{c} symmetric");
            }
        }
    }
    let (ok, out, _) = metricgen(&[
        "eval",
        &kerr(),
        "--at",
        "0,3,4,5",
        "--set",
        "M=1",
        "--set",
        "a=0.9",
        "--quantity",
        "riemann",
        "--json",
    ]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let r = &v["value"];
    // Antisymmetry in the last pair, reconstructed from the independent components.
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let x = r[a][b][c][d].as_f64().unwrap();
                    let y = r[a][b][d][c].as_f64().unwrap();
                    assert!((x + y).abs() <= 1e-14 * (1.0 + x.abs()));
                }
            }
        }
    }
}

fn write_temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("metricgen-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::File::create(&p)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    p
}

#[test]
fn bad_metric_gives_located_error_and_nonzero_exit() {
    let cases = [
        (
            "unknown.metric",
            "metric m\ncoordinates t r\nparameters M\ng[t,t] = -(1 - 2 M / rr)\ng[r,r] = 1\n",
            "unknown.metric:4:22",
            "unknown name `rr`",
        ),
        (
            "coord.metric",
            "metric m\ncoordinates t r\ng[t,q] = 1\n",
            "coord.metric:3:5",
            "unknown coordinate `q`",
        ),
        (
            "syntax.metric",
            "metric m\ncoordinates t r\ng[t,t] = (1 +\n",
            "syntax.metric:3:",
            "error",
        ),
        (
            "twice.metric",
            "metric m\ncoordinates t r\ng[t,t] = -1\ng[t,t] = -2\ng[r,r] = 1\n",
            "twice.metric:4:1",
            "given twice",
        ),
        (
            "degenerate.metric",
            "metric m\ncoordinates t r\ng[t,t] = 1\ng[t,r] = 1\ng[r,r] = 1\n",
            "degenerate.metric:",
            "degenerate",
        ),
        (
            "chart.metric",
            "metric m\ncoordinates t r\nchart spherical\ng[t,t] = -1\ng[r,r] = 1\n",
            "chart.metric:3:7",
            "`chart spherical` needs 4 coordinates",
        ),
        (
            "index.metric",
            "metric m\ncoordinates t x\nlet l_a = [1, 1]\ng_ab = eta_ab + l_a l_a\n",
            "index.metric:4:",
            "index",
        ),
    ];
    for (name, text, loc, msg) in cases {
        let p = write_temp(name, text);
        let (ok, out, err) = metricgen(&[
            "eval",
            p.to_str().unwrap(),
            "--at",
            "0,3",
            "--quantity",
            "metric",
            "--json",
        ]);
        assert!(!ok, "{name} should fail");
        assert!(out.is_empty(), "{name}: nothing on stdout, got {out}");
        assert!(
            err.contains(loc),
            "{name}: expected location {loc} in:\n{err}"
        );
        assert!(err.contains(msg), "{name}: expected `{msg}` in:\n{err}");
        assert!(err.contains('^'), "{name}: expected a caret in:\n{err}");
        assert!(!err.contains("panicked"), "{name}: panicked:\n{err}");
    }
    let (ok, _, err) = metricgen(&[
        "eval",
        "/nonexistent/file.metric",
        "--at",
        "0",
        "--quantity",
        "metric",
    ]);
    assert!(!ok && err.contains("cannot read"), "{err}");
}

fn schwarzschild() -> String {
    format!(
        "{}/../kernels/metrics/schwarzschild.metric",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn eval_schwarzschild(extra: &[&str]) -> (bool, String, String) {
    let file = schwarzschild();
    let mut args = vec!["eval", file.as_str()];
    args.extend_from_slice(extra);
    metricgen(&args)
}

#[test]
fn eval_refuses_components_that_are_not_finite_and_names_them() {
    // On the axis θ = 0 of the spherical chart Γ^θ_φφ is finite but Γ^φ_θφ = cot θ is not.
    let at = [
        "--at",
        "0,3,0,0",
        "--set",
        "M=1",
        "--quantity",
        "christoffel",
        "--json",
    ];
    let (ok, out, err) = eval_schwarzschild(&at);
    assert!(!ok, "{out}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("not finite") && err.contains("christoffel[3][2][3] = inf"),
        "{err}"
    );
    assert!(err.contains("--allow-nonfinite"), "{err}");
    // With the flag they are printed as documented strings, the rest as numbers.
    let mut flagged = at.to_vec();
    flagged.push("--allow-nonfinite");
    let (ok, out, err) = eval_schwarzschild(&flagged);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["value"][3][2][3], serde_json::json!("inf"));
    assert_eq!(v["value"][2][1][2].as_f64(), Some(1.0 / 3.0));
    // At the centre the Kretschmann scalar is not finite.
    let (ok, _, err) = eval_schwarzschild(&[
        "--at",
        "0,0,1,0",
        "--set",
        "M=1",
        "--quantity",
        "kretschmann",
    ]);
    assert!(!ok && err.contains("kretschmann = "), "{err}");
}

#[test]
fn eval_refuses_repeated_unknown_and_non_finite_inputs() {
    let run = |extra: &[&str]| {
        let mut args = vec!["--quantity", "metric", "--json"];
        args.extend_from_slice(extra);
        eval_schwarzschild(&args)
    };
    let (ok, _, err) = run(&["--at", "0,3,1,0", "--set", "M=1", "--set", "M=2"]);
    assert!(!ok && err.contains("`M` is already set to 1"), "{err}");
    let (ok, _, err) = run(&["--at", "0,3,1,0", "--set", "Q=1"]);
    assert!(
        !ok && err.contains("no parameter `Q`") && err.contains("its parameters are M"),
        "{err}"
    );
    let (ok, _, err) = run(&["--at", "nan,3,1,0", "--set", "M=1"]);
    assert!(!ok && err.contains("`nan` is not a finite number"), "{err}");
    let (ok, _, err) = run(&["--at", "0,3,1,0", "--set", "M=inf"]);
    assert!(!ok && err.contains("`inf` is not a finite number"), "{err}");
    let (ok, out, err) = run(&["--at", "0,3,1,0", "--set", "M=1"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["value"][0][0].as_f64(), Some(-(1.0 - 2.0 / 3.0)));
}

/// A function with no explicit form: kernels and `eval` are errors at its declaration,
/// `stats` counts its values as inputs.
#[test]
fn opaque_functions_are_located_errors_where_a_number_is_needed() {
    let path = write_temp(
        "opaque.metric",
        "metric m\ncoordinates t r theta phi\nfunction f(r)\ng[t,t] = -f\ng[r,r] = 1/f\n\
         g[theta,theta] = r^2\ng[phi,phi] = r^2 sin(theta)^2\n",
    );
    let file = path.to_str().unwrap();
    let (ok, _, err) = metricgen(&[file]);
    assert!(!ok);
    assert!(
        err.starts_with("opaque.metric:3:10: error: `f` is a function with no explicit form"),
        "{err}"
    );
    assert!(
        err.contains("`f_drr` (needed by `riemann`, `geodesic_deviation`)"),
        "{err}"
    );
    let (ok, _, err) = metricgen(&["eval", file, "--quantity", "christoffel", "--at", "0,3,1,0"]);
    assert!(!ok);
    assert!(err.starts_with("opaque.metric:3:10: error: `f"), "{err}");
    assert!(err.contains("function f(r)\n         ^"), "{err}");
    let (ok, out, err) = metricgen(&["stats", file]);
    assert!(ok, "{err}");
    assert!(out.contains("christoffel"), "{out}");
}
