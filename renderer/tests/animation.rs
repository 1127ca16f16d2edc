//! Animated scenes: each frame is the picture of a scene of one frame with its camera (the
//! time shifted by `dt` per frame, keyframed fields interpolated), frames split among runs
//! with `--frames` are bit for bit those of one run, the summary lists every frame, and movies
//! decode with the promised frames; bad animations, ranges and movies are refused before any
//! file is written.

use renderer::frames::render_frame;
use renderer::{render_scene, RenderOptions, RenderOutput, Scene, Sky};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_render");

/// A hole of mass 1 orbiting the origin at 0.4 c, seen from 30 M; 4 frames 7 M apart from
/// `time = 10`. Tiny, so every render takes milliseconds.
const ORBITING: &str = r#"
[image]
width = 16
height = 12
fov_deg = 40.0
[camera]
position = [0.0, -30.0, 4.0]
time = 10.0
[animation]
frames = 4
dt = 7.0
fps = 5
[[black_hole]]
mass = 1.0
orbit = { radius = 4.0, omega = 0.1, phase_deg = 0.0 }
"#;

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("renderer-anim-{}-{name}", std::process::id()));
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

/// `render` with `args`, with no progress bar.
fn render_bin(args: &[&std::ffi::OsStr]) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(args);
    if args.first() != Some(&"movie".as_ref()) {
        cmd.arg("--quiet");
    }
    cmd.output().unwrap()
}

fn ok(out: Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    stderr
}

fn scene(text: &str) -> Scene {
    let s = Scene::from_toml(text).unwrap();
    s.validate().unwrap();
    s
}

fn render(s: &Scene) -> RenderOutput {
    render_scene(s, &Sky::Procedural, &RenderOptions::default()).unwrap()
}

fn frame(s: &Scene, k: u32) -> RenderOutput {
    render_frame(s, k, &Sky::Procedural, &RenderOptions::default())
        .unwrap()
        .0
}

#[test]
fn a_fixed_frame_is_the_scene_at_time_t0_plus_k_dt() {
    let animated = scene(ORBITING);
    let k3 = frame(&animated, 3);
    let single = ORBITING
        .replace("time = 10.0", "time = 31.0")
        .replace("[animation]\nframes = 4\ndt = 7.0\nfps = 5\n", "");
    let at_31 = render(&scene(&single));
    assert!(!scene(&single).is_animated());
    assert_eq!(
        k3.image, at_31.image,
        "frame 3 is the picture at t = 10 + 3 * 7"
    );
    assert_eq!(k3.raymap_npy(), at_31.raymap_npy());
    assert_eq!(k3.camera.x, [31.0, 0.0, -30.0, 4.0]);
    assert_ne!(
        frame(&animated, 0).image,
        k3.image,
        "the orbiting hole has moved between frames 0 and 3"
    );
}

#[test]
fn a_keyframed_camera_between_keys_is_the_interpolated_camera() {
    let keyed = scene(&ORBITING.replace(
        "time = 10.0",
        "time = 10.0\nmotion = \"keyframes\"\n\
         [[camera.keyframe]]\nframe = 0\nposition = [0.0, -30.0, 4.0]\nfov_deg = 40.0\n\
         velocity = [0.0, 0.0, 0.0]\n\
         [[camera.keyframe]]\nframe = 3\nposition = [6.0, -24.0, 1.0]\nfov_deg = 70.0\n\
         velocity = [0.3, 0.0, -0.6]\nlook_at = [0.0, 0.0, 3.0]\n",
    ));
    // Frame 2 of 0..3: two thirds of the way (exact in binary for these numbers but the
    // fraction; written out as the interpolation computes it).
    let s = 2.0 / 3.0;
    let lerp = |a: f64, b: f64| a + (b - a) * s;
    let fixed = format!(
        "[image]\nwidth = 16\nheight = 12\nfov_deg = {}\n[camera]\nposition = [{}, {}, {}]\n\
         time = 24.0\nvelocity = [{}, 0.0, {}]\nlook_at = [0.0, 0.0, 3.0]\n\
         [[black_hole]]\nmass = 1.0\norbit = {{ radius = 4.0, omega = 0.1, phase_deg = 0.0 }}\n",
        lerp(40.0, 70.0),
        lerp(0.0, 6.0),
        lerp(-30.0, -24.0),
        lerp(4.0, 1.0),
        lerp(0.0, 0.3),
        lerp(0.0, -0.6),
    );
    let k2 = frame(&keyed, 2);
    let by_hand = render(&scene(&fixed));
    assert_eq!(k2.image, by_hand.image);
    assert_eq!(k2.raymap_npy(), by_hand.raymap_npy());
    assert_ne!(frame(&keyed, 1).image, k2.image);
    // After the last keyframe every field keeps its value; only the time goes on.
    let k3 = keyed.frame(3).unwrap().scene;
    assert_eq!(k3.camera.position, [6.0, -24.0, 1.0]);
    assert_eq!(k3.camera.look_at, [0.0, 0.0, 3.0]);
    assert_eq!(k3.image.fov_deg, 70.0);
    assert_eq!(k3.camera.time, 31.0);
}

