//! Two holes. A circular binary with spins along its orbit's axis is helically symmetric: its
//! metric is unchanged by `t -> t + Δt` together with the rotation by `ω Δt` about the axis.
//! So along every photon `p_t + ω p_φ` is conserved (`p_φ = x p_y - y p_x`), while the energy
//! `p_t` alone is not; and from a camera on the axis the picture a quarter period later is
//! the first picture turned by 90 degrees. Two holes far apart each cast nearly the shadow of
//! a lone hole.

use kernels::Spacetime;
use renderer::exact::Schwarzschild;
use renderer::holes::{superposition, HoleKernel};
use renderer::ode::Dopri5;
use renderer::trace::{trace, PhotonNorm, TraceSettings, FREEZE_FACTOR};
use renderer::{render_scene, Camera, Fate, RenderOptions, Scene, Sky};
use std::f64::consts::FRAC_PI_2;

/// The orbital angular velocity of a Newtonian circular binary of total mass 1 and
/// separation 10: `sqrt(m / a^3)`.
fn omega() -> f64 {
    (1.0f64 / 1000.0).sqrt()
}

/// Two holes of masses `m` and spins `s` (about +z) on circles of radii `r` about the origin,
/// half an orbit apart, both with angular velocity [`omega`] (the centre of mass stays at the
/// origin when `m[0] r[0] = m[1] r[1]`); `camera` is the `[camera]` table's body.
fn binary(m: [f64; 2], s: [f64; 2], r: [f64; 2], camera: &str) -> Scene {
    let w = omega();
    Scene::from_toml(&format!(
        r#"
        [camera]
        {camera}
        [[black_hole]]
        mass = {:?}
        spin = {:?}
        orbit = {{ radius = {:?}, omega = {w:?}, phase_deg = 0.0 }}
        [[black_hole]]
        mass = {:?}
        spin = {:?}
        orbit = {{ radius = {:?}, omega = {w:?}, phase_deg = 180.0 }}
        "#,
        m[0], s[0], r[0], m[1], s[1], r[1]
    ))
    .unwrap()
}

/// The equal-mass binary of the helical tests: two holes of mass 0.5 and spin `spin`, 10 apart.
fn equal_binary(spin: f64, camera: &str) -> Scene {
    binary([0.5, 0.5], [spin, spin], [5.0, 5.0], camera)
}

