//! `cargo run --release -- -o wormhole.png [--width W] [--height H] [--sky SKY.png]`: the
//! wormhole seen from 4 throat radii, the near side's sky around it and the far side's
//! through it.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut view = wormhole::View::default();
    let mut out = PathBuf::from("wormhole.png");
    let mut sky = renderer::Sky::Procedural;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |what: &str| {
            args.next()
                .ok_or_else(|| format!("error: `{a}` needs {what}"))
        };
        let r: Result<(), String> = (|| {
            match a.as_str() {
                "-o" | "--output" => out = value("a file name")?.into(),
                "--width" => {
                    view.image.width = value("a number")?
                        .parse()
                        .map_err(|e| format!("error: --width: {e}"))?
                }
                "--height" => {
                    view.image.height = value("a number")?
                        .parse()
                        .map_err(|e| format!("error: --height: {e}"))?
                }
                "--sky" => {
                    sky = renderer::Sky::load(value("an image")?.as_ref())
                        .map_err(|e| format!("error: {e}"))?
                }
                "-h" | "--help" => {
                    println!("usage: wormhole [-o FILE.png] [--width W] [--height H] [--sky NEAR_SKY.png]");
                    std::process::exit(0);
                }
                _ => return Err(format!("error: unknown argument `{a}`; try --help")),
            }
            Ok(())
        })();
        if let Err(e) = r {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    }
    let start = std::time::Instant::now();
    let sides = match wormhole::trace_view(&view) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let count = |f: fn(&wormhole::Side) -> bool| sides.iter().filter(|s| f(s)).count();
    let img = wormhole::image(&view, &sides, &sky);
    let bytes = match renderer::output::encode_image(&img, &out) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot encode the image: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = renderer::output::write_all(&[(out.as_path(), bytes)]) {
        eprintln!("error: cannot write the image: {e}");
        return ExitCode::FAILURE;
    }
    eprintln!(
        "{}: {} x {} rays, {} near sky, {} far sky, {} undecided, {:.1} s",
        out.display(),
        view.image.width,
        view.image.height,
        count(|s| matches!(s, wormhole::Side::Near(_))),
        count(|s| matches!(s, wormhole::Side::Far(_))),
        count(|s| matches!(s, wormhole::Side::Undecided)),
        start.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}
