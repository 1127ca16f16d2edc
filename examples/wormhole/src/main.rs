//! `cargo run --release -p wormhole -- -o wormhole.png [--width W] [--height H] [--sky SKY.png]
//! [--spherical]`: the wormhole seen from 4 throat radii, the near side's sky around it and the
//! far side's through it; traced in the isotropic Cartesian chart, or with `--spherical` in the
//! chart `(t, l, theta, phi)`.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut view = wormhole::View::default();
    let mut out_path = PathBuf::from("wormhole.png");
    let mut sky = renderer::Sky::Procedural;
    let mut spherical = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |what: &str| {
            args.next()
                .ok_or_else(|| format!("error: `{a}` needs {what}"))
        };
        let r: Result<(), String> = (|| {
            match a.as_str() {
                "-o" | "--output" => out_path = value("a file name")?.into(),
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
                "--spherical" => spherical = true,
                "-h" | "--help" => {
                    println!("usage: wormhole [-o FILE.png] [--width W] [--height H] [--sky NEAR_SKY.png] [--spherical]");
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
    let rendered = if spherical {
        wormhole::render_spherical(&view, sky)
    } else {
        wormhole::render(&view, sky)
    };
    let out = match rendered {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let bytes = match renderer::output::encode_image(&out.image, &out_path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot encode the image: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = renderer::output::write_all(&[(out_path.as_path(), bytes)]) {
        eprintln!("error: cannot write the image: {e}");
        return ExitCode::FAILURE;
    }
    let s = &out.summary;
    eprintln!(
        "{}: {} x {} rays, {} near sky, {} far sky, {} undecided, {} nan, {:.1} s",
        out_path.display(),
        view.image.width,
        view.image.height,
        s.escaped_by_sky[wormhole::NEAR],
        s.escaped_by_sky[wormhole::FAR],
        s.undecided,
        s.nan,
        s.seconds
    );
    ExitCode::SUCCESS
}
