//! What the `[effects]` of a scene do to a pixel's colour.
//!
//! **Redshift.** A photon that left the sky with frequency `nu_e` reaches the camera with
//! `nu_o = g nu_e`, and `I_nu / nu^3` is the same at both ends (Liouville), so the camera sees
//! `I_o(nu) = g^3 I_e(nu / g)`: colours slide along the spectrum and brightness changes with
//! them. An RGB sky gives the spectrum only at three frequencies: the linear (sRGB-decoded)
//! value of a channel is taken as `I_nu` at the channel's frequency
//! ([`CHANNEL_WAVELENGTH_NM`]; the channels are point samples of the spectrum, the response
//! used both here and in the tests). Each pixel is read as a blackbody times a constant factor
//! per channel:
//!
//! - its colour temperature `T` is the temperature of the blackbody `B_nu(T)` with the pixel's
//!   blue-to-red ratio ([`colour_temperature`]), kept within [`MIN_TEMPERATURE_K`] ..
//!   [`MAX_TEMPERATURE_K`] (colours bluer than a 40 000 K blackbody, such as the procedural
//!   sky's blue and cyan, are given that temperature; a pure red comes out at 600 K, grey at
//!   9600 K);
//! - the pixel's value divided by `B_nu(T)` in each channel (its scale and its departure from a
//!   blackbody: the same in all three channels for a blackbody sky) stays as it is.
//!
//! A blackbody shifts to a blackbody: `g^3 B_{nu/g}(T) = B_nu(g T)`, so each channel is
//! multiplied by `B_nu(g T) / B_nu(T) = expm1(x) / expm1(x / g)` with `x = h nu / k T`. That
//! factor increases with `g` in every channel (from 0 to infinity, 1 at `g = 1`) and faster the
//! higher the channel's frequency, so at every `g` a blueshift (`g > 1`) brightens the pixel and
//! moves it toward blue, a redshift (`g < 1`) dims it and moves it toward red. A sky whose
//! spectrum is a blackbody between the two temperature limits is shifted exactly; any other
//! colour is shifted as the blackbody of its colour temperature would be. The cost is a
//! Newton solve for `T` (a few iterations) and three exponentials per pixel. A channel at 0 is
//! taken as [`LINEAR_FLOOR`]. Values above the display's white are clipped.
//!
//! **Intensity.** The colour of a pixel is the sky averaged over the pixel's footprint on the
//! sky (the parallelogram that the thin bundle of rays through the pixel maps to, from the
//! Jacobi fields of [`crate::bundle`]), sampled at [`FOOTPRINT_SAMPLES`]² points and averaged in
//! linear light. Surface brightness is conserved, so this is what a camera with that pixel
//! would measure: a star smaller than the footprint is diluted over it, and a star whose images
//! are magnified covers more pixels, so its total flux in the picture is multiplied by the
//! magnification `mu`, as for a point source.

/// The wavelengths (nanometres) taken as the frequencies of the red, green and blue channels:
/// the dominant wavelengths of the sRGB primaries.
pub const CHANNEL_WAVELENGTH_NM: [f64; 3] = [612.0, 549.0, 465.0];

/// `h c / k` in nanometre kelvin (the second radiation constant, CODATA 2018): a wavelength
/// `lambda` at temperature `T` has `h nu / k T = SECOND_RADIATION_NM_K / (lambda T)`.
pub const SECOND_RADIATION_NM_K: f64 = 1.438_776_877e7;

/// The lowest colour temperature given to a pixel (kelvin). Colours in `[0, 1]` are never this red: a
/// blue channel at the [`LINEAR_FLOOR`] under a red one at 1 gives 600 K. It bounds `h nu / k T` (at most 62),
/// so the shift factors stay finite at every `g`.
pub const MIN_TEMPERATURE_K: f64 = 500.0;

/// The highest colour temperature given to a pixel (kelvin): colours bluer than this blackbody
/// (blue-to-red ratio above 1.56; the limit of infinite temperature is `(612 / 465)^2 = 1.73`)
/// are shifted as this blackbody is, so they still turn bluer with `g` (a ratio change of 6%
/// from `g = 1` to 2).
pub const MAX_TEMPERATURE_K: f64 = 40_000.0;

