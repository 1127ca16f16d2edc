//! Kerr shadows against Bardeen's critical curve.
//!
//! A static camera at 1000 M in the equatorial plane (inclination 90 degrees) looks at a Kerr
//! hole (spin along +z, so the image's up is the spin axis and its right is +y). The shadow's
//! edge is found by bisection on single rays (much more precise and cheaper than an image):
//! along the central row (the equator, `beta = 0`), along the central column (`alpha = 0`) and
//! along the column through the top of the critical curve. Its width, its height and the
//! offset of its centre must match the analytic curve within 1%.
//!
//! The critical curve (Bardeen 1973; Chandrasekhar, *The Mathematical Theory of Black Holes*,
//! section 64), M = 1: spherical photon orbits of radius `r` in `[r_ph+, r_ph-]`,
//! `r_ph± = 2 (1 + cos(2/3 arccos(∓a)))`, have
//! `xi(r) = (r^2 (3 - r) - a^2 (r + 1)) / (a (r - 1))` and
//! `eta(r) = r^3 (4 a^2 - r (r - 3)^2) / (a^2 (r - 1)^2)`; an observer at inclination `i` sees
//! them at `alpha = -xi / sin i`, `beta = ±sqrt(eta + a^2 cos^2 i - xi^2 cot^2 i)`, here
//! `alpha = -xi`, `beta = ±sqrt(eta)`. `alpha` grows toward the image's right (+y): the
//! prograde orbit `r_ph+` appears on the left, at `alpha = -xi(r_ph+)`, close to the centre, and
//! the edge there is nearly straight: the side of the hole that moves toward the camera (at -y
//! a hole spinning about +z moves toward +x, the camera) is flattened, and the shadow's centre
//! is displaced toward +alpha.
//!
//! The measured edge at image-plane coordinate `u = tan(angle)` is converted to an impact
//! parameter with the static observer's `b = r sin(angle) / sqrt(1 - 2M/r)` (exact for
//! Schwarzschild, good to O(aM/r^2) here).

use kernels::kerr::{Kerr, KerrParams};
use renderer::scene::CameraSettings;
use renderer::trace::{trace, Fate, TraceSettings, Traced, FREEZE_FACTOR};
use renderer::Camera;

const R_OBS: f64 = 1000.0;

struct Critical {
    a: f64,
}

