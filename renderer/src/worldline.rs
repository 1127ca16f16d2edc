//! Worldlines of black holes: where a hole of a scene is at coordinate time `t`
//! (`docs/scenes.md`, "Moving holes").
//!
//! A hole is at rest, moves uniformly (`x(t) = position + velocity t`), or moves on a circle
//! (`x(t) = center + radius (cos(omega t + phase) e1 + sin(omega t + phase) e2)`) in the plane
//! normal to its axis, with the in-plane pair `e1`, `e2` of [`orbit_plane`]. Positions are
//! Kerr-Schild Cartesian `x, y, z`, velocities in units of c, times and lengths in units of `M`
//! (G = c = 1).

/// How a hole moves. Built from a scene's `[[black_hole]]` by
/// [`crate::scene::BlackHole::motion`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// At `position` at every time.
    Rest {
        /// The hole's centre.
        position: [f64; 3],
    },
    /// At `position + velocity t`.
    Uniform {
        /// The centre at `t = 0`.
        position: [f64; 3],
        /// The 3-velocity in units of c, `|velocity| < 1`.
        velocity: [f64; 3],
    },
    /// On the circle `center + radius (cos(omega t + phase) e1 + sin(omega t + phase) e2)`.
    Orbit {
        /// The circle's centre.
        center: [f64; 3],
        /// The circle's radius, `>= 0`.
        radius: f64,
        /// Angular velocity in radians per unit coordinate time, counter-clockwise about `axis`.
        omega: f64,
        /// The angle at `t = 0` in radians, from `e1` toward `e2`.
        phase: f64,
        /// The first in-plane direction ([`orbit_plane`]).
        e1: [f64; 3],
        /// The second in-plane direction, `axis × e1`.
        e2: [f64; 3],
        /// The unit normal of the orbit's plane, `e1 × e2`.
        axis: [f64; 3],
    },
}

fn add_scaled(a: &[f64; 3], s: f64, b: &[f64; 3]) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// `v / |v|`, scaled first so that tiny or huge lengths neither underflow nor overflow; `None`
/// for a zero or non-finite vector. Exact for a vector along an axis.
pub fn normalise(v: &[f64; 3]) -> Option<[f64; 3]> {
    let m = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if !(m > 0.0 && v.iter().all(|c| c.is_finite())) {
        return None;
    }
    let w = v.map(|c| c / m);
    let n = norm(&w);
    Some(w.map(|c| c / n))
}