/// The smallest linear channel value used (a channel at 0 is taken as this, so the colour
/// temperature stays finite; well below the darkest non-zero 8-bit value, 3e-4).
pub const LINEAR_FLOOR: f64 = 1e-5;

/// Footprint samples per side for the intensity effect.
pub const FOOTPRINT_SAMPLES: usize = 4;

/// sRGB 8-bit to linear light in `[0, 1]` (IEC 61966-2-1).
pub fn srgb_to_linear(c: u8) -> f64 {
    let v = c as f64 / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light to sRGB 8-bit, clipping to `[0, 1]` first.
pub fn linear_to_srgb(v: f64) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// `h nu / k` of each channel, in kelvin.
fn channel_kelvin() -> [f64; 3] {
    CHANNEL_WAVELENGTH_NM.map(|l| SECOND_RADIATION_NM_K / l)
}

/// `ln(e^y - 1)` for `y > 0`, without overflow.
fn ln_expm1(y: f64) -> f64 {
    if y > 30.0 {
        y + (-(-y).exp()).ln_1p()
    } else {
        y.exp_m1().ln()
    }
}

/// `ln(B_blue / B_red)` of a blackbody at inverse temperature `u = 1 / T` (point samples at the
/// channel frequencies), and its derivative in `u`. Decreasing in `u`, from `2 ln(612 / 465)`
/// at `u = 0`.
fn ln_blue_red(u: f64) -> (f64, f64) {
    let [kr, _, kb] = channel_kelvin();
    let lr = CHANNEL_WAVELENGTH_NM[0] / CHANNEL_WAVELENGTH_NM[2];
    let value = 3.0 * lr.ln() + ln_expm1(kr * u) - ln_expm1(kb * u);
    // d/du ln(e^(k u) - 1) = k / (1 - e^(-k u)).
    let slope = kr / -(-kr * u).exp_m1() - kb / -(-kb * u).exp_m1();
    (value, slope)
}

/// The colour temperature (kelvin) of a linear RGB colour: the temperature of the blackbody
/// with the same blue-to-red ratio (channels below [`LINEAR_FLOOR`] taken as it), within
/// [`MIN_TEMPERATURE_K`] .. [`MAX_TEMPERATURE_K`]. Exact for a blackbody in that range (to
/// rounding); a NaN channel counts as 0.
pub fn colour_temperature(rgb: [f64; 3]) -> f64 {
    let floor = |v: f64| if v >= LINEAR_FLOOR { v } else { LINEAR_FLOOR };
    let target = (floor(rgb[2]) / floor(rgb[0])).ln();
    let (u_lo, u_hi) = (1.0 / MAX_TEMPERATURE_K, 1.0 / MIN_TEMPERATURE_K);
    let (at_lo, _) = ln_blue_red(u_lo);
    let (at_hi, _) = ln_blue_red(u_hi);
    if !(target < at_lo) {
        return MAX_TEMPERATURE_K;
    }
    if target <= at_hi {
        return MIN_TEMPERATURE_K;
    }
    // Safeguarded Newton in u: the root stays bracketed by [lo, hi], a step leaving the
    // bracket bisects instead. Wien's law gives the start.
    let [kr, _, kb] = channel_kelvin();
    let wien =
        (3.0 * (CHANNEL_WAVELENGTH_NM[0] / CHANNEL_WAVELENGTH_NM[2]).ln() - target) / (kb - kr);
    let (mut lo, mut hi) = (u_lo, u_hi);
    let mut u = wien.clamp(lo, hi);
    for _ in 0..60 {
        let (f, df) = ln_blue_red(u);
        let f = f - target;
        if f > 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let mut next = u - f / df;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - u).abs() <= 1e-15 * u {
            u = next;
            break;
        }
        u = next;
    }
    1.0 / u
}

