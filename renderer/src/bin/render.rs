//! `render [SCENE.toml] -o out.png [--raymap out.npy] [--summary out.json] [--width W] [--height H]`
//! `render study accuracy [--out DIR] [--quick]`
//!
//! Parses and validates the scene (or takes the built-in one), checks every output path
//! (`renderer::output::check`, and the image's extension), renders it on all cores and writes
//! every requested output atomically: on any error nothing is written and the exit status is
//! 1. `render study accuracy` measures what accuracy costs in time (`renderer::study`) and
//! writes its tables and plot into DIR (default `target/study`, untracked; the committed
//! tables are regenerated with `--out docs/study`).

use clap::{Parser, Subcommand};
use renderer::study::{write_accuracy, StudyOptions};
use renderer::{output, render_scene, RenderOptions, Scene, Sky};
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
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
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

fn run(args: &Args) -> Result<String, String> {
    if let Some(Command::Study { study: s }) = &args.command {
        return study(s);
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

    // Every output is checked before any ray is traced.
    output::image_format(output_path).map_err(|e| e.to_string())?;
    let mut dests = vec![output_path.as_path()];
    dests.extend(args.raymap.as_deref());
    dests.extend(args.summary.as_deref());
    let mut inputs: Vec<&Path> = args.scene.as_deref().into_iter().collect();
    inputs.extend(scene.sky.image.as_deref());
    output::check(&dests, &inputs).map_err(|e| e.to_string())?;

    let sky = Sky::for_scene(&scene).map_err(|e| e.to_string())?;
    let out = render_scene(
        &scene,
        &sky,
        &RenderOptions {
            progress: !args.quiet,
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
