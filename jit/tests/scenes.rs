//! `[metric]` scenes through the renderer: a run-time Kerr against the built-in kernel, the
//! error messages, and a metric the project does not ship (Reissner-Nordström in Kerr-Schild
//! coordinates) against the exact size of its shadow.

use renderer::runtime_metric::MetricSettings;
use renderer::{render_scene, Fate, RenderOptions, RenderOutput, Scene, SceneError, Sky};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh folder for one test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("metric-jit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn render(scene: &Scene) -> Result<RenderOutput, SceneError> {
    render_scene(scene, &Sky::Procedural, &RenderOptions::default())
}

/// A scene file in `dir` with `body`, loaded as `render` loads it.
fn scene_file(dir: &Path, body: &str) -> Result<Scene, SceneError> {
    let path = dir.join("scene.toml");
    std::fs::write(&path, body).unwrap();
    Scene::from_file(&path)
}

const SMALL: &str = "[image]\nwidth = 40\nheight = 40\nfov_deg = 60\n";

#[test]
fn runtime_kerr_renders_the_built_in_kerr_ray_map() {
    let mut builtin = Scene::builtin();
    builtin.image.width = 48;
    builtin.image.height = 48;
    let want = render(&builtin).unwrap();
    assert_eq!(want.summary.kernels, ["kerr"]);

    // The same camera, with kernels/metrics/kerr.metric beside the scene file, named relative
    // to it.
    let dir = scratch("kerr");
    std::fs::copy(
        repo().join("kernels/metrics/kerr.metric"),
        dir.join("kerr.metric"),
    )
    .unwrap();
    let p = builtin.camera.position;
    let body = format!(
        "[metric]\nfile = \"kerr.metric\"\nparameters = {{ M = 1, a = 0.9 }}\n\
         [image]\nwidth = 48\nheight = 48\nfov_deg = 60\n\
         [camera]\nposition = [{:?}, {:?}, {:?}]\n",
        p[0], p[1], p[2]
    );
    let scene = scene_file(&dir, &body).unwrap();
    assert_eq!(scene.camera, builtin.camera);
    let got = render(&scene).unwrap();
    assert_eq!(got.summary.kernels, ["jit:kerr"]);
    assert_eq!(got.summary.metric.as_deref(), Some("kerr"));

    let mut worst = 0.0f64;
    for (i, (a, b)) in got.rays.iter().zip(&want.rays).enumerate() {
        assert_eq!(a.fate, b.fate, "pixel {i}");
        assert_eq!(a.steps, b.steps, "pixel {i}");
        if let (Some(da), Some(db)) = (a.direction, b.direction) {
            for c in 0..3 {
                worst = worst.max((da[c] - db[c]).abs());
            }
        }
    }
    assert!(worst <= 1e-9, "sky directions differ by {worst:e}");
    assert_eq!(got.image, want.image);
    assert!(want.summary.captured > 0 && want.summary.escaped > 0);
    eprintln!("run-time Kerr vs built-in: fates identical, directions differ by at most {worst:e}");
}

#[test]
fn a_shipped_metric_by_bare_name_from_any_folder() {
    let dir = scratch("bare");
    let body = format!(
        "[metric]\nfile = \"kerr_newman\"\nparameters = {{ M = 1.0, a = 0.5, Q = 0.5 }}\n{SMALL}\
         [camera]\nposition = [25.0, 0.0, 2.0]\n"
    );
    let scene = scene_file(&dir, &body).unwrap();
    let out = render(&scene).unwrap();
    assert_eq!(out.summary.kernels, ["jit:kerr_newman"]);
    assert_eq!(out.summary.metric.as_deref(), Some("kerr_newman"));
    assert!(out.summary.captured > 0 && out.summary.escaped > 0);
    assert_eq!(out.summary.nan + out.summary.undecided, 0);
    // As `render --summary` writes it.
    let json = serde_json::to_string(&out.summary).unwrap();
    assert!(json.contains("\"metric\":\"kerr_newman\""), "{json}");
}

#[test]
fn a_syntax_error_is_located_with_a_caret() {
    let dir = scratch("syntax");
    std::fs::write(
        dir.join("bad.metric"),
        "metric bad\ncoordinates t x y z\nlet r = sqrt(x^2 + y^2 +)\ng_ab = eta_ab\n",
    )
    .unwrap();
    let scene = scene_file(&dir, &format!("[metric]\nfile = \"bad.metric\"\n{SMALL}")).unwrap();
    let e = render(&scene).unwrap_err().to_string();
    let lines: Vec<&str> = e.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("bad.metric:3:"))
        .unwrap_or_else(|| panic!("no `bad.metric:3:col` line in:\n{e}"));
    assert!(lines[at].contains(": error: "), "{e}");
    assert_eq!(lines[at + 1], "let r = sqrt(x^2 + y^2 +)", "{e}");
    let col: usize = lines[at]["bad.metric:3:".len()..]
        .split(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let caret = lines[at + 2];
    assert_eq!(caret.find('^'), Some(col - 1), "{e}");
    // What metricgen prints for the same file: the same located block.
    let src = std::fs::read_to_string(dir.join("bad.metric")).unwrap();
    let errs = match cas::load(&src) {
        Err(errs) => errs,
        Ok(_) => panic!("the file has a syntax error"),
    };
    let metricgen = cas::lower::render_errors(&errs, "bad.metric", &src);
    assert!(e.ends_with(&metricgen), "{e}\n---\n{metricgen}");
}

