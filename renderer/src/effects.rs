//! What the `[effects]` of a scene do to a pixel's colour.
//!
//! **Redshift.** A photon that left the sky with frequency `nu_e` reaches the camera with
//! `nu_o = g nu_e`, and `I_nu / nu^3` is the same at both ends (Liouville), so the camera sees
//! `I_o(nu) = g^3 I_e(nu / g)`: colours slide along the spectrum and brightness changes with
//! them. An RGB sky only gives the spectrum at three frequencies, so each pixel's spectrum is
//! taken to be the power law through its channels: the linear (sRGB-decoded) value of a channel
//! is `I_nu` at the channel's frequency ([`CHANNEL_WAVELENGTH_NM`]), interpolated linearly in
//! `log I` against `log nu` between channels and continued with the nearest segment's slope
//! beyond them (slopes limited to ±[`MAX_SLOPE`]). A sky whose spectrum really is a power law
//! `I_nu ~ nu^s` is thus shifted exactly: every channel scales by `g^(3 - s)`; a flat spectrum
//! brightens by `g^3`. Values above the display's white are clipped.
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

/// The steepest spectral slope `d log I / d log nu` used to continue a spectrum beyond the
/// blue or red channel (a channel near zero would otherwise give an unbounded slope).
pub const MAX_SLOPE: f64 = 6.0;

/// The smallest linear channel value used in the spectrum's logarithm (a channel at 0 is
/// taken as this, so `log` stays finite; well below the darkest non-zero 8-bit value, 3e-4).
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

/// `log nu` of each channel, up to a common constant (`nu ~ 1 / lambda`).
fn log_nu() -> [f64; 3] {
    CHANNEL_WAVELENGTH_NM.map(|l| -l.ln())
}

/// The observed linear RGB of a source of linear RGB `rgb` seen with frequency ratio
/// `g = nu_observed / nu_emitted` (module documentation: `I_o(nu) = g^3 I_e(nu / g)` on the
/// power-law spectrum through the three channels).
pub fn shift_linear(rgb: [f64; 3], g: f64) -> [f64; 3] {
    if g == 1.0 {
        return rgb;
    }
    if !(g.is_finite() && g > 0.0) {
        return [0.0; 3];
    }
    let x = log_nu();
    let y = rgb.map(|v| v.max(LINEAR_FLOOR).ln());
    // Segments red-green and green-blue (x increases from red to blue).
    let slope = |i: usize| ((y[i + 1] - y[i]) / (x[i + 1] - x[i])).clamp(-MAX_SLOPE, MAX_SLOPE);
    let (s0, s1) = (slope(0), slope(1));
    let log_i = |xq: f64| {
        if xq <= x[1] {
            y[1] + s0 * (xq - x[1])
        } else {
            y[1] + s1 * (xq - x[1])
        }
    };
    let lg = g.ln();
    std::array::from_fn(|c| {
        // A channel whose source value is exactly 0 stays 0 only if g leaves it in place; the
        // power law through the floor gives it a tiny positive value otherwise, as it should.
        (3.0 * lg + log_i(x[c] - lg)).exp()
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
    fn power_law_spectra_shift_exactly() {
        let x = log_nu();
        for s in [-2.0, 0.0, 1.0, 3.0] {
            // I_nu = 0.01 nu^s (in units where nu = 1/lambda in 1/nm, rescaled to ~0.01).
            let rgb: [f64; 3] = std::array::from_fn(|c| 0.01 * (s * (x[c] - x[1])).exp());
            for g in [0.3, 0.8, 1.25, 4.0] {
                let out = shift_linear(rgb, g);
                for c in 0..3 {
                    let want = rgb[c] * g.powf(3.0 - s);
                    assert!(
                        (out[c] - want).abs() < 1e-12 * want,
                        "s = {s}, g = {g}, channel {c}: {} vs {want}",
                        out[c]
                    );
                }
            }
        }
    }

    #[test]
    fn redshift_reddens_and_blueshift_blues() {
        // A grey source: flat spectrum, so only brightness changes...
        let grey = [0.2; 3];
        let dim = shift_linear(grey, 0.5);
        assert!(dim.iter().all(|v| (v - 0.2 * 0.125).abs() < 1e-12));
        // ...while a spectrum peaked in the green turns red when redshifted (the red channel
        // now sees light emitted near the peak, the blue channel light from beyond it) and blue
        // when blueshifted.
        let green = [0.1, 0.3, 0.1];
        let r = shift_linear(green, 0.9);
        assert!(r[0] > 1.5 * r[2], "{r:?}");
        let b = shift_linear(green, 1.1);
        assert!(b[2] > 1.5 * b[0], "{b:?}");
    }

    #[test]
    fn bad_ratios_are_black_not_nan() {
        assert_eq!(shift_srgb([100, 100, 100], f64::NAN), [0, 0, 0]);
        assert_eq!(shift_srgb([100, 100, 100], -1.0), [0, 0, 0]);
    }
}
