//! The measurements behind the freeze rule (`renderer::trace`, `FREEZE_FACTOR`): for several
//! spins and two camera distances, (1) how many steps the central ray (which falls straight
//! in) takes before `|dx^0/dλ|` has grown by 1e2, 1e3 and 1e4, and (2) how much `|dx^0/dλ|`
//! grows on the escaping ray closest to the prograde edge of the shadow (bisection to 45 halvings
//! of the image-plane coordinate, i.e. within ~1e-15 of the critical curve), with the rule out of
//! the way (factor 1e5).
//!
//! `cargo run --release -p renderer --example freeze` (a second). Prints a Markdown table.

use kernels::kerr::{Kerr, KerrParams};
use renderer::scene::CameraSettings;
use renderer::trace::{trace, Fate, TraceSettings};
use renderer::Camera;

fn main() {
    println!("| spin | camera at | central ray: steps to a growth of 1e2 / 1e3 / 1e4 | escaping ray at the prograde edge: growth (steps) |");
    println!("| --- | --- | --- | --- |");
    for spin in [0.0, 0.9, 0.99, 0.998, 0.9999] {
        let st = Kerr {
            params: KerrParams { M: 1.0, a: spin },
        };
        for dist in [1000.0, 100.0] {
            let cam = Camera::new(
                &st,
                &CameraSettings {
                    position: [dist, 0.0, 0.0],
                    ..Default::default()
                },
            )
            .expect("camera outside the hole");
            let shoot = |u: f64, factor: f64| {
                let mut s =
                    TraceSettings::new(1e-8, 1_000_000, 1000.0f64.max(10.0 * dist), [0.0; 3], 1.0);
                s.freeze_factor = factor;
                let n = (1.0 + u * u).sqrt();
                trace(
                    &st,
                    cam.x,
                    cam.covariant(&cam.ray(&[1.0 / n, u / n, 0.0])),
                    &s,
                )
            };
            let central: Vec<String> = [1e2, 1e3, 1e4]
                .iter()
                .map(|&f| shoot(0.0, f).steps.to_string())
                .collect();
            // The prograde (left) edge: captured at u = 0, escaped at u = -8 M / dist.
            let (mut lo, mut hi) = (0.0, -8.0 / dist);
            let mut best = None;
            for _ in 0..45 {
                let mid = 0.5 * (lo + hi);
                let t = shoot(mid, 1e5);
                if t.fate == Fate::Escaped {
                    hi = mid;
                    best = Some(t);
                } else {
                    lo = mid;
                }
            }
            let edge = best
                .map(|t| format!("{:.1} ({})", t.max_rate, t.steps))
                .unwrap_or_else(|| "-".into());
            println!("| {spin} | {dist} M | {} | {edge} |", central.join(" / "));
        }
    }
}
