//! `render [SCENE.toml] -o out.png [--raymap out.npy] [--summary out.json] [--width W] [--height H]
//! [--frames A..B] [--movie out.gif]`
//! `render movie SCENE.toml -o out.png --movie out.gif [--frames A..B]`
//! `render study accuracy [--out DIR] [--quick]`
//!
//! Parses and validates the scene (or takes the built-in one), checks every output path
//! (`renderer::output::check`, and the image's extension), renders it on all cores and writes
//! every requested output atomically: on any error nothing is written and the exit status is
//! 1. An animated scene (`[animation]`) writes each frame's files (`out_0000.png`, ...) as soon
//! as the frame is done, the summary after every frame, and the movie at the end, each
//! atomically, so an error or a kill loses no finished frame; every frame's camera is checked
//! before the first is rendered. `render movie` assembles the movie from frame files already
//! written, without rendering. `render study accuracy` measures what accuracy costs in time
//! (`renderer::study`) and writes its tables and plot into DIR (default `target/study`,
//! untracked; the committed tables are regenerated with `--out docs/study`).

use clap::{Parser, Subcommand};
use renderer::frames::{self, frame_path, AnimationSummary};
use renderer::movie::{self, MovieWriter};
use renderer::study::{write_accuracy, StudyOptions};
use renderer::{output, render_scene, RenderOptions, Scene, Sky};
use std::io::IsTerminal;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Ray-trace a scene through a curved spacetime.
#[derive(Parser, Debug)]
#[command(
    name = "render",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    /// Scene file (TOML); without one, a built-in Kerr scene.
    scene: Option<PathBuf>,
    /// Output image: PNG for .png, JPEG for .jpg or .jpeg (other extensions are refused).
    #[arg(short, long, required = true)]
    output: Option<PathBuf>,
    /// Also write the per-pixel ray map as NumPy .npy, shape (height, width, 5).
    #[arg(long)]
    raymap: Option<PathBuf>,
    /// Also write the summary as JSON.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Override the scene's `image.width` (pixels).
    #[arg(long)]
    width: Option<u32>,
    /// Override the scene's `image.height` (pixels).
    #[arg(long)]
    height: Option<u32>,
    /// Of an animated scene, render only frames A to B - 1 (numbered as in the whole
    /// animation), e.g. `--frames 0..12`.
    #[arg(long, value_name = "A..B")]
    frames: Option<String>,
    /// Of an animated scene, also assemble the rendered frames into a movie: .gif, .apng, or
    /// .mp4 (with ffmpeg on PATH).
    #[arg(long)]
    movie: Option<PathBuf>,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Assemble the movie of an animated scene from its frame images, already rendered (by
    /// one run or several, with `--frames`), without rendering.
    Movie {
        /// The animated scene file (for its frame count and `fps`).
        scene: PathBuf,
        /// The frame images' name as given to `render -o` (`out.png` reads `out_0000.png`, ...).
        #[arg(short, long)]
        output: PathBuf,
        /// The movie: .gif, .apng, or .mp4 (with ffmpeg on PATH).
        #[arg(long)]
        movie: PathBuf,
        /// Only frames A to B - 1 (default: all).
        #[arg(long, value_name = "A..B")]
        frames: Option<String>,
    },
    /// Measurements behind the documentation.
    Study {
        #[command(subcommand)]
        study: Study,
    },
}

#[derive(Subcommand, Debug)]
enum Study {
    /// Accuracy against time for each integrator and tolerance: accuracy.md, accuracy.csv and
    /// accuracy.png.
    Accuracy {
        /// Directory to write into (created if need be); `--out docs/study` regenerates the
        /// committed tables.
        #[arg(long, default_value = "target/study")]
        out: PathBuf,
        /// A small version that takes seconds (a check that the study runs).
        #[arg(long)]
        quick: bool,
    },
}

fn study(study: &Study) -> Result<String, String> {
    match study {
        Study::Accuracy { out, quick } => {
            let opts = if *quick {
                StudyOptions::quick()
            } else {
                StudyOptions::full()
            };
            let md = write_accuracy(out, &opts, |what| eprintln!("measuring {what}"))?;
            println!("{md}");
            Ok(format!(
                "wrote {}",
                out.join("accuracy.{md,csv,png}").display()
            ))
        }
    }
}

