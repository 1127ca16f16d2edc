//! The redshift effect against the exact transformation of a known spectrum: a flat-space
//! panorama from a camera at 0.6 c (g from 0.5 behind to 2 ahead) under a sky that is a
//! blackbody of 5800 K everywhere. Each pixel must show `I(nu) = g^3 I_sky(nu / g)` taken at
//! the channel frequencies (the point-sample response of `renderer::effects`), with `g` from the
//! Doppler formula, to within the 8-bit quantisation of the sky and of the picture.

use renderer::effects::{linear_to_srgb, srgb_to_linear, CHANNEL_WAVELENGTH_NM};
use renderer::scene::{CameraSettings, ImageSettings, Projection};
use renderer::{pixel_direction, render_scene, Fate, RenderOptions, Scene, Sky};

const T_SKY: f64 = 5800.0;
/// The sky's brightest channel (linear), low enough that nothing clips at g = 2.
const PEAK: f64 = 0.045;

/// Planck's `B_nu(T)` at wavelength `lambda` (nm), up to a constant.
fn planck(lambda_nm: f64, t: f64) -> f64 {
    let nu = 1.0 / lambda_nm;
    nu.powi(3) / (1.438_776_877e7 * nu / t).exp_m1()
}

fn sky_linear(lambda_nm: f64) -> f64 {
    let m = CHANNEL_WAVELENGTH_NM
        .iter()
        .map(|&l| planck(l, T_SKY))
        .fold(0.0, f64::max);
    PEAK * planck(lambda_nm, T_SKY) / m
}

fn blackbody_sky(_d: &[f64; 3]) -> [u8; 3] {
    CHANNEL_WAVELENGTH_NM.map(|l| linear_to_srgb(sky_linear(l)))
}

#[test]
fn blackbody_sky_seen_from_a_moving_camera() {
    let speed = 0.6;
    let mut scene = Scene {
        image: ImageSettings {
            width: 96,
            height: 48,
            projection: Projection::Equirectangular,
            fov_deg: 60.0,
        },
        camera: CameraSettings {
            position: [0.0, 0.0, 0.0],
            look_at: [1.0, 0.0, 0.0],
            up: [0.0, 0.0, 1.0],
            velocity: [speed, 0.0, 0.0],
            ..CameraSettings::default()
        },
        ..Scene::default()
    };
    scene.effects.redshift = true;
    let out = render_scene(
        &scene,
        &Sky::Function(blackbody_sky),
        &RenderOptions::default(),
    )
    .unwrap();
    let gamma = 1.0 / (1.0 - speed * speed).sqrt();
    let (mut worst, mut g_lo, mut g_hi) = (0i32, f64::INFINITY, 0.0f64);
    // (g, brightness, blue / red) of every pixel, for the monotonicity check.
    let mut seen = Vec::new();
    for j in 0..scene.image.height {
        for i in 0..scene.image.width {
            let ray = out.ray(i, j);
            assert_eq!(ray.fate, Fate::Escaped);
            // The camera looks along +x, its velocity: g = 1 / (gamma (1 - v cos th')).
            let n = pixel_direction(&scene.image, i, j);
            let g = 1.0 / (gamma * (1.0 - speed * n[0]));
            assert!((ray.redshift - g).abs() < 1e-9 * g, "pixel ({i}, {j})");
            g_lo = g_lo.min(g);
            g_hi = g_hi.max(g);
            // The light now seen at lambda left the sky at lambda g.
            let want: [u8; 3] = std::array::from_fn(|c| {
                let l = CHANNEL_WAVELENGTH_NM[c];
                linear_to_srgb(g.powi(3) * sky_linear(l * g))
            });
            let got = out.image.get_pixel(i, j).0;
            for c in 0..3 {
                let d = (got[c] as i32 - want[c] as i32).abs();
                worst = worst.max(d);
                assert!(
                    d <= 2,
                    "pixel ({i}, {j}), g = {g}: {got:?}, exact transformation {want:?}"
                );
            }
            let lin = got.map(srgb_to_linear);
            seen.push((g, lin.iter().sum::<f64>(), lin[2] / lin[0].max(1e-6)));
        }
    }
    eprintln!("g from {g_lo:.3} to {g_hi:.3}: worst difference {worst} of 255");
    assert!(g_lo < 0.51 && g_hi > 1.99);
    // Ahead brighter and bluer than behind, pixel by pixel, up to 8-bit steps.
    seen.sort_by(|a, b| a.0.total_cmp(&b.0));
    let step = seen.len() / 8;
    for w in seen.iter().step_by(step).collect::<Vec<_>>().windows(2) {
        let (lo, hi) = (w[0], w[1]);
        if hi.0 > lo.0 * 1.05 {
            assert!(hi.1 > lo.1, "brightness {lo:?} -> {hi:?}");
            assert!(hi.2 > lo.2, "blue/red {lo:?} -> {hi:?}");
        }
    }
}