/// Runs the frames `range` (all if `None`) of `scene_path` into `dir` with a ray map and a
/// summary named after `tag`.
fn run_frames(scene_path: &Path, dir: &Path, range: Option<&str>, tag: &str) -> String {
    let summary = dir.join(format!("summary_{tag}.json"));
    let mut args: Vec<&std::ffi::OsStr> = vec![scene_path.as_os_str()];
    let (o, r) = (dir.join("f.png"), dir.join("r.npy"));
    args.extend([
        "-o".as_ref(),
        o.as_os_str(),
        "--raymap".as_ref(),
        r.as_os_str(),
    ]);
    args.extend(["--summary".as_ref(), summary.as_os_str()]);
    if let Some(range) = range {
        args.push("--frames".as_ref());
        args.push(range.as_ref());
    }
    ok(render_bin(&args))
}

#[test]
fn frames_split_among_runs_equal_one_run_bit_for_bit_and_make_the_same_movie() {
    let dir = tempdir("split");
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, ORBITING).unwrap();
    let (full, split) = (dir.join("full"), dir.join("split"));
    std::fs::create_dir_all(&full).unwrap();
    std::fs::create_dir_all(&split).unwrap();

    let stderr = run_frames(&scene_path, &full, None, "all");
    assert!(stderr.contains("frame 3: 192 rays"), "{stderr}");
    assert!(stderr.contains("4 frames: 768 rays"), "{stderr}");
    // The slices as a batch system runs them: frames 0..1 and 1..4, then the movie alone.
    run_frames(&scene_path, &split, Some("1..4"), "b");
    run_frames(&scene_path, &split, Some("0..1"), "a");
    let mut want: Vec<String> = (0..4)
        .flat_map(|k| [format!("f_{k:04}.png"), format!("r_{k:04}.npy")])
        .collect();
    want.push("summary_all.json".to_owned());
    want.sort();
    assert_eq!(files_in(&full), want, "numbered frames, nothing else");
    for k in 0..4 {
        for name in [format!("f_{k:04}.png"), format!("r_{k:04}.npy")] {
            assert_eq!(
                std::fs::read(full.join(&name)).unwrap(),
                std::fs::read(split.join(&name)).unwrap(),
                "{name} differs between one run and the split runs"
            );
        }
    }

    // The summary: totals over the frames, then each frame with its camera.
    let read = |p: PathBuf| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
    };
    let summary = read(full.join("summary_all.json"));
    let frames = summary["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 4);
    assert_eq!(summary["rays"], 4 * 192);
    let captured: u64 = frames.iter().map(|f| f["captured"].as_u64().unwrap()).sum();
    assert_eq!(summary["captured"], captured);
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f["frame"], k as u64);
        assert_eq!(f["rays"], 192);
        assert_eq!(
            f["camera_event"],
            serde_json::json!([10.0 + 7.0 * k as f64, 0.0, -30.0, 4.0])
        );
        let u: Vec<f64> = serde_json::from_value(f["camera_velocity"].clone()).unwrap();
        assert!(u[0] > 1.0 && u[1..] == [0.0; 3], "a static observer: {u:?}");
        assert_eq!(f["proper_time"], 0.0);
    }
    let slice = read(split.join("summary_b.json"));
    let slice_frames: Vec<u64> = slice["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(slice_frames, [1, 2, 3]);
    assert_eq!(slice["rays"], 3 * 192);

    // One run's movie and the movie assembled from the split frames are the same file.
    let movie = |dir: &Path| dir.join("movie.gif");
    let (o, m) = (full.join("f.png"), movie(&full));
    ok(render_bin(&[
        scene_path.as_os_str(),
        "-o".as_ref(),
        o.as_os_str(),
        "--movie".as_ref(),
        m.as_os_str(),
    ]));
    let (o, m) = (split.join("f.png"), movie(&split));
    let said = ok(render_bin(&[
        "movie".as_ref(),
        scene_path.as_os_str(),
        "-o".as_ref(),
        o.as_os_str(),
        "--movie".as_ref(),
        m.as_os_str(),
    ]));
    assert!(said.contains("4 frames"), "{said}");
    assert_eq!(
        std::fs::read(movie(&full)).unwrap(),
        std::fs::read(movie(&split)).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn movies_decode_with_every_frame_at_the_scene_size() {
    let dir = tempdir("movies");
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, ORBITING).unwrap();
    let o = dir.join("f.png");
    let (gif_path, apng_path) = (dir.join("m.gif"), dir.join("m.apng"));
    ok(render_bin(&[
        scene_path.as_os_str(),
        "-o".as_ref(),
        o.as_os_str(),
        "--movie".as_ref(),
        gif_path.as_os_str(),
        "--frames".as_ref(),
        "1..4".as_ref(),
    ]));
    ok(render_bin(&[
        "movie".as_ref(),
        scene_path.as_os_str(),
        "-o".as_ref(),
        o.as_os_str(),
        "--movie".as_ref(),
        apng_path.as_os_str(),
        "--frames".as_ref(),
        "1..4".as_ref(),
    ]));

    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut gif = options
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    assert_eq!((gif.width(), gif.height()), (16, 12));
    let mut delays = Vec::new();
    while let Some(f) = gif.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (16, 12));
        delays.push(f.delay);
    }
    assert_eq!(delays, [20, 20, 20], "three frames at 5 fps");

    use image::AnimationDecoder;
    let png = image::codecs::png::PngDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&apng_path).unwrap(),
    ))
    .unwrap();
    let frames = png.apng().unwrap().into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), 3);
    for (f, k) in frames.iter().zip(1..) {
        assert_eq!(f.buffer().dimensions(), (16, 12));
        let (num, den) = f.delay().numer_denom_ms();
        assert_eq!(num * 5, den * 1000, "200 ms a frame at 5 fps");
        let png = image::open(dir.join(format!("f_{k:04}.png")))
            .unwrap()
            .to_rgba8();
        assert_eq!(f.buffer(), &png, "the APNG is lossless: frame {k}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `render` with `args` (the scene written to `scene.toml` first) fails naming every string of
/// `expect` and writes nothing.
fn rejects(name: &str, scene: &str, args: &[&str], path: Option<&str>, expect: &[&str]) {
    let dir = tempdir(name);
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, scene).unwrap();
    let before = files_in(&dir);
    let mut cmd = Command::new(BIN);
    cmd.current_dir(&dir).args(args);
    if args.first() != Some(&"movie") {
        cmd.arg("--quiet");
    }
    if let Some(p) = path {
        cmd.env("PATH", p);
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: should fail: {stderr}");
    assert!(stderr.starts_with("error: "), "{name}: {stderr}");
    for e in expect {
        assert!(stderr.contains(e), "{name}: message lacks {e:?}: {stderr}");
    }
    assert_eq!(files_in(&dir), before, "{name}: nothing may be written");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_animations_ranges_and_movies_are_refused_before_anything_is_written() {
    let render = ["scene.toml", "-o", "f.png", "--summary", "s.json"];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        render
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .collect()
    };
    let keyed = |key: &str| {
        ORBITING.replace(
            "time = 10.0",
            &format!("time = 10.0\nmotion = \"keyframes\"\n[[camera.keyframe]]\n{key}\n"),
        )
    };
    let one_frame = ORBITING.replace("[animation]\nframes = 4\ndt = 7.0\nfps = 5\n", "");
    for (name, scene, extra, expect) in [
        (
            "keyframe-out-of-range",
            keyed("frame = 4"),
            &[][..],
            &["camera.keyframe[0].frame", "0 to 3"][..],
        ),
        (
            "keyframe-fast",
            keyed("frame = 1\nvelocity = [0.8, 0.8, 0.0]"),
            &[],
            &["camera.keyframe[0].velocity", "below 1"],
        ),
        (
            "keyframe-into-look-at",
            keyed("frame = 2\nposition = [0.0, 0.0, 0.0]"),
            &[],
            &["camera.look_at", "at frame 0"],
        ),
        (
            "no-frames",
            ORBITING.replace("frames = 4", "frames = 0"),
            &[],
            &["animation.frames", "1 to 100000"],
        ),
        (
            "fps",
            ORBITING.replace("fps = 5", "fps = 1000"),
            &[],
            &["animation.fps", "0 < fps <= 100"],
        ),
        (
            "geodesic-into-the-horizon",
            "[image]\nwidth = 8\nheight = 6\n[camera]\nposition = [6.0, 0.0, 0.0]\n\
             motion = \"geodesic\"\n[animation]\nframes = 5\ndt = 5.0\n\
             [[black_hole]]\nmass = 1.0\n"
                .to_owned(),
            &[],
            &["animation.frames", "horizon"],
        ),
        (
            "range-reversed",
            ORBITING.to_owned(),
            &["--frames", "3..1"],
            &["--frames", "0 <= A < B <= 4"],
        ),
        (
            "range-past-the-end",
            ORBITING.to_owned(),
            &["--frames", "2..5"],
            &["--frames", "0 <= A < B <= 4"],
        ),
        (
            "range-garbage",
            ORBITING.to_owned(),
            &["--frames", "two"],
            &["--frames", "A..B"],
        ),
        (
            "range-one-picture",
            one_frame.clone(),
            &["--frames", "0..1"],
            &["--frames", "[animation]"],
        ),
        (
            "movie-one-picture",
            one_frame,
            &["--movie", "m.gif"],
            &["--movie", "[animation]"],
        ),
        (
            "movie-extension",
            ORBITING.to_owned(),
            &["--movie", "m.avi"],
            &["m.avi", ".gif, .apng or .mp4"],
        ),
        (
            "camera-in-the-horizon",
            // Where the hole is at frame 3, t = 31.
            keyed("frame = 3\nposition = [-3.996, 0.166, 0.3]"),
            &[],
            &["camera.position", "horizon", "at frame 3"],
        ),
    ] {
        rejects(name, &scene, &with(extra), None, expect);
    }
    // An .mp4 needs ffmpeg: refused before rendering when PATH has none.
    let empty = tempdir("no-ffmpeg");
    rejects(
        "mp4-without-ffmpeg",
        ORBITING,
        &with(&["--movie", "m.mp4"]),
        Some(empty.to_str().unwrap()),
        &["m.mp4", "ffmpeg", "PATH"],
    );
    // A missing frame is named, and no movie is written.
    rejects(
        "movie-of-missing-frames",
        ORBITING,
        &["movie", "scene.toml", "-o", "f.png", "--movie", "m.gif"],
        None,
        &["f_0000.png"],
    );
    std::fs::remove_dir_all(&empty).unwrap();
}

/// With an `ffmpeg` on PATH (here a stand-in that saves what it is given), an .mp4 movie is
/// every frame's raw RGB bytes piped to it, written to a temporary file renamed into place.
#[cfg(unix)]
#[test]
fn mp4_frames_are_piped_to_ffmpeg() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir("mp4");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let ffmpeg = bin.join("ffmpeg");
    // The last argument is the output file.
    std::fs::write(
        &ffmpeg,
        "#!/bin/sh\nfor last; do :; done\ncat > \"$last\"\n",
    )
    .unwrap();
    std::fs::set_permissions(&ffmpeg, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::write(dir.join("scene.toml"), ORBITING).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new(BIN)
        .current_dir(&dir)
        .env("PATH", path)
        .args(["scene.toml", "-o", "f.png", "--movie", "m.mp4", "--quiet"])
        .output()
        .unwrap();
    ok(out);
    let raw = std::fs::read(dir.join("m.mp4")).unwrap();
    let mut want = Vec::new();
    for k in 0..4 {
        let png = image::open(dir.join(format!("f_{k:04}.png")))
            .unwrap()
            .to_rgb8();
        want.extend_from_slice(png.as_raw());
    }
    assert_eq!(raw, want);
    assert!(
        files_in(&dir).iter().all(|f| !f.ends_with(".tmp")),
        "{:?}",
        files_in(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `scripts/slurm_movie.sh` with a stand-in `sbatch` that runs each job at once (an array job
/// task by task, with its `SLURM_ARRAY_TASK_ID`): three slices of the frames, then the movie,
/// which is the movie of one run.
#[cfg(unix)]
#[test]
fn the_slurm_script_renders_every_frame_in_slices_and_assembles_the_movie() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir("slurm");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(
        &sbatch,
        r#"#!/bin/sh
array=""
wrap=""
while [ $# -gt 0 ]; do
    case "$1" in
        --array=*) array=${1#--array=} ;;
        --wrap) shift; wrap=$1 ;;
    esac
    shift
done
if [ -n "$array" ]; then
    i=${array%-*}
    while [ "$i" -le "${array#*-}" ]; do
        SLURM_ARRAY_TASK_ID=$i sh -c "$wrap" >&2 || exit 1
        echo "task $i" >> tasks.txt
        i=$((i + 1))
    done
else
    sh -c "$wrap" >&2 || exit 1
fi
echo 7
"#,
    )
    .unwrap();
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::write(dir.join("scene.toml"), ORBITING).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/slurm_movie.sh");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new("sh")
        .current_dir(&dir)
        .env("PATH", path)
        .env("RENDER", BIN)
        .arg(&script)
        .args(["scene.toml", "frames/f.png", "movie.gif", "3"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("submitted 3 frame tasks"), "{stdout}");
    assert_eq!(
        std::fs::read_to_string(dir.join("tasks.txt")).unwrap(),
        "task 0\ntask 1\ntask 2\n"
    );
    let mut want: Vec<String> = (0..4).map(|k| format!("f_{k:04}.png")).collect();
    want.extend((0..3).map(|i| format!("f_summary_{i}.json")));
    assert_eq!(files_in(&dir.join("frames")), want);
    // Frames 0..1, 1..2 and 2..4: the slices of 4 frames among 3 tasks.
    let read = |p: PathBuf| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
    };
    let slice = read(dir.join("frames/f_summary_2.json"));
    assert_eq!(slice["frames"].as_array().unwrap().len(), 2);

    let whole = dir.join("whole");
    std::fs::create_dir_all(&whole).unwrap();
    let (o, m) = (whole.join("f.png"), whole.join("movie.gif"));
    ok(render_bin(&[
        dir.join("scene.toml").as_os_str(),
        "-o".as_ref(),
        o.as_os_str(),
        "--movie".as_ref(),
        m.as_os_str(),
    ]));
    assert_eq!(
        std::fs::read(dir.join("movie.gif")).unwrap(),
        std::fs::read(&m).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Killed in the middle of an animation, `render` leaves every frame it finished whole (and
/// the summary of the frames before), each written as soon as it was done.
#[test]
fn a_killed_run_keeps_every_finished_frame_whole() {
    let dir = tempdir("killed");
    // Many tiny frames: the run is still going when it is killed after its third.
    let long = ORBITING
        .replace("frames = 4", "frames = 600")
        .replace("dt = 7.0", "dt = 0.5")
        .replace("width = 16\nheight = 12", "width = 8\nheight = 6");
    std::fs::write(dir.join("scene.toml"), long).unwrap();
    let mut child = Command::new(BIN)
        .current_dir(&dir)
        .args(["scene.toml", "-o", "f.png", "--raymap", "r.npy"])
        .args(["--summary", "s.json", "--movie", "m.apng", "--quiet"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let third = dir.join("f_0002.png");
    let started = std::time::Instant::now();
    while !third.exists()
        && child.try_wait().unwrap().is_none()
        && started.elapsed().as_secs() < 120
    {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        third.exists(),
        "no third frame (the run stopped, or took two minutes)"
    );

    let names = files_in(&dir);
    let frames: Vec<&String> = names
        .iter()
        .filter(|n| n.starts_with("f_") && n.ends_with(".png"))
        .collect();
    assert!(frames.len() >= 3 && frames.len() < 600, "{names:?}");
    for (k, name) in frames.iter().enumerate() {
        assert_eq!(**name, format!("f_{k:04}.png"), "frames 0 to n - 1 only");
        let img = image::open(dir.join(name)).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (8, 6), "{name} is whole");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("s.json")).unwrap()).unwrap();
    let listed = summary["frames"].as_array().unwrap().len();
    assert!(
        listed + 1 >= frames.len() && listed <= frames.len(),
        "{listed} frames listed"
    );
    for k in 0..listed {
        let (shape, _) =
            renderer::npy::decode(&std::fs::read(dir.join(format!("r_{k:04}.npy"))).unwrap())
                .unwrap();
        assert_eq!(shape, [6, 8, 5]);
    }
    assert!(
        !names.iter().any(|n| n == "m.apng"),
        "no half-written movie"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