impl Critical {
    fn xi(&self, r: f64) -> f64 {
        let a = self.a;
        (r * r * (3.0 - r) - a * a * (r + 1.0)) / (a * (r - 1.0))
    }
    fn eta(&self, r: f64) -> f64 {
        let a = self.a;
        r.powi(3) * (4.0 * a * a - r * (r - 3.0).powi(2)) / (a * a * (r - 1.0).powi(2))
    }
    fn radii(&self) -> (f64, f64) {
        let f = |s: f64| 2.0 * (1.0 + ((2.0 / 3.0) * (s * self.a).acos()).cos());
        (f(-1.0), f(1.0))
    }
    /// `alpha` of the left (prograde) and right (retrograde) edge on the row `beta = 0`.
    fn row(&self) -> (f64, f64) {
        let (r1, r2) = self.radii();
        (-self.xi(r1), -self.xi(r2))
    }
    /// `beta` where the curve crosses `alpha = 0`.
    fn column(&self) -> f64 {
        // xi decreases from xi(r1) > 0 to xi(r2) < 0.
        let (mut lo, mut hi) = self.radii();
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.xi(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.eta(0.5 * (lo + hi)).sqrt()
    }
    /// The orbit radius of the top of the curve (largest `beta`).
    fn r_top(&self) -> f64 {
        let (r1, r2) = self.radii();
        let n = 20000;
        (0..=n)
            .map(|k| r1 + (r2 - r1) * k as f64 / n as f64)
            .max_by(|p, q| self.eta(*p).total_cmp(&self.eta(*q)))
            .unwrap()
    }
    /// `(alpha, beta)` of the top of the curve.
    fn top(&self) -> (f64, f64) {
        let r = self.r_top();
        (-self.xi(r), self.eta(r).sqrt())
    }
    /// `alpha` of the left and right edge on the row `beta` (below the top).
    fn row_at(&self, beta: f64) -> (f64, f64) {
        // beta(r) rises from 0 at r_ph+ to the top, then falls to 0 at r_ph-.
        let solve = |mut lo: f64, mut hi: f64| {
            let rising = self.eta(hi) > self.eta(lo);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if (self.eta(mid) < beta * beta) == rising {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            -self.xi(0.5 * (lo + hi))
        };
        let (r1, r2) = self.radii();
        let rt = self.r_top();
        (solve(r1, rt), solve(rt, r2))
    }
}

struct Shooter {
    kerr: Kerr,
    camera: Camera,
    settings: TraceSettings,
}

impl Shooter {
    fn new(spin: f64) -> Shooter {
        let kerr = Kerr {
            params: KerrParams { M: 1.0, a: spin },
        };
        let camera = Camera::new(
            &kerr,
            &CameraSettings {
                position: [R_OBS, 0.0, 0.0],
                ..CameraSettings::default()
            },
        )
        .unwrap();
        // The render's default escape radius: max(1000 M, 10 x the camera's distance).
        let settings = TraceSettings::new(1e-8, 100_000, 10.0 * R_OBS, [0.0; 3], 1.0);
        Shooter {
            kerr,
            camera,
            settings,
        }
    }

    /// The ray through image-plane point `(u, v)` (right, up; `tan` of the angles).
    fn shoot(&self, u: f64, v: f64) -> Traced {
        let n = (1.0 + u * u + v * v).sqrt();
        let k = self.camera.ray(&[1.0 / n, u / n, v / n]);
        let t = trace(
            &self.kerr,
            self.camera.x,
            self.camera.covariant(&k),
            &self.settings,
        );
        assert!(
            t.fate == Fate::Escaped || t.fate == Fate::Captured,
            "({u}, {v}): {:?}",
            t.fate
        );
        t
    }

    /// The shadow's edge along the ray of image-plane points `s (du, dv) + (u0, v0)`, `s > 0`,
    /// starting inside: `s` where the fate changes, to `precision` (image-plane units), and the
    /// escaped ray closest to it.
    fn edge(&self, (u0, v0): (f64, f64), (du, dv): (f64, f64), precision: f64) -> (f64, Traced) {
        let (mut lo, mut hi) = (0.0, 0.02);
        assert_eq!(
            self.shoot(u0, v0).fate,
            Fate::Captured,
            "the start must be in the shadow"
        );
        let mut outside = self.shoot(u0 + hi * du, v0 + hi * dv);
        assert_eq!(outside.fate, Fate::Escaped);
        while hi - lo > precision {
            let mid = 0.5 * (lo + hi);
            let t = self.shoot(u0 + mid * du, v0 + mid * dv);
            if t.fate == Fate::Escaped {
                hi = mid;
                outside = t;
            } else {
                lo = mid;
            }
        }
        (0.5 * (lo + hi), outside)
    }
}

/// Image-plane coordinate to impact parameter, and back.
fn b_of(u: f64) -> f64 {
    R_OBS * u.atan().sin() / (1.0 - 2.0 / R_OBS).sqrt()
}
fn u_of(b: f64) -> f64 {
    (b * (1.0 - 2.0 / R_OBS).sqrt() / R_OBS).asin().tan()
}

fn check(spin: f64) {
    let curve = Critical { a: spin };
    let shooter = Shooter::new(spin);
    // 1e-7 in u is 1e-4 M in impact parameter.
    let p = 1e-7;
    let (left, _) = shooter.edge((0.0, 0.0), (-1.0, 0.0), p);
    let (right, _) = shooter.edge((0.0, 0.0), (1.0, 0.0), p);
    let (up, _) = shooter.edge((0.0, 0.0), (0.0, 1.0), p);
    let (down, _) = shooter.edge((0.0, 0.0), (0.0, -1.0), p);
    let (alpha_top, beta_top) = curve.top();
    let (top, _) = shooter.edge((u_of(alpha_top), 0.0), (0.0, 1.0), p);

    let (al, ar) = (-b_of(left), b_of(right));
    let (want_l, want_r) = curve.row();
    let width = ar - al;
    let want_width = want_r - want_l;
    let centre = 0.5 * (al + ar);
    let want_centre = 0.5 * (want_l + want_r);
    let height0 = b_of(up) + b_of(down);
    let want_height0 = 2.0 * curve.column();
    let height = 2.0 * b_of(top);
    let want_height = 2.0 * beta_top;
    eprintln!(
        "spin {spin}: edges alpha {al:.5} .. {ar:.5} (Bardeen {want_l:.5} .. {want_r:.5}); \
         width {width:.5} ({want_width:.5}); centre {centre:.5} ({want_centre:.5}); \
         height at alpha = 0 {height0:.5} ({want_height0:.5}); height {height:.5} ({want_height:.5} at alpha {alpha_top:.4})"
    );
    let rel = |m: f64, w: f64| ((m - w) / w).abs();
    assert!(
        rel(width, want_width) < 0.01,
        "width {width} vs {want_width}"
    );
    assert!(
        rel(centre, want_centre) < 0.01,
        "centre offset {centre} vs {want_centre}"
    );
    assert!(
        rel(height0, want_height0) < 0.01,
        "height at alpha = 0: {height0} vs {want_height0}"
    );
    assert!(
        rel(height, want_height) < 0.01,
        "height {height} vs {want_height}"
    );
    // Up and down are mirror images (the equatorial plane is a plane of symmetry).
    assert!((up - down).abs() < 2.0 * p);
    // Flattened on the side moving toward the camera: the left edge is the near one and the
    // centre is displaced to the right; halfway up, both edges are where the curve puts them,
    // and the left edge has moved inward by less than the right one (it is the flatter side).
    assert!(-al < ar && centre > 0.1 * width / 2.0);
    let beta_half = 0.5 * want_height0 / 2.0;
    let v = u_of(beta_half);
    let (l_half, _) = shooter.edge((0.0, v), (-1.0, 0.0), p);
    let (r_half, _) = shooter.edge((0.0, v), (1.0, 0.0), p);
    let (al_half, ar_half) = (-b_of(l_half), b_of(r_half));
    let (wl_half, wr_half) = curve.row_at(beta_half);
    eprintln!("  at beta {beta_half:.4}: alpha {al_half:.5} .. {ar_half:.5} (Bardeen {wl_half:.5} .. {wr_half:.5})");
    assert!(
        (al_half - wl_half).abs() < 0.01 * want_width
            && (ar_half - wr_half).abs() < 0.01 * want_width
    );
    let (inward_l, inward_r) = (al_half - al, ar - ar_half);
    assert!(
        inward_l > 0.0 && inward_l < inward_r,
        "left edge moves in by {inward_l}, right by {inward_r}"
    );
}

#[test]
fn shadow_matches_bardeen_spin_0_9() {
    check(0.9);
}

#[test]
fn shadow_matches_bardeen_spin_0_998() {
    check(0.998);
}

/// Within 1e-4 of extremal: the prograde photon orbit is 0.03 M outside the horizon.
#[test]
fn shadow_matches_bardeen_spin_0_9999() {
    check(0.9999);
}

/// The freeze rule's safety margin (see `renderer::trace`): rays that escape after grazing the
/// prograde photon orbit of a spin-0.998 hole, 1e-13 in image-plane units (1e-10 M in impact
/// parameter) from the critical curve, never have their `dx^0/dλ` grow by more than a tenth of
/// [`FREEZE_FACTOR`]; the rays just inside are still caught (by the freeze rule, since they
/// approach the horizon only asymptotically in these coordinates).
#[test]
fn freeze_rule_has_a_margin_at_the_prograde_edge() {
    let shooter = Shooter::new(0.998);
    let (edge, outside) = shooter.edge((0.0, 0.0), (-1.0, 0.0), 1e-13);
    eprintln!(
        "prograde edge at u = {edge}: escaped ray grew dx^0/dλ by {:.1} in {} steps",
        outside.max_rate, outside.steps
    );
    assert!(
        outside.max_rate < FREEZE_FACTOR / 10.0,
        "{}",
        outside.max_rate
    );
    assert!(
        outside.max_rate > 10.0,
        "the bisection should have reached the photon orbit"
    );
    let inside = shooter.shoot(-(edge - 1e-12), 0.0);
    assert_eq!(inside.fate, Fate::Captured);
}