/// The frames of `scene` that `--frames` picks (all without it), checking that it and
/// `--movie` are given for an animated scene only.
fn frame_range(
    scene: &Scene,
    frames: Option<&str>,
    movie: Option<&Path>,
) -> Result<Range<u32>, String> {
    if !scene.is_animated() {
        let flag = match (frames, movie) {
            (Some(_), _) => "--frames",
            (_, Some(_)) => "--movie",
            _ => return Ok(0..1),
        };
        return Err(format!(
            "`{flag}` needs an animated scene; this one has no [animation] (frames, dt, fps)"
        ));
    }
    match frames {
        Some(text) => frames::parse_range(text, scene.frame_count()),
        None => Ok(0..scene.frame_count()),
    }
}

/// `render movie`: the frame images of `range` into `movie_path`, all read and checked
/// before the movie is started.
fn assemble(
    scene_path: &Path,
    output_path: &Path,
    movie_path: &Path,
    frames: Option<&str>,
) -> Result<String, String> {
    let scene = Scene::from_file(scene_path).map_err(|e| e.to_string())?;
    let range = frame_range(&scene, frames, Some(movie_path))?;
    let format = movie::movie_format(movie_path).map_err(|e| e.to_string())?;
    let paths: Vec<PathBuf> = range.clone().map(|k| frame_path(output_path, k)).collect();
    let mut inputs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    inputs.push(scene_path);
    output::check(&[movie_path], &inputs).map_err(|e| e.to_string())?;
    let mut size: Option<(u32, u32)> = None;
    for p in &paths {
        let (w, h) = image::image_dimensions(p)
            .map_err(|e| format!("cannot read the frame `{}`: {e}", p.display()))?;
        match size {
            Some(s) if s != (w, h) => {
                return Err(format!(
                    "the frame `{}` is {w} x {h}, the frames before it {} x {}; a movie's frames \
                     need one size",
                    p.display(),
                    s.0,
                    s.1
                ))
            }
            _ => size = Some((w, h)),
        }
    }
    let size = size.unwrap_or((1, 1));
    let cannot = |e: std::io::Error| format!("cannot write `{}`: {e}", movie_path.display());
    let mut writer = MovieWriter::create(movie_path, format, size, range.len() as u32, scene.fps())
        .map_err(cannot)?;
    for p in &paths {
        let img = image::open(p)
            .map_err(|e| format!("cannot read the frame `{}`: {e}", p.display()))?
            .to_rgb8();
        writer.push(&img).map_err(cannot)?;
    }
    writer.finish().map_err(cannot)?;
    Ok(format!(
        "wrote {} ({} frames, {} x {}, {} fps)",
        movie_path.display(),
        range.len(),
        size.0,
        size.1,
        scene.fps()
    ))
}

fn run(args: &Args) -> Result<String, String> {
    match &args.command {
        Some(Command::Study { study: s }) => return study(s),
        Some(Command::Movie {
            scene,
            output,
            movie,
            frames,
        }) => return assemble(scene, output, movie, frames.as_deref()),
        None => {}
    }
    let output_path = args
        .output
        .as_ref()
        .ok_or("an output file (-o) is required")?;
    let mut scene = match &args.scene {
        Some(p) => Scene::from_file(p).map_err(|e| e.to_string())?,
        None => Scene::builtin(),
    };
    if let Some(w) = args.width {
        scene.image.width = w;
    }
    if let Some(h) = args.height {
        scene.image.height = h;
    }
    scene.validate().map_err(|e| e.to_string())?;
    let range = frame_range(&scene, args.frames.as_deref(), args.movie.as_deref())?;

    // Every output is checked before any ray is traced.
    output::image_format(output_path).map_err(|e| e.to_string())?;
    let movie_format = match &args.movie {
        Some(p) => Some(movie::movie_format(p).map_err(|e| e.to_string())?),
        None => None,
    };
    let mut inputs: Vec<&Path> = args.scene.as_deref().into_iter().collect();
    inputs.extend(scene.sky.image.as_deref());
    if scene.is_animated() {
        let mut dests: Vec<PathBuf> = Vec::new();
        for k in range.clone() {
            dests.push(frame_path(output_path, k));
            dests.extend(args.raymap.as_deref().map(|p| frame_path(p, k)));
        }
        dests.extend(args.summary.clone());
        dests.extend(args.movie.clone());
        let dests: Vec<&Path> = dests.iter().map(PathBuf::as_path).collect();
        output::check(&dests, &inputs).map_err(|e| e.to_string())?;
        frames::check_cameras(&scene, range.clone()).map_err(|e| e.to_string())?;
        let sky = Sky::for_scene(&scene).map_err(|e| e.to_string())?;
        return animate(args, &scene, &sky, range, movie_format);
    }
    let mut dests = vec![output_path.as_path()];
    dests.extend(args.raymap.as_deref());
    dests.extend(args.summary.as_deref());
    output::check(&dests, &inputs).map_err(|e| e.to_string())?;

    let sky = Sky::for_scene(&scene).map_err(|e| e.to_string())?;
    // A scene of one picture is its frame 0: itself, or its keyframes' camera there.
    let scene = scene.frame(0).map_err(|e| e.to_string())?.scene;
    let out = render_scene(
        &scene,
        &sky,
        &RenderOptions {
            progress: !args.quiet,
            ..RenderOptions::default()
        },
    )
    .map_err(|e| e.to_string())?;

    let image = output::encode_image(&out.image, output_path).map_err(|e| e.to_string())?;
    let mut files = vec![(output_path.as_path(), image)];
    if let Some(p) = &args.raymap {
        files.push((p.as_path(), out.raymap_npy()));
    }
    if let Some(p) = &args.summary {
        let mut json = serde_json::to_vec_pretty(&out.summary).map_err(|e| e.to_string())?;
        json.push(b'\n');
        files.push((p.as_path(), json));
    }
    output::write_all(&files).map_err(|e| format!("cannot write output: {e}"))?;
    Ok(out.summary.line())
}

