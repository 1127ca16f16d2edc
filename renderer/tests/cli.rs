//! The `render` binary: outputs on success, and on every invalid scene or unusable output path
//! an error naming the field or the path, exit status 1 and no file written.

use renderer::npy;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_render");

/// A fresh, empty directory for one test case.
fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("renderer-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const SMALL: &str = r#"
[image]
width = 6
height = 4
fov_deg = 60.0
[camera]
position = [20.0, 0.0, 2.0]
[[black_hole]]
mass = 1.0
spin = 0.9
[effects]
redshift = true
"#;

#[test]
fn renders_all_outputs() {
    let dir = tempdir("ok");
    std::fs::write(dir.join("scene.toml"), SMALL).unwrap();
    let out = Command::new(BIN)
        .arg(dir.join("scene.toml"))
        .arg("-o")
        .arg(dir.join("out.png"))
        .arg("--raymap")
        .arg(dir.join("map.npy"))
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("24 rays"),
        "the summary line goes to stderr: {stderr}"
    );
    assert!(out.stdout.is_empty());
    assert_eq!(
        files_in(&dir),
        ["map.npy", "out.png", "scene.toml", "summary.json"],
        "no temporary files left"
    );

    let img = image::open(dir.join("out.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (6, 4));

    let (shape, data) = npy::decode(&std::fs::read(dir.join("map.npy")).unwrap()).unwrap();
    assert_eq!(shape, vec![4, 6, 5]);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "rays",
        "escaped",
        "captured",
        "undecided",
        "nan",
        "steps_mean",
        "steps_max",
        "seconds",
        "effects",
        "rhs_evaluations",
        "riemann_evaluations",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}: {summary}");
    }
    assert_eq!(summary["rays"], 24);
    assert_eq!(summary["effects"], serde_json::json!(["redshift"]));
    assert_eq!(summary["riemann_evaluations"], 0);
    let (mut escaped, mut captured, mut steps) = (0, 0, 0.0);
    for (k, px) in data.chunks(5).zip(img.pixels()) {
        match k[0] as u8 {
            0 => {
                escaped += 1;
                assert!(k[1].is_finite() && k[2].is_finite() && k[3] > 0.0, "{k:?}");
                assert_ne!(px.0, [0, 0, 0]);
            }
            1 => {
                captured += 1;
                assert!(k[1].is_nan() && k[2].is_nan() && k[3].is_nan());
                assert_eq!(px.0, [0, 0, 0]);
            }
            f => panic!("fate {f}"),
        }
        steps += k[4];
    }
    assert_eq!(summary["escaped"], escaped);
    assert_eq!(summary["captured"], captured);
    assert!(captured > 0 && escaped > 0);
    assert!((summary["steps_mean"].as_f64().unwrap() - steps / 24.0).abs() < 1e-9);
    assert!(summary["rhs_evaluations"].as_u64().unwrap() as f64 >= 6.0 * steps);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs the binary on `scene` (or on a path that does not exist when `None`) and checks that it
/// fails, names every string of `expect` and writes nothing.
fn rejects(name: &str, scene: Option<&str>, expect: &[&str]) {
    let dir = tempdir(name);
    let scene_path = dir.join("scene.toml");
    if let Some(text) = scene {
        std::fs::write(&scene_path, text).unwrap();
    }
    let before = files_in(&dir);
    let out = Command::new(BIN)
        .arg(&scene_path)
        .args(["-o".as_ref(), dir.join("out.png").as_os_str()])
        .args(["--raymap".as_ref(), dir.join("map.npy").as_os_str()])
        .args(["--summary".as_ref(), dir.join("summary.json").as_os_str()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: should fail: {stderr}");
    assert!(stderr.starts_with("error: "), "{name}: {stderr}");
    for e in expect {
        assert!(stderr.contains(e), "{name}: message lacks {e:?}: {stderr}");
    }
    assert_eq!(files_in(&dir), before, "{name}: nothing may be written");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn with_hole(hole: &str) -> String {
    format!("[image]\nwidth = 4\nheight = 4\n[[black_hole]]\n{hole}\n")
}

#[test]
fn rejects_bad_black_holes() {
    rejects(
        "spin-one",
        Some(&with_hole("spin = 1.0")),
        &["black_hole[0].spin", "1.0", "spin < 1"],
    );
    rejects(
        "spin-negative",
        Some(&with_hole("spin = -0.1")),
        &["black_hole[0].spin", "-0.1"],
    );
    rejects(
        "mass-zero",
        Some(&with_hole("mass = 0.0")),
        &["black_hole[0].mass", "0.0", "> 0"],
    );
    rejects(
        "mass-negative",
        Some(&with_hole("mass = -2.0")),
        &["black_hole[0].mass", "-2.0"],
    );
    rejects(
        "two-holes-intensity",
        Some(
            "[effects]\nintensity = true\n[[black_hole]]\nmass = 1.0\n[[black_hole]]\nmass = 2.0\nposition = [0.0, 10.0, 0.0]\nspin = 0.5\nspin_axis = [1.0, 0.0, 0.0]\n",
        ),
        &["effects.intensity", "Riemann"],
    );
    rejects(
        "too-fast",
        Some(&with_hole("velocity = [0.6, 0.0, 0.8]")),
        &["black_hole[0].velocity", "speed below 1"],
    );
}

#[test]
fn rejects_bad_cameras() {
    rejects(
        "inside-horizon",
        Some("[camera]\nposition = [1.5, 0.0, 0.0]\n[[black_hole]]\nmass = 1.0\n"),
        &["camera.position", "1.5", "horizon"],
    );
    rejects(
        "ergoregion",
        Some("[camera]\nposition = [1.8, 0.0, 0.0]\n[[black_hole]]\nmass = 1.0\nspin = 0.9\n"),
        &["camera.frame", "static", "ergoregion"],
    );
    rejects(
        "too-fast",
        Some("[camera]\nvelocity = [0.6, 0.8, 0.0]\n"),
        &["camera.velocity", "0.6", "below 1"],
    );
    rejects(
        "faster",
        Some("[camera]\nvelocity = [0.0, 0.0, 1.5]\n"),
        &["camera.velocity"],
    );
    rejects(
        "bad-frame",
        Some("[camera]\nframe = \"moving\"\n"),
        &["frame", "static", "normal"],
    );
    rejects(
        "up-parallel",
        Some("[camera]\nup = [1.0, 0.0, 0.0]\n"),
        &["camera.up"],
    );
}

#[test]
fn rejects_bad_images_and_integrators() {
    rejects(
        "width-zero",
        Some("[image]\nwidth = 0\n"),
        &["image.width", "0"],
    );
    rejects(
        "height-zero",
        Some("[image]\nheight = 0\n"),
        &["image.height", "0"],
    );
    rejects(
        "fov-180",
        Some("[image]\nfov_deg = 180.0\n"),
        &["image.fov_deg", "180.0", "0 < fov_deg < 180"],
    );
    rejects(
        "fov-zero",
        Some("[image]\nfov_deg = 0.0\n"),
        &["image.fov_deg"],
    );
    rejects(
        "projection",
        Some("[image]\nprojection = \"fisheye\"\n"),
        &["projection", "pinhole", "equirectangular"],
    );
    rejects(
        "tolerance-zero",
        Some("[integrator]\ntolerance = 0.0\n"),
        &["integrator.tolerance", "0.0"],
    );
    rejects(
        "tolerance-negative",
        Some("[integrator]\ntolerance = -1e-8\n"),
        &["integrator.tolerance"],
    );
    rejects("typo", Some("[image]\nwidht = 4\n"), &["widht", "width"]);
    rejects("unknown-table", Some("[lens]\nzoom = 2\n"), &["lens"]);
    rejects("wrong-type", Some("[image]\nwidth = \"big\"\n"), &["width"]);
    rejects(
        "intensity-not-bool",
        Some("[effects]\nintensity = 1\n"),
        &["intensity"],
    );
    rejects("no-scene-file", None, &["scene.toml"]);
}

#[test]
fn rejects_bad_sky_images() {
    rejects(
        "sky-missing",
        Some("[sky]\nimage = \"nowhere.png\"\n"),
        &["sky.image", "nowhere.png"],
    );
    let dir = tempdir("sky-garbage-src");
    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, b"this is not a png").unwrap();
    let scene = format!("[sky]\nimage = {:?}\n", garbage.display().to_string());
    rejects("sky-garbage", Some(&scene), &["sky.image", "garbage.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sky_image_is_found_beside_the_scene() {
    let dir = tempdir("sky-ok");
    // A 2 x 1 sky: the half with phi < 0 (column 0) red, the other green.
    let sky = image::RgbImage::from_fn(2, 1, |c, _| {
        if c == 0 {
            image::Rgb([200, 0, 0])
        } else {
            image::Rgb([0, 200, 0])
        }
    });
    sky.save(dir.join("sky.png")).unwrap();
    let scene = "[image]\nwidth = 8\nheight = 2\nprojection = \"equirectangular\"\n\
                 [camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [1.0, 0.0, 0.0]\n[sky]\nimage = \"sky.png\"\n";
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let out = Command::new(BIN)
        .arg(dir.join("scene.toml"))
        .arg("-o")
        .arg(dir.join("out.png"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(dir.join("out.png")).unwrap().to_rgb8();
    // Column 6 looks at azimuth +112.5 degrees, toward right = -y: phi = -112.5, sky column
    // (phi + pi) / 2pi * 2 - 0.5 = -0.125, i.e. 7/8 red and 1/8 green (wrapped round).
    // Column 1 looks at azimuth -112.5, toward +y: phi = +112.5, sky column 1.125: 7/8 green.
    assert_eq!(img.get_pixel(6, 0).0, [175, 25, 0]);
    assert_eq!(img.get_pixel(1, 0).0, [25, 175, 0]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `render -o out.png` with no scene draws the built-in scene (here shrunk with the size flags,
/// which override `image.width` and `image.height` and are validated like them).
#[test]
fn builtin_scene_and_size_flags() {
    let dir = tempdir("builtin");
    let out = Command::new(BIN)
        .args(["-o".as_ref(), dir.join("out.png").as_os_str()])
        .args(["--width", "16", "--height", "12", "--quiet"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(dir.join("out.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (16, 12));
    assert!(
        img.pixels().any(|p| p.0 == [0, 0, 0]),
        "the built-in scene shows a hole"
    );
    assert!(img.pixels().any(|p| p.0 != [0, 0, 0]));
    let out = Command::new(BIN)
        .args(["-o".as_ref(), dir.join("zero.png").as_os_str()])
        .args(["--width", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("image.width"));
    assert_eq!(files_in(&dir), ["out.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accuracy_study_writes_its_tables_and_plot() {
    let dir = tempdir("study");
    let out = Command::new(BIN)
        .args(["study", "accuracy", "--quick", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        files_in(&dir),
        ["accuracy.csv", "accuracy.md", "accuracy.png"]
    );
    let csv = std::fs::read_to_string(dir.join("accuracy.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    // Header, then the renderer, dopri5 and dop853 at two tolerances each and RK4 at one step.
    assert_eq!(lines.len(), 1 + 2 + 2 + 2 + 1, "{csv}");
    for line in &lines[1..] {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 15);
        for f in &fields[1..] {
            let v: f64 = f.parse().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{line}");
        }
    }
    let md = std::fs::read_to_string(dir.join("accuracy.md")).unwrap();
    assert!(md.contains("| intensity |") && md.contains("| dop853 |"));
    let png = image::open(dir.join("accuracy.png")).unwrap();
    assert!(png.width() > 500 && png.height() > 300);
}

#[test]
fn rejects_scene_values_out_of_range() {
    let hole = "[[black_hole]]\nmass = 1.0\n";
    rejects(
        "tolerance-half",
        Some(&format!("[integrator]\ntolerance = 0.5\n{hole}")),
        &["integrator.tolerance", "0.5", "tolerance <= 0.01"],
    );
    rejects(
        "tolerance-above",
        Some("[integrator]\ntolerance = 0.011\n"),
        &["integrator.tolerance", "0.011"],
    );
    rejects(
        "tolerance-nan",
        Some("[integrator]\ntolerance = nan\n"),
        &["integrator.tolerance", "NaN"],
    );
    rejects(
        "max-steps-zero",
        Some("[integrator]\nmax_steps = 0\n"),
        &["integrator.max_steps", "0", "1 to 10000000"],
    );
    rejects(
        "max-steps-huge",
        Some("[integrator]\nmax_steps = 10000001\n"),
        &["integrator.max_steps", "10000001", "1 to 10000000"],
    );
    rejects(
        "escape-inside-horizon",
        Some(&format!("[integrator]\nescape_radius = 1.5\n{hole}")),
        &["integrator.escape_radius", "1.5", "horizon"],
    );
    rejects(
        "escape-inside-camera",
        Some(&format!("[integrator]\nescape_radius = 50.0\n{hole}")),
        &["integrator.escape_radius", "50.0", "camera's distance"],
    );
    rejects(
        "escape-negative",
        Some("[integrator]\nescape_radius = -5.0\n"),
        &["integrator.escape_radius", "-5.0", "> 0"],
    );
    rejects(
        "fov-negative",
        Some("[image]\nfov_deg = -30.0\n"),
        &["image.fov_deg", "-30.0", "0 < fov_deg < 180"],
    );
    rejects(
        "width-huge",
        Some("[image]\nwidth = 40000\nheight = 4\n"),
        &["image.width", "40000", "1 to 32768"],
    );
    rejects(
        "too-many-pixels",
        Some("[image]\nwidth = 10000\nheight = 10000\n"),
        &["`image`", "10000 x 10000", "8192 x 8192"],
    );
    rejects(
        "spin-above-one",
        Some(&with_hole("spin = 1.5")),
        &["black_hole[0].spin", "1.5", "spin < 1"],
    );
}

/// Values at the edges of the ranges render: tolerance 1e-2, max_steps 10^7, a 179-degree
/// field of view, spin 0.99, an escape radius just beyond the camera.
#[test]
fn scene_values_at_the_edges_render() {
    let dir = tempdir("edges");
    let scene =
        "[image]\nwidth = 3\nheight = 2\nfov_deg = 179.0\n[camera]\nposition = [20.0, 0.0, 0.0]\n\
                 [[black_hole]]\nmass = 1.0\nspin = 0.99\n\
                 [integrator]\ntolerance = 1e-2\nmax_steps = 10000000\nescape_radius = 20.5\n";
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let out = Command::new(BIN)
        .arg(dir.join("scene.toml"))
        .arg("-o")
        .arg(dir.join("out.png"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files_in(&dir), ["out.png", "scene.toml"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs the binary on the small scene in a fresh directory with the arguments `args(dir)` and
/// checks that it fails with an error naming every string of `expect`, that it leaves the
/// directory's listing as `setup(dir)` made it, and that no file there changed.
fn rejects_outputs(
    name: &str,
    setup: impl FnOnce(&Path),
    args: impl FnOnce(&Path) -> Vec<PathBuf>,
    expect: &[&str],
) {
    let dir = tempdir(name);
    std::fs::write(dir.join("scene.toml"), SMALL).unwrap();
    setup(&dir);
    let snapshot = |dir: &Path| -> Vec<(String, Option<Vec<u8>>)> {
        files_in(dir)
            .into_iter()
            .map(|f| {
                let bytes = std::fs::read(dir.join(&f)).ok();
                (f, bytes)
            })
            .collect()
    };
    let before = snapshot(&dir);
    let out = Command::new(BIN)
        .arg(dir.join("scene.toml"))
        .args(args(&dir))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: should fail: {stderr}");
    assert!(
        stderr.starts_with("error: cannot write `"),
        "{name}: {stderr}"
    );
    for e in expect {
        assert!(stderr.contains(e), "{name}: message lacks {e:?}: {stderr}");
    }
    assert_eq!(
        snapshot(&dir),
        before,
        "{name}: no file may be written or changed"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn args(list: &[&std::ffi::OsStr]) -> Vec<PathBuf> {
    list.iter().map(PathBuf::from).collect()
}

#[test]
fn rejects_an_output_that_is_a_directory() {
    // A raymap path that is a directory: nothing else (the image, the summary) may land.
    rejects_outputs(
        "out-dir",
        |d| std::fs::create_dir(d.join("sub")).unwrap(),
        |d| {
            args(&[
                "-o".as_ref(),
                d.join("s2.png").as_os_str(),
                "--raymap".as_ref(),
                d.join("sub").as_os_str(),
                "--summary".as_ref(),
                d.join("s2.json").as_os_str(),
            ])
        },
        &["sub`: it is a directory"],
    );
    rejects_outputs(
        "out-trailing-slash",
        |_| {},
        |d| {
            args(&[
                "-o".as_ref(),
                d.join("out.png").as_os_str(),
                "--summary".as_ref(),
                format!("{}/new/", d.display()).as_ref(),
            ])
        },
        &["new/`", "not a file name"],
    );
}

#[test]
fn rejects_an_output_in_a_missing_directory() {
    // An existing image stays as it was when another output cannot be written.
    rejects_outputs(
        "out-missing-dir",
        |d| std::fs::write(d.join("out.png"), b"the old image").unwrap(),
        |d| {
            args(&[
                "-o".as_ref(),
                d.join("out.png").as_os_str(),
                "--summary".as_ref(),
                d.join("nowhere").join("s.json").as_os_str(),
            ])
        },
        &["nowhere", "does not exist"],
    );
}

#[test]
fn rejects_an_output_in_an_unwritable_directory() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir("probe-ro");
    let ro = dir.join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let writable_anyway = std::fs::write(ro.join("x"), b"").is_ok();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    if writable_anyway {
        eprintln!("skipped: this user (root?) can write into a read-only directory");
        return;
    }
    rejects_outputs(
        "out-ro-dir",
        |d| {
            std::fs::create_dir(d.join("ro")).unwrap();
            std::fs::set_permissions(d.join("ro"), std::fs::Permissions::from_mode(0o555)).unwrap();
        },
        |d| args(&["-o".as_ref(), d.join("ro").join("out.png").as_os_str()]),
        &["ro/out.png", "cannot create a file"],
    );
}

#[test]
fn rejects_two_outputs_that_are_the_same_file() {
    rejects_outputs(
        "out-same",
        |_| {},
        |d| {
            args(&[
                "-o".as_ref(),
                d.join("same.png").as_os_str(),
                "--summary".as_ref(),
                d.join("same.png").as_os_str(),
            ])
        },
        &["same.png", "same file as the output"],
    );
    // The same file spelled two ways: through `sub/..`.
    rejects_outputs(
        "out-same-spelled",
        |d| std::fs::create_dir(d.join("sub")).unwrap(),
        |d| {
            args(&[
                "-o".as_ref(),
                d.join("a.png").as_os_str(),
                "--raymap".as_ref(),
                d.join("sub").join("..").join("a.png").as_os_str(),
            ])
        },
        &["sub/../a.png", "same file as the output"],
    );
}

#[test]
fn rejects_an_output_that_is_an_input() {
    rejects_outputs(
        "out-is-scene",
        |_| {},
        |d| {
            args(&[
                "-o".as_ref(),
                d.join("out.png").as_os_str(),
                "--summary".as_ref(),
                d.join("scene.toml").as_os_str(),
            ])
        },
        &["scene.toml", "is the input"],
    );
}

#[test]
fn rejects_image_extensions_it_cannot_write() {
    for (name, file) in [
        ("out-gif", "out.gif"),
        ("out-noext", "out"),
        ("out-npy", "out.npy"),
    ] {
        rejects_outputs(
            name,
            |_| {},
            |d| args(&["-o".as_ref(), d.join(file).as_os_str()]),
            &[file, ".png", ".jpg"],
        );
    }
}

#[test]
fn writes_jpeg_by_extension_and_replaces_old_outputs() {
    let dir = tempdir("jpeg");
    std::fs::write(dir.join("scene.toml"), SMALL).unwrap();
    std::fs::write(dir.join("out.JPG"), b"an old file").unwrap();
    for _ in 0..2 {
        let out = Command::new(BIN)
            .arg(dir.join("scene.toml"))
            .args(["-o".as_ref(), dir.join("out.JPG").as_os_str()])
            .args(["--summary".as_ref(), dir.join("s.json").as_os_str()])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let bytes = std::fs::read(dir.join("out.JPG")).unwrap();
    assert_eq!(&bytes[..3], &[0xFF, 0xD8, 0xFF], "JPEG bytes");
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg).unwrap();
    assert_eq!((img.width(), img.height()), (6, 4));
    assert_eq!(files_in(&dir), ["out.JPG", "s.json", "scene.toml"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Without `--out` the study writes into `target/study` of the current directory (never over
/// the committed `docs/study`); an `--out` that cannot hold the files fails before measuring.
#[test]
fn accuracy_study_writes_into_target_study_by_default() {
    let dir = tempdir("study-default");
    let out = Command::new(BIN)
        .args(["study", "accuracy", "--quick"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files_in(&dir), ["target"]);
    assert_eq!(
        files_in(&dir.join("target").join("study")),
        ["accuracy.csv", "accuracy.md", "accuracy.png"]
    );
    std::fs::remove_dir_all(&dir).unwrap();

    let dir = tempdir("study-bad-out");
    std::fs::write(dir.join("file"), b"x").unwrap();
    std::fs::create_dir_all(dir.join("d").join("accuracy.md")).unwrap();
    for bad in ["file", "d"] {
        let out = Command::new(BIN)
            .args(["study", "accuracy", "--quick", "--out"])
            .arg(dir.join(bad))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(bad), "{stderr}");
        assert!(
            !stderr.contains("measuring"),
            "fails before measuring: {stderr}"
        );
    }
    assert_eq!(files_in(&dir), ["d", "file"]);
    assert_eq!(files_in(&dir.join("d")), ["accuracy.md"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