/// The orbit plane of `axis`: `(e1, e2, a)` with `a = axis / |axis|`,
/// `e1` the image of +x under the smallest rotation that carries +z onto `a`, and
/// `e2 = a × e1`, so `e1`, `e2`, `a` are right-handed and orthonormal (`e1 × e2 = a`).
///
/// In components, with `a = (ax, ay, az)`:
/// `e1 = (1 - ax² / (1 + az), -ax ay / (1 + az), -ax)`, computed as
/// `1 / (1 + az) = (1 - az) / (ax² + ay²)` so it stays accurate near `a = -z`. For `a = +z`
/// this is `e1 = +x`, `e2 = +y` exactly; for `a = -z` (where no choice is continuous) it is
/// `e1 = +x`, `e2 = -y`. Everywhere else `e1` and `e2` depend continuously on the axis. A zero
/// or non-finite `axis` (which scenes reject) is taken as +z.
pub fn orbit_plane(axis: &[f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let a = normalise(axis).unwrap_or([0.0, 0.0, 1.0]);
    let [ax, ay, az] = a;
    let s = ax * ax + ay * ay;
    let e1 = if s == 0.0 {
        [1.0, 0.0, 0.0]
    } else {
        let k = (1.0 - az) / s; // 1 / (1 + az)
        let raw = [1.0 - ax * ax * k, -ax * ay * k, -ax];
        // One Gram-Schmidt pass and a normalisation remove the rounding of the formula.
        let raw = add_scaled(&raw, -dot(&raw, &a), &a);
        normalise(&raw).unwrap_or([1.0, 0.0, 0.0])
    };
    let e2 = cross(&a, &e1);
    (e1, e2, a)
}

impl Motion {
    /// The circular orbit about `center` of radius `radius`, angular velocity `omega`
    /// (radians per unit time, counter-clockwise about `axis`) and angle `phase_deg` (degrees,
    /// from `e1` toward `e2`) at `t = 0`, in the plane of [`orbit_plane`]`(axis)`.
    pub fn orbit(
        center: [f64; 3],
        radius: f64,
        omega: f64,
        phase_deg: f64,
        axis: &[f64; 3],
    ) -> Motion {
        let (e1, e2, axis) = orbit_plane(axis);
        Motion::Orbit {
            center,
            radius,
            omega,
            phase: phase_deg.to_radians(),
            e1,
            e2,
            axis,
        }
    }

    /// The centre at coordinate time `t`. At rest this is `position` bit for bit.
    pub fn position(&self, t: f64) -> [f64; 3] {
        match self {
            Motion::Rest { position } => *position,
            Motion::Uniform { position, velocity } => add_scaled(position, t, velocity),
            Motion::Orbit {
                center,
                radius,
                omega,
                phase,
                e1,
                e2,
                ..
            } => {
                let (s, c) = (omega * t + phase).sin_cos();
                let p = add_scaled(center, radius * c, e1);
                add_scaled(&p, radius * s, e2)
            }
        }
    }

    /// The coordinate velocity `dx/dt` at time `t` (units of c). For an orbit
    /// `radius omega (-sin(omega t + phase) e1 + cos(omega t + phase) e2)`, which is
    /// `omega axis × (position(t) - center)`.
    pub fn velocity(&self, t: f64) -> [f64; 3] {
        match self {
            Motion::Rest { .. } => [0.0; 3],
            Motion::Uniform { velocity, .. } => *velocity,
            Motion::Orbit {
                radius,
                omega,
                phase,
                e1,
                e2,
                ..
            } => {
                let (s, c) = (omega * t + phase).sin_cos();
                let v = radius * omega;
                add_scaled(&e1.map(|x| -v * s * x), v * c, e2)
            }
        }
    }

    /// Whether the hole never moves: [`Motion::Rest`], a zero velocity, or an orbit with
    /// `radius omega = 0`.
    pub fn is_at_rest(&self) -> bool {
        match self {
            Motion::Rest { .. } => true,
            Motion::Uniform { velocity, .. } => velocity.iter().all(|&v| v == 0.0),
            Motion::Orbit { radius, omega, .. } => radius * omega == 0.0,
        }
    }

    /// The largest speed `|dx/dt|` the hole ever has.
    pub fn speed(&self) -> f64 {
        match self {
            Motion::Rest { .. } => 0.0,
            Motion::Uniform { velocity, .. } => norm(velocity),
            Motion::Orbit { radius, omega, .. } => radius * omega.abs(),
        }
    }

    /// The smallest escape radius about `centre` for a camera at time `t_camera`, `d` from
    /// `centre`: the infimum of the radii `R` for which the hole stays strictly inside the sphere
    /// of radius `R` about `centre` at every time `t_camera - s`, `0 <= s <= R + d` (the
    /// coordinate time in which a ray traced back from the camera crosses that sphere in flat
    /// space). Every `R` above it qualifies.
    ///
    /// At rest: `|position - centre|`. Uniform: with `a = x(t_camera) - centre`,
    /// `b = a - velocity d` and `v = velocity`, the distance is convex in `s` so only the ends
    /// count: `max(|a|, R*)` with `R*` the root `>= 0` of `|b - v R| = R`, i.e.
    /// `(1 - |v|²) R² + 2 (b·v) R - |b|² = 0`. Orbit: `|center - centre| + radius` (the circle's
    /// farthest point, whatever the times). Needs `|velocity| < 1`.
    pub fn min_escape_radius(&self, centre: &[f64; 3], t_camera: f64, d: f64) -> f64 {
        match self {
            Motion::Rest { position } => norm(&sub(position, centre)),
            Motion::Uniform { velocity, .. } => {
                let a = sub(&self.position(t_camera), centre);
                let b = add_scaled(&a, -d, velocity);
                let q = dot(&b, velocity);
                let bb = dot(&b, &b);
                let w = 1.0 - dot(velocity, velocity);
                let root = (q * q + w * bb).sqrt();
                // The two forms of the positive root, each free of cancellation on its side.
                let r_star = if q <= 0.0 {
                    (root - q) / w
                } else {
                    bb / (q + root)
                };
                norm(&a).max(r_star)
            }
            Motion::Orbit { center, radius, .. } => norm(&sub(center, centre)) + radius,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64; 3], b: &[f64; 3], tol: f64) -> bool {
        norm(&sub(a, b)) <= tol
    }

    fn axes() -> Vec<[f64; 3]> {
        vec![
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [1.0, 2.0, 3.0],
            [-0.3, 0.2, -5.0],
            [1e-9, 0.0, -1.0],
            [1e-12, -1e-12, 1.0],
            [3.0, -4.0, 0.0],
            [0.0, 0.0, 7.0],
        ]
    }

    #[test]
    fn orbit_starts_on_e1_and_reaches_e2_after_a_quarter_period() {
        let center = [1.0, -2.0, 3.0];
        let m = Motion::orbit(center, 5.0, 0.0316, 0.0, &[0.0, 0.0, 1.0]);
        let Motion::Orbit { e1, e2, axis, .. } = m else {
            unreachable!()
        };
        assert_eq!(
            (e1, e2, axis),
            ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
        );
        assert_eq!(m.position(0.0), [6.0, -2.0, 3.0]);
        let quarter = std::f64::consts::FRAC_PI_2 / 0.0316;
        assert!(close(&m.position(quarter), &[1.0, 3.0, 3.0], 1e-12));
        // Counter-clockwise seen from +z: at t = 0 it moves toward +y.
        let v = m.velocity(0.0);
        assert!(close(&v, &[0.0, 5.0 * 0.0316, 0.0], 1e-15), "{v:?}");
        // Phase: 90 degrees starts on e2.
        let p = Motion::orbit(center, 5.0, 0.0316, 90.0, &[0.0, 0.0, 1.0]);
        assert!(close(&p.position(0.0), &[1.0, 3.0, 3.0], 1e-12));
        // For a general axis, the same with its own e1 and e2.
        for axis in axes() {
            let m = Motion::orbit(center, 2.5, -0.2, 0.0, &axis);
            let (e1, e2, _) = orbit_plane(&axis);
            assert!(close(
                &m.position(0.0),
                &add_scaled(&center, 2.5, &e1),
                1e-14
            ));
            let quarter = std::f64::consts::FRAC_PI_2 / 0.2;
            // omega < 0 runs clockwise: a quarter period later it is at -e2.
            assert!(close(
                &m.position(quarter),
                &add_scaled(&center, -2.5, &e2),
                1e-12
            ));
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let motions = [
            Motion::Rest {
                position: [3.0, 4.0, -1.0],
            },
            Motion::Uniform {
                position: [3.0, 4.0, -1.0],
                velocity: [0.3, -0.1, 0.5],
            },
            Motion::orbit([1.0, 0.0, -2.0], 5.0, 0.0316, 30.0, &[0.0, 0.0, 1.0]),
            Motion::orbit([1.0, 0.0, -2.0], 7.0, -0.11, -140.0, &[1.0, 2.0, 3.0]),
            Motion::orbit([0.0; 3], 3.0, 0.3, 10.0, &[0.0, 0.0, -1.0]),
        ];
        for m in &motions {
            for t in [-400.0, -3.7, 0.0, 12.5, 1000.0] {
                let h = 1e-4;
                let (a, b) = (m.position(t + h), m.position(t - h));
                let fd = [0, 1, 2].map(|k| (a[k] - b[k]) / (2.0 * h));
                let v = m.velocity(t);
                assert!(close(&fd, &v, 1e-8), "{m:?} t = {t}: {fd:?} vs {v:?}");
                if let Motion::Orbit {
                    center,
                    omega,
                    axis,
                    ..
                } = m
                {
                    let w = cross(axis, &sub(&m.position(t), center)).map(|c| omega * c);
                    assert!(close(&w, &v, 1e-14), "{w:?} vs {v:?}");
                }
                assert!(norm(&v) <= m.speed() * (1.0 + 1e-12) + 1e-15);
            }
        }
    }

    #[test]
    fn orbit_plane_is_right_handed_and_orthonormal() {
        for axis in axes() {
            let (e1, e2, a) = orbit_plane(&axis);
            let n = norm(&axis);
            assert!(close(&a, &axis.map(|c| c / n), 1e-15), "{axis:?}");
            for (u, v, want) in [
                (&e1, &e1, 1.0),
                (&e2, &e2, 1.0),
                (&a, &a, 1.0),
                (&e1, &e2, 0.0),
                (&e1, &a, 0.0),
                (&e2, &a, 0.0),
            ] {
                assert!((dot(u, v) - want).abs() < 1e-15, "{axis:?}: {u:?}·{v:?}");
            }
            assert!(close(&cross(&e1, &e2), &a, 1e-15), "{axis:?}");
        }
        // The documented special cases.
        assert_eq!(
            orbit_plane(&[0.0, 0.0, 1.0]),
            ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
        );
        assert_eq!(
            orbit_plane(&[0.0, 0.0, -2.0]),
            ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0])
        );
        // The examples of docs/scenes.md.
        let rounded = |v: [f64; 3]| v.map(|c| (c * 1e12).round() / 1e12 + 0.0);
        let (e1, e2, _) = orbit_plane(&[1.0, 0.0, 0.0]);
        assert_eq!(
            (rounded(e1), rounded(e2)),
            ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0])
        );
        let (e1, e2, _) = orbit_plane(&[0.0, 1.0, 0.0]);
        assert_eq!(
            (rounded(e1), rounded(e2)),
            ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0])
        );
        // The formula of the docs, away from -z.
        let (e1, _, a) = orbit_plane(&[1.0, 2.0, 3.0]);
        let [ax, ay, az] = a;
        let want = [1.0 - ax * ax / (1.0 + az), -ax * ay / (1.0 + az), -ax];
        assert!(close(&e1, &want, 1e-15));
    }

    #[test]
    fn orbit_is_continuous_in_the_axis() {
        // Tilting the axis by eps moves every point of the orbit by O(eps) (a jump would be of
        // the order of the radius), for axes all around the sphere except -z, where a
        // continuous choice cannot exist; near -z the slope grows like 1/sqrt(1 + az).
        let eps = 1e-7;
        let tilts = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.6, -0.8, 0.0],
        ];
        let mut axes = axes();
        axes.retain(|a| normalise(a).unwrap()[2] > -0.999);
        axes.extend([[0.0, 0.0, 1.0], [0.2, 0.1, -0.97], [0.05, 0.0, -0.99]]);
        for axis in axes {
            let a = normalise(&axis).unwrap();
            let m = Motion::orbit([1.0, 2.0, 3.0], 10.0, 0.05, 20.0, &a);
            for tilt in tilts {
                let b = add_scaled(&a, eps, &tilt);
                let mb = Motion::orbit([1.0, 2.0, 3.0], 10.0, 0.05, 20.0, &b);
                for t in [0.0, 10.0, 50.0] {
                    let (p, q) = (m.position(t), mb.position(t));
                    assert!(
                        close(&p, &q, 1e3 * 10.0 * eps),
                        "axis {axis:?} tilt {tilt:?} t = {t}: {p:?} vs {q:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn rest_and_zero_velocity_keep_the_position_bit_for_bit() {
        let p = [0.1, -0.0, 1e300];
        let rest = Motion::Rest { position: p };
        assert_eq!(rest.position(-123.4).map(f64::to_bits), p.map(f64::to_bits));
        assert_eq!(rest.velocity(5.0), [0.0; 3]);
        assert!(rest.is_at_rest());
        assert!(Motion::Uniform {
            position: p,
            velocity: [0.0; 3]
        }
        .is_at_rest());
        assert!(Motion::orbit([0.0; 3], 0.0, 0.3, 0.0, &[0.0, 0.0, 1.0]).is_at_rest());
        assert!(Motion::orbit([0.0; 3], 3.0, 0.0, 0.0, &[0.0, 0.0, 1.0]).is_at_rest());
        assert!(!Motion::orbit([0.0; 3], 3.0, 0.1, 0.0, &[0.0, 0.0, 1.0]).is_at_rest());
    }

    #[test]
    fn min_escape_radius_is_the_edge_of_the_enclosing_radii() {
        // Brute force: sample s in [0, R + d] and check the distance against R.
        fn encloses(m: &Motion, centre: &[f64; 3], t_cam: f64, d: f64, r: f64) -> bool {
            let n = 20_000;
            (0..=n).all(|k| {
                let s = (r + d) * k as f64 / n as f64;
                norm(&sub(&m.position(t_cam - s), centre)) < r
            })
        }
        let centre = [1.0, -1.0, 0.5];
        let cases = [
            (
                Motion::Uniform {
                    position: [10.0, 0.0, 0.0],
                    velocity: [0.5, 0.0, 0.0],
                },
                0.0,
                100.0,
            ),
            (
                Motion::Uniform {
                    position: [10.0, 0.0, 0.0],
                    velocity: [-0.9, 0.2, 0.1],
                },
                30.0,
                50.0,
            ),
            (
                Motion::Uniform {
                    position: [-5.0, 3.0, 0.0],
                    velocity: [0.0, 0.0, 0.99],
                },
                -20.0,
                0.0,
            ),
            (
                Motion::Uniform {
                    position: [1.0, -1.0, 0.5],
                    velocity: [0.3, 0.0, 0.0],
                },
                0.0,
                0.0,
            ),
            (
                Motion::orbit([3.0, 0.0, 0.0], 5.0, 0.1, 0.0, &[0.0, 1.0, 1.0]),
                7.0,
                40.0,
            ),
            (
                Motion::Rest {
                    position: [4.0, 3.0, 0.5],
                },
                0.0,
                20.0,
            ),
        ];
        for (m, t_cam, d) in cases {
            let r = m.min_escape_radius(&centre, t_cam, d);
            assert!(r.is_finite() && r >= 0.0, "{m:?}: {r}");
            assert!(
                encloses(&m, &centre, t_cam, d, r * (1.0 + 1e-9) + 1e-12),
                "{m:?}: {r}"
            );
            if let Motion::Uniform { .. } | Motion::Rest { .. } = m {
                // Exact for uniform motion: a little less does not enclose.
                if r > 0.0 {
                    assert!(
                        !encloses(&m, &centre, t_cam, d, r * (1.0 - 1e-6)),
                        "{m:?}: {r}"
                    );
                }
            }
        }
        // The uniform root, both forms, against the closed form for v along b.
        let m = Motion::Uniform {
            position: [10.0, 0.0, 0.0],
            velocity: [0.5, 0.0, 0.0],
        };
        // a = 10 x, b = (10 - 0.5 d) x: d = 0 gives |10 - 0.5 R| = R, R = 20/3 < |a| = 10.
        assert_eq!(m.min_escape_radius(&[0.0; 3], 0.0, 0.0), 10.0);
        // d = 100: b = -40 x, |-40 - 0.5 R| = R gives R = 80.
        assert!((m.min_escape_radius(&[0.0; 3], 0.0, 100.0) - 80.0).abs() < 1e-12);
    }
}