/// `v` turned by `angle` about +z (counter-clockwise seen from +z).
fn rot(angle: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// The helical Killing energy `p_t + ω (x p_y - y p_x)` of the state `(x^a, p_a)`.
fn helical_energy(y: &[f64; 8]) -> f64 {
    y[4] + omega() * (y[1] * y[6] - y[2] * y[5])
}

fn state(x: [f64; 4], p: [f64; 4]) -> [f64; 8] {
    [x[0], x[1], x[2], x[3], p[0], p[1], p[2], p[3]]
}

/// A deterministic stream of numbers in `[0, 1)` (a 64-bit LCG's top bits).
struct Numbers(u64);

impl Numbers {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The kernels themselves: `g_ab(t + Δt, R x) = R g_ab(t, x) Rᵀ` (`R` the rotation by `ω Δt`
/// about z acting on the spatial indices), and Hamilton's equations are carried along too:
/// at the state `(t + Δt, R x, p_t, R p)` the right-hand side is `(dt, R dx, dp_t, R dp)`. For
/// both spins, at points from 1.5 to 40 M from the holes, at many times, for steps `Δt` of a
/// quarter period and others.
#[test]
fn binary_metric_is_helically_symmetric() {
    let w = omega();
    let mut rng = Numbers(7);
    for spin in [0.0, 0.5] {
        let scene = equal_binary(spin, "");
        let st = superposition(&scene.black_holes);
        let (mut worst_g, mut worst_rhs, mut n) = (0.0f64, 0.0f64, 0);
        while n < 400 {
            let t = 200.0 * rng.next() - 100.0;
            let x = [0, 1, 2].map(|_| 80.0 * rng.next() - 40.0);
            let near = scene
                .black_holes
                .iter()
                .map(|h| {
                    let c = h.position_at(t);
                    ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            // Mostly near the holes, where the metric differs most from flat space.
            if near < 1.5 || (near > 8.0 && rng.next() < 0.7) {
                continue;
            }
            n += 1;
            let dt = if n % 3 == 0 {
                FRAC_PI_2 / w
            } else {
                100.0 * rng.next() - 50.0
            };
            let a = w * dt;
            let r = |v: [f64; 3]| rot(a, v);
            let x0 = [t, x[0], x[1], x[2]];
            let rx = r(x);
            let x1 = [t + dt, rx[0], rx[1], rx[2]];
            let (g0, g1) = (st.metric(&x0), st.metric(&x1));
            // Λ g Λᵀ with Λ = diag(1, R) on the four indices.
            let (sa, ca) = a.sin_cos();
            let lam = [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, ca, -sa, 0.0],
                [0.0, sa, ca, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ];
            let want: [[f64; 4]; 4] = std::array::from_fn(|b| {
                std::array::from_fn(|c| {
                    let mut v = 0.0;
                    for d in 0..4 {
                        for e in 0..4 {
                            v += lam[b][d] * g0[d][e] * lam[c][e];
                        }
                    }
                    v
                })
            });
            let scale = g0.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()));
            for b in 0..4 {
                for c in 0..4 {
                    worst_g = worst_g.max((g1[b][c] - want[b][c]).abs() / scale);
                }
            }
            // A null momentum there (any momentum would do: the equations are covariant).
            let pd = [0, 1, 2].map(|_| 2.0 * rng.next() - 1.0);
            let p0 = [-1.0, pd[0], pd[1], pd[2]];
            let rp = r(pd);
            let p1 = [-1.0, rp[0], rp[1], rp[2]];
            let (dx0, dp0) = st.hamiltonian_rhs(&x0, &p0);
            let (dx1, dp1) = st.hamiltonian_rhs(&x1, &p1);
            let (rdx, rdp) = (r([dx0[1], dx0[2], dx0[3]]), r([dp0[1], dp0[2], dp0[3]]));
            let want_dx = [dx0[0], rdx[0], rdx[1], rdx[2]];
            let want_dp = [dp0[0], rdp[0], rdp[1], rdp[2]];
            let size = |v: &[f64; 4]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
            for b in 0..4 {
                worst_rhs = worst_rhs.max((dx1[b] - want_dx[b]).abs() / size(&dx0));
                worst_rhs = worst_rhs.max((dp1[b] - want_dp[b]).abs() / size(&dp0));
            }
        }
        println!("spin {spin}: helical asymmetry of g {worst_g:.2e}, of the rhs {worst_rhs:.2e}");
        assert!(worst_g <= 1e-12, "spin {spin}: g off by {worst_g:e}");
        assert!(worst_rhs <= 1e-12, "spin {spin}: rhs off by {worst_rhs:e}");
    }
}

/// Along the photons of the equal-mass binary, from a camera 40 M away, the helical energy
/// `p_t + ω p_φ` stays what it was at the camera to 1e-9 of the energy (the integrator's
/// tolerance is 1e-10), at every accepted step of the renderer's integrator and at the escape
/// crossing the tracer finds; the energy `p_t` alone changes by 1e-2 to 1e-1 of itself on the
/// same rays (and still by 1e-3 to 1e-1 between the camera and the crossing), a hundred
/// thousand times more.
#[test]
fn helical_energy_is_conserved_along_rays() {
    let tol = 1e-10;
    for spin in [0.0, 0.5] {
        let scene = equal_binary(spin, "position = [0.0, -40.0, 8.0]");
        let st = superposition(&scene.black_holes);
        let cam = Camera::new(&st, &scene.camera).unwrap();
        let (centre, radius) = scene.escape_sphere();
        let settings = TraceSettings::new(tol, 100_000, radius, centre, 1.0);
        let mut close = 0;
        // (azimuth about the view axis from `right` toward `up`, angle from the view axis),
        // in degrees: six rays that pass 2 to 3.5 M from a hole, two that stay farther out.
        let rays = [
            (60.0f64, 4.0f64),
            (90.0, 4.0),
            (0.0, 7.0),
            (180.0, 8.0),
            (330.0, 8.0),
            (90.0, 10.0),
            (0.0, 14.0),
            (180.0, 14.0),
        ];
        for (k, (az, deg)) in rays.into_iter().enumerate() {
            let (az, a) = (az.to_radians(), deg.to_radians());
            let n = [a.cos(), a.sin() * az.cos(), a.sin() * az.sin()];
            let p = cam.covariant(&cam.ray(&n));
            let y0 = state(cam.x, p);
            let q0 = helical_energy(&y0);

            // The tracer: the helical energy where it finds the escape crossing.
            let traced = trace(&st, cam.x, p, &settings);
            assert_eq!(traced.fate, Fate::Escaped, "spin {spin} ray {k}");
            let c = traced.crossing.unwrap();
            let end = state(c.x, c.p);
            let drift_end = (helical_energy(&end) - q0).abs() / p[0].abs();
            let change_end = (c.p[0] - p[0]).abs() / p[0].abs();

            // The renderer's integrator with the tracer's norm, step by step.
            let mut f = |y: &[f64; 8]| {
                let (dx, dp) =
                    st.hamiltonian_rhs(&[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]]);
                state(dx, dp)
            };
            let norm = PhotonNorm::new(tol, centre, 1.0);
            let mut ig = Dopri5::new(&mut f, y0, &norm, 40.0);
            let rate0 = ig.f[0].abs().max(p[0].abs());
            let (mut drift, mut change, mut nearest) = (0.0f64, 0.0f64, f64::INFINITY);
            loop {
                ig.advance(&mut f, &norm).unwrap();
                let y = ig.y;
                drift = drift.max((helical_energy(&y) - q0).abs() / p[0].abs());
                change = change.max((y[4] - p[0]).abs() / p[0].abs());
                for h in &scene.black_holes {
                    let c = h.position_at(y[0]);
                    let d = ((y[1] - c[0]).powi(2) + (y[2] - c[1]).powi(2) + (y[3] - c[2]).powi(2))
                        .sqrt();
                    nearest = nearest.min(d);
                }
                let r2 = y[1] * y[1] + y[2] * y[2] + y[3] * y[3];
                assert!(ig.f[0].abs() < FREEZE_FACTOR * rate0 && ig.steps < 100_000);
                if r2 > radius * radius {
                    break;
                }
            }
            println!(
                "spin {spin} ray {k}: nearest hole {nearest:.2}, {} steps; helical drift {drift:.2e} \
                 (at the crossing {drift_end:.2e}), p_t change {change:.2e} (at the crossing \
                 {change_end:.2e}), ratio {:.1e}",
                ig.steps,
                change / drift
            );
            assert!(
                drift <= 1e-9 && drift_end <= 1e-9,
                "spin {spin} ray {k}: {drift:e}, {drift_end:e}"
            );
            assert!(
                change >= 1e-2 && change >= 1e5 * drift,
                "spin {spin} ray {k}: {change:e}"
            );
            assert!(
                change_end >= 5e-4 && change_end >= 1e5 * drift_end,
                "{change_end:e}"
            );
            close += (nearest < 4.0) as u32;
        }
        assert!(
            close >= 6,
            "spin {spin}: only {close} rays came within 4 M of a hole"
        );
    }
}

/// From a camera on the orbit's axis, a quarter period later the binary has turned by 90
/// degrees about the axis, and so has the picture: pixel `(i, j)` of the second shows what
/// pixel `(W - 1 - j, i)` of the first showed (the first turned counter-clockwise), with its
/// sky direction turned by 90 degrees about +z.
///
/// Why, exactly: the helical map takes the camera at `t = 0` with `up = c` to the camera at
/// `t = Δt` with `up = R c` (the position on the axis and the look direction −z are fixed by
/// it). The camera's Gram-Schmidt frame is not turned with `up` in general (the local metric
/// on the image plane is not isotropic: the orbital velocities give it a `g_xy`), so the
/// cameras with `up = a` and `up = R⁻¹ a` are turned by exactly 90 degrees against each other
/// only for `a` along a principal axis of that metric, which the test picks. (With `up = +y`
/// the frames differ by a roll of ~4e-4 rad, which near the shadow's edge turns sky
/// directions by up to ~1 rad.) So the two ray maps agree to rounding, amplified by the
/// lensing: at most 2 of the 2304 fates may differ, the directions by 1e-9. Unequal masses
/// and spins, so that the picture has no symmetry that would hide a rotation the wrong way;
/// the same comparison turned the wrong way must fail.
#[test]
fn axis_view_a_quarter_period_later_is_the_picture_turned() {
    const W: u32 = 48;
    let dt = FRAC_PI_2 / omega();
    let scene_at = |time: f64, up: [f64; 3]| {
        let mut s = binary(
            [0.6, 0.4],
            [0.5, 0.0],
            [4.0, 6.0],
            &format!("position = [0.0, 0.0, 60.0]\nup = {up:?}\ntime = {time:?}"),
        );
        s.image.width = W;
        s.image.height = W;
        s.image.fov_deg = 24.0;
        s
    };
    // The principal axes of the metric on the image plane at t = 0: the xy-plane projected
    // orthogonally to the camera's 4-velocity and forward axis.
    let probe = scene_at(0.0, [0.0, 1.0, 0.0]);
    let st = superposition(&probe.black_holes);
    let cam = Camera::new(&st, &probe.camera).unwrap();
    let dot = |u: &[f64; 4], v: &[f64; 4]| -> f64 {
        (0..4)
            .map(|a| (0..4).map(|b| cam.g[a][b] * u[a] * v[b]).sum::<f64>())
            .sum()
    };
    let project = |v: [f64; 4]| -> [f64; 4] {
        let (a, b) = (dot(&v, &cam.e0), dot(&v, &cam.forward));
        std::array::from_fn(|i| v[i] + a * cam.e0[i] - b * cam.forward[i])
    };
    let (px, py) = (project([0.0, 1.0, 0.0, 0.0]), project([0.0, 0.0, 1.0, 0.0]));
    let (qxx, qxy, qyy) = (dot(&px, &px), dot(&px, &py), dot(&py, &py));
    let theta = 0.5 * (2.0 * qxy).atan2(qxx - qyy);
    let up = [theta.cos(), theta.sin(), 0.0];
    println!("image-plane metric xx {qxx} xy {qxy:e} yy {qyy}; principal up {up:?}");
    assert!(qxy.abs() > 1e-5, "the up = +y frame would not do");

    let render = |s: &Scene| render_scene(s, &Sky::Procedural, &RenderOptions::default()).unwrap();
    let (first, second) = (render(&scene_at(0.0, up)), render(&scene_at(dt, up)));
    for out in [&first, &second] {
        let s = &out.summary;
        assert_eq!(s.undecided + s.nan, 0, "{s:?}");
        assert!(s.captured > 80 && s.escaped > 1000, "{s:?}");
    }
    // The comparison, and the same comparison turned the wrong way (which must fail).
    let compare = |sense: f64| {
        let (mut fates, mut worst, mut both) = (0u32, 0.0f64, 0u32);
        for j in 0..W {
            for i in 0..W {
                let b = second.ray(i, j);
                let a = if sense > 0.0 {
                    first.ray(W - 1 - j, i)
                } else {
                    first.ray(j, W - 1 - i)
                };
                if a.fate != b.fate {
                    fates += 1;
                } else if let (Some(da), Some(db)) = (a.direction, b.direction) {
                    let da = rot(sense * FRAC_PI_2, da);
                    let d = (0..3).map(|k| (da[k] - db[k]).powi(2)).sum::<f64>().sqrt();
                    worst = worst.max(d);
                    both += 1;
                }
            }
        }
        (fates, worst, both)
    };
    let (fates, worst, both) = compare(1.0);
    let (wrong_fates, wrong_worst, _) = compare(-1.0);
    println!(
        "turned: {fates} fates differ, directions within {worst:.2e} over {both} rays; \
         turned the wrong way: {wrong_fates} fates differ, directions within {wrong_worst:.2e}"
    );
    assert!(fates <= 2, "{fates} fates differ");
    assert!(
        both > 2000 && worst <= 1e-9,
        "directions differ by {worst:e}"
    );
    assert!(wrong_fates > 20 && wrong_worst > 1e-2);
}

/// The angle from the view axis at which the camera's rays toward the camera-frame direction
/// `cos ψ right + sin ψ up` stop being captured: the shadow's edge there, by bisection on the
/// fate of single rays traced by the renderer, between 0.9 and 1.1 times `guess`, to ~1e-13
/// rad.
fn shadow_edge<S: Spacetime>(
    st: &S,
    cam: &Camera,
    settings: &TraceSettings,
    psi: f64,
    guess: f64,
) -> f64 {
    let captured = |a: f64| {
        let n = [a.cos(), a.sin() * psi.cos(), a.sin() * psi.sin()];
        let fate = trace(st, cam.x, cam.covariant(&cam.ray(&n)), settings).fate;
        assert!(
            fate == Fate::Captured || fate == Fate::Escaped,
            "{fate:?} at {a}"
        );
        fate == Fate::Captured
    };
    let (mut lo, mut hi) = (0.9 * guess, 1.1 * guess);
    assert!(captured(lo) && !captured(hi));
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if captured(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Two Schwarzschild holes of mass 1, `d` = 1000 M apart, and a static camera 30 M from the
/// first, looking at it across the line between them (`right` toward the second hole): the
/// first hole's shadow is the lone hole's, `sin α = 3 sqrt(3) M sqrt(1 - 2M / r) / r` at
/// `r = 30` ([`Schwarzschild::shadow_angle`]), up to the other hole's influence, of order
/// `M / d` = 1e-3: each edge (toward the second hole, away from it, across) within 2 M / d rad
/// of the lone hole's, the size within 3e-3 relative. The same measurement on the lone hole
/// (its own kernel, as `render` draws one hole, and the same kernel as the one term of a sum)
/// gives the exact angle to 1e-9, so the far hole's effect is resolved, and it must be there
/// (1e-5 rad at least) and be of first order in `M / d`: half as large at `d` = 2000.
#[test]
fn far_apart_holes_each_cast_nearly_a_lone_holes_shadow() {
    let r_cam = 30.0;
    let exact = Schwarzschild { mass: 1.0 }.shadow_angle(r_cam);
    // The lone hole, or with the second one at (d, 0, 0).
    let scene = |d: Option<f64>| {
        let other = match d {
            Some(d) => format!("[[black_hole]]\nposition = [{d:?}, 0.0, 0.0]"),
            None => String::new(),
        };
        Scene::from_toml(&format!(
            r#"
            [camera]
            position = [0.0, 0.0, {r_cam:?}]
            up = [0.0, 1.0, 0.0]
            [[black_hole]]
            mass = 1.0
            {other}
            [integrator]
            tolerance = 1e-10
            "#
        ))
        .unwrap()
    };
    let settings = |s: &Scene| {
        let (centre, radius) = s.escape_sphere();
        let mass: f64 = s.black_holes.iter().map(|h| h.mass).sum();
        TraceSettings::new(
            s.integrator.tolerance,
            s.integrator.max_steps,
            radius,
            centre,
            mass,
        )
    };

    let lone = scene(None);
    let HoleKernel::Schwarzschild(kernel) = HoleKernel::of(&lone.black_holes[0]) else {
        panic!("a hole at rest without spin has the schwarzschild_ks kernel");
    };
    let cam = Camera::new(&kernel, &lone.camera).unwrap();
    let alone = shadow_edge(&kernel, &cam, &settings(&lone), 0.0, exact);
    let sum = superposition(&lone.black_holes);
    let cam = Camera::new(&sum, &lone.camera).unwrap();
    let one_term = shadow_edge(&sum, &cam, &settings(&lone), 0.0, exact);
    println!(
        "exact {exact}; lone hole {alone} ({:.2e}), as one term {one_term} ({:.2e})",
        alone / exact - 1.0,
        one_term / exact - 1.0
    );
    assert!((alone / exact - 1.0).abs() <= 1e-9);
    assert!((one_term / exact - 1.0).abs() <= 1e-9);

    // The edges toward the second hole, across (up), away from it and across (down).
    let edges = |d: f64| {
        let pair = scene(Some(d));
        let sum = superposition(&pair.black_holes);
        let cam = Camera::new(&sum, &pair.camera).unwrap();
        [0.0f64, 90.0, 180.0, 270.0]
            .map(|psi| shadow_edge(&sum, &cam, &settings(&pair), psi.to_radians(), exact))
    };
    let [toward, across, away, across_down] = edges(1000.0);
    let far = edges(2000.0);
    let radius = 0.5 * (toward + away);
    let shift = 0.5 * (toward - away);
    println!(
        "with the second hole 1000 M away: toward it {toward} ({:+.2e} rad), away {away} \
         ({:+.2e}), across {across} ({:+.2e}) and {across_down}; radius {:+.2e} relative, shift \
         {shift:.2e} rad toward the second hole; 2000 M away: {far:?}, effect {:?} of that at 1000 M",
        toward - exact,
        away - exact,
        across - exact,
        radius / exact - 1.0,
        [0, 1, 2].map(|k| (far[k] - exact) / ([toward, across, away][k] - exact))
    );
    // The other hole's effect, of order M / d = 1e-3 in angle and in relative size ...
    let d = 1000.0;
    for (name, e) in [("toward", toward), ("away", away), ("across", across)] {
        assert!((e - exact).abs() <= 2.0 / d, "{name}: {e} against {exact}");
        // ... resolved: far above the 5e-11 rad the lone hole's edge is off by ...
        assert!((e - exact).abs() >= 1e-5, "{name}: {e} against {exact}");
    }
    assert!((radius / exact - 1.0).abs() <= 3e-3 && (across / exact - 1.0).abs() <= 3e-3);
    assert!(shift.abs() <= 1.0 / d);
    // ... and of first order in it: half as large twice as far, to 1% for the size; the shift,
    // which follows the field's gradient across the 30 M between camera and hole, to 10%.
    let half = |now: f64, then: f64| (now - exact) / (then - exact) - 0.5;
    let far_radius = 0.5 * (far[0] + far[2]);
    assert!(
        half(far_radius, radius).abs() <= 0.01,
        "{far_radius} {radius}"
    );
    assert!(half(far[1], across).abs() <= 0.01, "{} {across}", far[1]);
    let far_shift = 0.5 * (far[0] - far[2]);
    assert!(
        (far_shift / shift - 0.5).abs() <= 0.1,
        "{far_shift} {shift}"
    );
    // The scene is symmetric under y -> -y, which turns the camera's `up` over.
    assert!(
        (across - across_down).abs() <= 1e-10,
        "{across} {across_down}"
    );
    assert!((far[1] - far[3]).abs() <= 1e-10, "{far:?}");
}