/// The observed linear RGB of a source of linear RGB `rgb` seen with frequency ratio
/// `g = nu_observed / nu_emitted`: each channel times `B_nu(g T) / B_nu(T)` at the pixel's
/// [`colour_temperature`] `T` (module documentation). Increasing in `g` in every channel, the
/// blue-to-red ratio too; `g` not finite and positive gives black.
pub fn shift_linear(rgb: [f64; 3], g: f64) -> [f64; 3] {
    if g == 1.0 {
        return rgb;
    }
    if !(g.is_finite() && g > 0.0) {
        return [0.0; 3];
    }
    let u = 1.0 / colour_temperature(rgb);
    let k = channel_kelvin();
    std::array::from_fn(|c| {
        let x = k[c] * u;
        let v = if rgb[c] >= LINEAR_FLOOR {
            rgb[c]
        } else {
            LINEAR_FLOOR
        };
        v * (ln_expm1(x) - ln_expm1(x / g)).exp()
    })
}

/// [`shift_linear`] on an 8-bit sRGB colour.
pub fn shift_srgb(rgb: [u8; 3], g: f64) -> [u8; 3] {
    if g == 1.0 {
        return rgb;
    }
    shift_linear(rgb.map(srgb_to_linear), g).map(linear_to_srgb)
}