#[test]
fn parameters_are_checked_by_name() {
    let dir = scratch("params");
    let with = |params: &str| {
        let body = format!("[metric]\nfile = \"kerr\"\nparameters = {{ {params} }}\n{SMALL}");
        render(&scene_file(&dir, &body).unwrap())
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let missing = with("M = 1.0");
    assert!(
        missing.contains("missing parameter `a`") && missing.contains("`M`, `a`"),
        "{missing}"
    );
    let unknown = with("M = 1.0, a = 0.5, Q = 0.1");
    assert!(
        unknown.contains("unknown parameter `Q`") && unknown.contains("`M`, `a`"),
        "{unknown}"
    );
    let nan = with("M = nan, a = 0.5");
    assert!(
        nan.contains("parameter `M`") && nan.contains("finite"),
        "{nan}"
    );
}

#[test]
fn metric_and_black_holes_together_are_an_error() {
    let dir = scratch("both");
    let body = format!("[metric]\nfile = \"kerr\"\nparameters = {{ M = 1, a = 0 }}\n[[black_hole]]\nmass = 1\n{SMALL}");
    let e = scene_file(&dir, &body).unwrap_err().to_string();
    assert!(e.contains("`metric`") && e.contains("not both"), "{e}");
}

#[test]
fn a_missing_metric_file_and_a_function_without_form_are_errors() {
    let dir = scratch("missing");
    let body = format!("[metric]\nfile = \"nowhere.metric\"\n{SMALL}");
    let e = render(&scene_file(&dir, &body).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("nowhere.metric") && e.contains("cannot read"),
        "{e}"
    );

    std::fs::write(
        dir.join("opaque.metric"),
        "metric opaque\ncoordinates t r theta phi\nchart spherical\nfunction b(r)\n\
         g[t,t] = -1\ng[r,r] = 1\ng[theta,theta] = b^2 + r^2\ng[phi,phi] = (b^2 + r^2) sin(theta)^2\n",
    )
    .unwrap();
    let body = format!(
        "[metric]\nfile = \"opaque.metric\"\n{SMALL}[camera]\nposition = [10.0, 1.0, 0.0]\n"
    );
    let e = render(&scene_file(&dir, &body).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no explicit form") && e.contains("opaque.metric:4:"),
        "{e}"
    );
}

/// The angle of pixel `i` of a one-row pinhole image from the image centre, in radians.
fn pixel_angle(scene: &Scene, i: u32) -> f64 {
    let d = renderer::pixel_direction(&scene.image, i, 0);
    d[0].clamp(-1.0, 1.0).acos()
}

/// The shadow's angular radius in one row through its centre: between the angle of the
/// outermost captured pixel and that of the innermost escaped one beyond it.
fn shadow_radius(scene: &Scene, out: &RenderOutput) -> (f64, f64) {
    let w = scene.image.width;
    let mid = w / 2;
    assert_eq!(
        out.ray(mid, 0).fate,
        Fate::Captured,
        "the centre is in the shadow"
    );
    let mut i = mid;
    while i + 1 < w && out.ray(i + 1, 0).fate == Fate::Captured {
        i += 1;
    }
    assert!(i + 1 < w, "the shadow fits in the row");
    (pixel_angle(scene, i), pixel_angle(scene, i + 1))
}

#[test]
fn reissner_nordstrom_shadow_has_its_exact_size() {
    // A static camera at r = 20 M in the equatorial plane looks at the hole.
    let file = repo().join("examples/charged/reissner_nordstrom_ks.metric");
    let (m, r_o) = (1.0f64, 20.0f64);
    let mut sizes = Vec::new();
    for q in [0.0f64, 0.8] {
        let mut scene = Scene::default();
        scene.image.width = 161;
        scene.image.height = 1;
        scene.image.fov_deg = 32.0;
        scene.camera.position = [r_o, 0.0, 0.0];
        scene.metric = Some(MetricSettings {
            file: file.clone(),
            parameters: [("M".to_owned(), m), ("Q".to_owned(), q)]
                .into_iter()
                .collect(),
        });
        let out = render(&scene).unwrap();
        assert_eq!(out.summary.kernels, ["jit:reissner_nordstrom_ks"]);
        // The photon sphere r_ph = (3M + sqrt(9M² − 8Q²))/2 and the critical impact parameter
        // b = r_ph / sqrt(f(r_ph)); a static observer at r_o sees the shadow's edge at
        // sin α = b sqrt(f(r_o)) / r_o, f = 1 − 2M/r + Q²/r².
        let f = |r: f64| 1.0 - 2.0 * m / r + q * q / (r * r);
        let r_ph = (3.0 * m + (9.0 * m * m - 8.0 * q * q).sqrt()) / 2.0;
        let b = r_ph / f(r_ph).sqrt();
        let alpha = (b * f(r_o).sqrt() / r_o).asin();
        let (inside, outside) = shadow_radius(&scene, &out);
        assert!(
            inside <= alpha && alpha <= outside,
            "Q = {q}: exact shadow radius {:.4} deg, rendered between {:.4} and {:.4} deg",
            alpha.to_degrees(),
            inside.to_degrees(),
            outside.to_degrees()
        );
        sizes.push((
            q,
            alpha.to_degrees(),
            inside.to_degrees(),
            outside.to_degrees(),
        ));
    }
    // The charge shrinks the shadow by far more than a pixel.
    assert!(sizes[1].3 < sizes[0].2, "{sizes:?}");
    eprintln!("(Q, exact shadow radius, rendered between) in degrees: {sizes:?}");
}