/// Renders the frames `range` of an animated scene, writing each frame's image and ray map as
/// soon as it is done and the summary (over the frames so far) after it, then the movie.
fn animate(
    args: &Args,
    scene: &Scene,
    sky: &Sky,
    range: Range<u32>,
    movie_format: Option<movie::MovieFormat>,
) -> Result<String, String> {
    let output_path = args
        .output
        .as_deref()
        .ok_or("an output file (-o) is required")?;
    let (w, h) = (scene.image.width, scene.image.height);
    let count = range.len() as u32;
    let mut movie = match (&args.movie, movie_format) {
        (Some(p), Some(format)) => Some((
            p,
            MovieWriter::create(p, format, (w, h), count, scene.fps())
                .map_err(|e| format!("cannot write `{}`: {e}", p.display()))?,
        )),
        _ => None,
    };
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(u64::from(count) * u64::from(w) * u64::from(h));
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} frame {msg}, {pos}/{len} rays, {elapsed} elapsed, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let opts = RenderOptions {
        progress: false,
        bar: bar.clone(),
    };
    let say = |line: String| match &bar {
        Some(b) => b.println(line),
        None => eprintln!("{line}"),
    };
    let mut records = Vec::new();
    for (i, k) in range.enumerate() {
        if let Some(b) = &bar {
            b.set_message(format!("{k} ({} of {count})", i + 1));
        }
        let (out, record) =
            frames::render_frame(scene, k, sky, &opts).map_err(|e| e.to_string())?;
        let image_path = frame_path(output_path, k);
        let mut files = vec![(
            image_path.clone(),
            output::encode_image(&out.image, &image_path).map_err(|e| e.to_string())?,
        )];
        if let Some(p) = &args.raymap {
            files.push((frame_path(p, k), out.raymap_npy()));
        }
        let line = format!("frame {k}: {}", out.summary.line());
        records.push(record);
        if let Some(p) = &args.summary {
            let summary = AnimationSummary::new(records.clone());
            let mut json = serde_json::to_vec_pretty(&summary).map_err(|e| e.to_string())?;
            json.push(b'\n');
            files.push((p.clone(), json));
        }
        // The frame's files land together, with the summary that counts them.
        let files: Vec<(&Path, Vec<u8>)> = files
            .iter_mut()
            .map(|(p, b)| (p.as_path(), std::mem::take(b)))
            .collect();
        output::write_all(&files).map_err(|e| format!("cannot write output: {e}"))?;
        if let Some((p, m)) = movie.as_mut() {
            m.push(&out.image)
                .map_err(|e| format!("cannot write `{}`: {e}", p.display()))?;
        }
        say(line);
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some((p, m)) = movie {
        m.finish()
            .map_err(|e| format!("cannot write `{}`: {e}", p.display()))?;
    }
    let total = AnimationSummary::new(records);
    Ok(format!("{count} frames: {}", total.total.line()))
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(line) => {
            eprintln!("{line}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
