//! The celestial sphere: an equirectangular image, the built-in procedural sky, or a function.
//!
//! A sky direction `d` (unit, coordinate components) has polar angle `theta` from +z and
//! `phi = atan2(y, x)`; in an image of `W x H` pixels it falls at column `(phi + pi) / (2 pi) W`
//! and row `theta / pi H`, pixel centres at `+0.5`; colours are interpolated bilinearly, wrapping
//! round in longitude and clamped at the poles.
//!
//! Invariant: the procedural sky never returns pure black `(0, 0, 0)` or pure blue
//! `(0, 0, 255)` (its red channel is never below 40), so captured and undecided pixels can
//! always be told from sky.

use crate::scene::SceneError;
use image::RgbImage;
use std::f64::consts::PI;
use std::path::Path;

/// What escaped rays show.
#[derive(Clone, Debug)]
pub enum Sky {
    /// Octant colours, a 15 degree latitude/longitude grid and scattered stars.
    Procedural,
    /// An equirectangular image.
    Image(RgbImage),
    /// Any colour function of the direction (unit, Cartesian components), such as another
    /// side's sky.
    Function(fn(&[f64; 3]) -> [u8; 3]),
}

/// `(theta, phi)` of a direction (need not be unit).
pub fn angles(d: &[f64; 3]) -> (f64, f64) {
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    ((d[2] / n).clamp(-1.0, 1.0).acos(), d[1].atan2(d[0]))
}

impl Sky {
    /// Loads an equirectangular PNG or JPEG (any size).
    pub fn load(path: &Path) -> Result<Sky, SceneError> {
        let err = |reason: String| SceneError::Sky {
            path: path.to_owned(),
            reason,
        };
        let reader = image::ImageReader::open(path).map_err(|e| err(e.to_string()))?;
        let reader = reader
            .with_guessed_format()
            .map_err(|e| err(e.to_string()))?;
        let img = reader.decode().map_err(|e| err(e.to_string()))?;
        if img.width() == 0 || img.height() == 0 {
            return Err(err("the image is empty".to_owned()));
        }
        Ok(Sky::Image(img.to_rgb8()))
    }

    /// The sky a scene asks for: its `sky.image`, or the procedural one.
    pub fn for_scene(scene: &crate::scene::Scene) -> Result<Sky, SceneError> {
        match &scene.sky.image {
            Some(p) => Sky::load(p),
            None => Ok(Sky::Procedural),
        }
    }

    /// [`Sky::sample`] as linear light (sRGB decoded), for averaging.
    pub fn sample_linear(&self, d: &[f64; 3]) -> [f64; 3] {
        self.sample(d).map(crate::effects::srgb_to_linear)
    }

    /// The colour in direction `d` (coordinate components; need not be unit).
    pub fn sample(&self, d: &[f64; 3]) -> [u8; 3] {
        match self {
            Sky::Procedural => procedural(d),
            Sky::Image(img) => {
                let (theta, phi) = angles(d);
                bilinear(img, theta, phi)
            }
            Sky::Function(f) => {
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                f(&[d[0] / n, d[1] / n, d[2] / n])
            }
        }
    }
}

/// Bilinear lookup at `(theta, phi)` in an equirectangular image.
pub fn bilinear(img: &RgbImage, theta: f64, phi: f64) -> [u8; 3] {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let u = (phi + PI) / (2.0 * PI) * w as f64 - 0.5;
    let v = theta / PI * h as f64 - 0.5;
    let (u0, v0) = (u.floor(), v.floor());
    let (fu, fv) = (u - u0, v - v0);
    let col = |c: i64| c.rem_euclid(w) as u32;
    let row = |r: i64| r.clamp(0, h - 1) as u32;
    let (c0, c1) = (col(u0 as i64), col(u0 as i64 + 1));
    let (r0, r1) = (row(v0 as i64), row(v0 as i64 + 1));
    let mut out = [0u8; 3];
    for (ch, o) in out.iter_mut().enumerate() {
        let p = |c, r| img.get_pixel(c, r).0[ch] as f64;
        let top = p(c0, r0) * (1.0 - fu) + p(c1, r0) * fu;
        let bottom = p(c0, r1) * (1.0 - fu) + p(c1, r1) * fu;
        *o = (top * (1.0 - fv) + bottom * fv).round().clamp(0.0, 255.0) as u8;
    }
    out
}