/// The mean linear colour of `sample` over a pixel's footprint on the sky, at
/// [`FOOTPRINT_SAMPLES`]² points in the middle of equal cells of the parallelogram.
pub fn footprint_average(
    sample: impl Fn(&[f64; 3]) -> [f64; 3],
    fp: &crate::bundle::Footprint,
) -> [f64; 3] {
    let k = FOOTPRINT_SAMPLES;
    let mut sum = [0.0; 3];
    for a in 0..k {
        for b in 0..k {
            let u = (a as f64 + 0.5) / k as f64 - 0.5;
            let v = (b as f64 + 0.5) / k as f64 - 0.5;
            let c = sample(&fp.at(u, v));
            for i in 0..3 {
                sum[i] += c[i];
            }
        }
    }
    sum.map(|s| s / (k * k) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Planck's `B_nu(T)` at wavelength `lambda` (nm), up to a constant: `nu^3 / expm1(h nu / k T)`
    /// with `nu = 1 / lambda`. Written out here, independently of the module's helpers.
    fn planck(lambda_nm: f64, t: f64) -> f64 {
        let nu = 1.0 / lambda_nm;
        nu.powi(3) / (1.438_776_877e7 * nu / t).exp_m1()
    }

    /// The sky colour of a blackbody at `t`, scaled so that its brightest channel is `peak`.
    fn blackbody_rgb(t: f64, peak: f64) -> [f64; 3] {
        let b = CHANNEL_WAVELENGTH_NM.map(|l| planck(l, t));
        let m = b.iter().cloned().fold(0.0, f64::max);
        b.map(|v| peak * v / m)
    }

    /// Log-spaced ratios from 0.05 to 20.
    fn ratios(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| (0.05f64.ln() + (400.0f64).ln() * i as f64 / (n - 1) as f64).exp())
            .collect()
    }

    #[test]
    fn srgb_round_trips() {
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(c)), c);
        }
    }

    #[test]
    fn no_shift_changes_nothing() {
        for c in [[0, 0, 0], [10, 200, 30], [255, 255, 255], [40, 41, 42]] {
            assert_eq!(shift_srgb(c, 1.0), c);
        }
    }

    #[test]
    fn blackbody_skies_shift_exactly() {
        // I_o(nu) = g^3 I_e(nu / g), evaluated at the channel frequencies: the light now seen in
        // a channel left the sky at the wavelength lambda g.
        let mut worst = 0.0f64;
        // (Down to 800 K: a redder blackbody's blue channel at this scale is below LINEAR_FLOOR.)
        for t in [800.0, 1500.0, 3000.0, 5800.0, 9600.0, 20_000.0, 39_000.0] {
            let rgb = blackbody_rgb(t, 0.3);
            assert!((colour_temperature(rgb) - t).abs() < 1e-9 * t, "T = {t}");
            for g in ratios(41) {
                let out = shift_linear(rgb, g);
                for c in 0..3 {
                    let l = CHANNEL_WAVELENGTH_NM[c];
                    let want = rgb[c] * g.powi(3) * planck(l * g, t) / planck(l, t);
                    if want < 1e-200 {
                        // The truth's exponential underflows; the shift must be as dark.
                        assert!(out[c] < 1e-200, "T = {t}, g = {g}, channel {c}: {}", out[c]);
                        continue;
                    }
                    let err = (out[c] - want).abs() / want;
                    worst = worst.max(err);
                    assert!(
                        err < 1e-9,
                        "T = {t}, g = {g}, channel {c}: {} vs {want}",
                        out[c]
                    );
                }
            }
        }
        eprintln!("blackbody skies: worst relative error {worst:.1e}");
    }

    /// Colours from every corner of the cube: primaries, greys, the procedural sky's octants,
    /// and a spread of 8-bit colours.
    fn test_colours() -> Vec<[u8; 3]> {
        let mut v = vec![
            [0, 0, 0],
            [255, 255, 255],
            [255, 0, 0],
            [0, 255, 0],
            [0, 0, 255],
            [1, 0, 0],
            [0, 0, 1],
            [200, 70, 70],
            [70, 170, 80],
            [80, 100, 210],
            [215, 185, 60],
            [170, 80, 190],
            [60, 185, 185],
            [235, 135, 50],
            [160, 160, 160],
        ];
        for r in (0..=255).step_by(51) {
            for g in (0..=255).step_by(51) {
                for b in (0..=255).step_by(51) {
                    v.push([r as u8, g as u8, b as u8]);
                }
            }
        }
        v
    }

    #[test]
    fn blueshift_brightens_and_blues_redshift_dims_and_reddens() {
        let gs = ratios(400);
        for c8 in test_colours() {
            let rgb = c8.map(srgb_to_linear);
            let mut prev: Option<([f64; 3], f64)> = None;
            for &g in &gs {
                let out = shift_linear(rgb, g);
                assert!(
                    out.iter().all(|v| v.is_finite() && *v >= 0.0),
                    "{c8:?} g = {g}: {out:?}"
                );
                // Each channel, hence any brightness, rises with g; the blue-to-red ratio too
                // (compared where neither channel has underflowed to 0).
                if let Some((p, p_ratio)) = prev {
                    for c in 0..3 {
                        assert!(
                            out[c] > p[c] || (out[c] == 0.0 && p[c] == 0.0),
                            "{c8:?} channel {c} falls from {} to {} at g = {g}",
                            p[c],
                            out[c]
                        );
                    }
                    if out[0] > 1e-290 && out[2] > 1e-290 && p[0] > 1e-290 && p[2] > 1e-290 {
                        let ratio = out[2] / out[0];
                        assert!(
                            ratio > p_ratio * (1.0 + 1e-6),
                            "{c8:?}: blue/red falls from {p_ratio} to {ratio} at g = {g}"
                        );
                    }
                }
                prev = Some((out, out[2] / out[0]));
                // Brighter than the sky above g = 1, dimmer below.
                let floor = rgb.map(|v| v.max(LINEAR_FLOOR));
                for c in 0..3 {
                    if g > 1.0 {
                        assert!(out[c] > floor[c], "{c8:?} g = {g} channel {c}");
                    } else {
                        assert!(out[c] < floor[c], "{c8:?} g = {g} channel {c}");
                    }
                }
            }
        }
    }

    #[test]
    fn grey_turns_red_when_redshifted_and_blue_when_blueshifted() {
        let grey = [0.2; 3];
        let r = shift_linear(grey, 0.7);
        assert!(r[0] > 1.3 * r[2] && r[0] < 0.2, "{r:?}");
        let b = shift_linear(grey, 1.4);
        assert!(b[2] > 1.2 * b[0] && b[0] > 0.2, "{b:?}");
        // Near g = 1 the shift is continuous.
        let near = shift_linear(grey, 1.0 + 1e-9);
        assert!(near.iter().all(|v| (v - 0.2).abs() < 1e-8), "{near:?}");
    }

    #[test]
    fn bad_ratios_are_black_not_nan() {
        assert_eq!(shift_srgb([100, 100, 100], f64::NAN), [0, 0, 0]);
        assert_eq!(shift_srgb([100, 100, 100], -1.0), [0, 0, 0]);
        assert_eq!(shift_srgb([100, 100, 100], f64::INFINITY), [0, 0, 0]);
        let out = shift_linear([f64::NAN, 0.5, f64::INFINITY], 2.0);
        assert!(out[0].is_finite() && out[1].is_finite(), "{out:?}");
    }
}