/// One colour per octant (sign of x, y, z): index `(x >= 0) + 2 (y >= 0) + 4 (z >= 0)`.
const OCTANTS: [[f64; 3]; 8] = [
    [200.0, 70.0, 70.0],   // -x -y -z  red
    [70.0, 170.0, 80.0],   // +x -y -z  green
    [80.0, 100.0, 210.0],  // -x +y -z  blue-violet
    [215.0, 185.0, 60.0],  // +x +y -z  yellow
    [170.0, 80.0, 190.0],  // -x -y +z  purple
    [60.0, 185.0, 185.0],  // +x -y +z  cyan
    [235.0, 135.0, 50.0],  // -x +y +z  orange
    [160.0, 160.0, 160.0], // +x +y +z  grey
];

const GRID_DEG: f64 = 15.0;
const LINE_DEG: f64 = 0.35;
const STAR_CELLS: f64 = 90.0;

fn hash(mut v: u64) -> u64 {
    // splitmix64 finaliser: deterministic and well mixed.
    v = v.wrapping_add(0x9e37_79b9_7f4a_7c15);
    v = (v ^ (v >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    v = (v ^ (v >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    v ^ (v >> 31)
}

fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Star brightness in `[0, 1]` at unit direction `d`: one candidate star per cell of a cube
/// lattice of spacing `1 / STAR_CELLS`, present in 6% of cells, jittered inside its cell.
fn star(d: &[f64; 3]) -> f64 {
    let q = d.map(|c| c * STAR_CELLS);
    let cell = q.map(|c| c.floor());
    let key = cell.iter().fold(0u64, |k, &c| hash(k ^ (c as i64 as u64)));
    if unit(key) > 0.06 {
        return 0.0;
    }
    let centre: [f64; 3] =
        std::array::from_fn(|i| cell[i] + 0.2 + 0.6 * unit(hash(key + i as u64 + 1)));
    let dist = ((0..3).map(|i| (q[i] - centre[i]).powi(2)).sum::<f64>()).sqrt();
    let radius = 0.12 + 0.2 * unit(hash(key + 7));
    (2.0 * (1.0 - dist / radius)).clamp(0.0, 1.0)
}

/// The built-in sky at direction `d`.
pub fn procedural(d: &[f64; 3]) -> [u8; 3] {
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let d = [d[0] / n, d[1] / n, d[2] / n];
    let (theta, phi) = angles(&d);
    let oct = (d[0] >= 0.0) as usize + 2 * (d[1] >= 0.0) as usize + 4 * (d[2] >= 0.0) as usize;
    let base = OCTANTS[oct];
    // Gentle shading with latitude so that lensing shows as well as distortion.
    let shade = 0.8 + 0.2 * (3.0 * theta).cos();
    let mut c = base.map(|v| v * shade);
    let off = |angle_deg: f64| {
        let m = angle_deg.rem_euclid(GRID_DEG);
        m.min(GRID_DEG - m)
    };
    let lat = off(theta.to_degrees());
    // Longitude lines measured as an angle on the sky (they converge at the poles).
    let lon = off(phi.to_degrees()) * theta.sin();
    if lat < LINE_DEG || lon < LINE_DEG {
        c = c.map(|v| 0.35 * v + 0.65 * 245.0);
    }
    let s = star(&d);
    if s > 0.0 {
        c = c.map(|v| (1.0 - s) * v + s * 255.0);
    }
    [
        c[0].round().max(40.0) as u8,
        c[1].round().max(40.0) as u8,
        c[2].round() as u8,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn procedural_is_never_black_or_blue() {
        let (nt, np) = (720, 1440);
        let mut distinct = std::collections::HashSet::new();
        let mut stars = 0;
        for it in 0..=nt {
            let theta = it as f64 / nt as f64 * PI;
            for ip in 0..np {
                let phi = ip as f64 / np as f64 * 2.0 * PI - PI;
                let d = [
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ];
                let c = procedural(&d);
                assert_ne!(c, [0, 0, 0], "pure black at theta {theta} phi {phi}");
                assert_ne!(c, [0, 0, 255], "pure blue at theta {theta} phi {phi}");
                distinct.insert(c);
                stars += (c[0] > 240 && c[1] > 240 && c[2] > 240) as usize;
            }
        }
        assert!(distinct.len() > 100, "the sky should vary");
        assert!(stars > 50, "stars should be visible, found {stars}");
    }

    #[test]
    fn octants_differ() {
        let mut seen = std::collections::HashSet::new();
        for s in 0..8 {
            let d = [
                if s & 1 != 0 { 0.55 } else { -0.55 },
                if s & 2 != 0 { 0.62 } else { -0.62 },
                if s & 4 != 0 { 0.56 } else { -0.56 },
            ];
            let oct =
                (d[0] >= 0.0) as usize + 2 * (d[1] >= 0.0) as usize + 4 * (d[2] >= 0.0) as usize;
            assert_eq!(oct, s);
            seen.insert(OCTANTS[oct].map(|v| v as u32));
        }
        assert_eq!(seen.len(), 8);
    }

    fn checker() -> RgbImage {
        // 4 x 2: column c, row r has red = 10 + 60 c, green = 100 r.
        RgbImage::from_fn(4, 2, |c, r| {
            image::Rgb([(10 + 60 * c) as u8, (100 * r) as u8, 7])
        })
    }

    #[test]
    fn lookup_hits_pixel_centres() {
        let img = checker();
        // Centre of column c: phi = (c + 0.5) / 4 * 2 pi - pi; row r: theta = (r + 0.5) / 2 * pi.
        for c in 0..4 {
            for r in 0..2 {
                let phi = (c as f64 + 0.5) / 4.0 * 2.0 * PI - PI;
                let theta = (r as f64 + 0.5) / 2.0 * PI;
                assert_eq!(
                    bilinear(&img, theta, phi),
                    img.get_pixel(c, r).0,
                    "pixel ({c}, {r})"
                );
            }
        }
    }

    #[test]
    fn lookup_interpolates_and_wraps() {
        let img = checker();
        // The centre of row 0.
        let theta = 0.25 * PI;
        // Halfway between columns 1 and 2.
        assert_eq!(bilinear(&img, theta, 0.0)[0], 100);
        // phi = pi (right edge) is halfway between the last and the first column: (190 + 10) / 2.
        assert_eq!(bilinear(&img, theta, PI)[0], 100);
        assert_eq!(bilinear(&img, theta, -PI)[0], 100);
        // Between the rows' centres, at the equator: green 50; at the poles clamped.
        let phi = 0.5 / 4.0 * 2.0 * PI - PI;
        assert_eq!(bilinear(&img, 0.5 * PI, phi)[1], 50);
        assert_eq!(bilinear(&img, 0.0, phi)[1], 0);
        assert_eq!(bilinear(&img, PI, phi)[1], 100);
    }

    #[test]
    fn sample_uses_direction_angles() {
        let sky = Sky::Image(checker());
        // +x: phi = 0, theta = pi/2.
        assert_eq!(
            sky.sample(&[2.0, 0.0, 0.0]),
            bilinear(&checker(), 0.5 * PI, 0.0)
        );
        // -y: phi = -pi/2 -> column 1 centre... (u = 0.5) between columns 0 and 1.
        let c = sky.sample(&[0.0, -1.0, 0.0]);
        assert_eq!(c[0], 40);
    }
}
