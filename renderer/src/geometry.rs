//! Generic helpers over [`Spacetime`]: a translated spacetime, the metric products the
//! camera needs, and the maps between the scene's Cartesian `(x, y, z)` and a spherical chart's
//! `(r, θ, φ)` ([`kernels::Chart`]). Nothing here knows a metric's formula: the metrics
//! themselves (flat space included, `kernels::minkowski::Minkowski`) all come from the
//! generated kernels.

use kernels::{Chart, Spacetime};

pub use kernels::shifted::Shifted;

/// `(r, θ, φ)` of the Cartesian point `q`: `θ` the polar angle from +z in `[0, π]`,
/// `φ = atan2(y, x)` in `(-π, π]`.
pub fn spherical_point(q: &[f64; 3]) -> [f64; 3] {
    let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
    let theta = if r > 0.0 {
        (q[2] / r).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    [r, theta, q[1].atan2(q[0])]
}

/// The spherical components `(v^r, v^θ, v^φ)` at the chart point `s = (r, θ, φ)` of the
/// Cartesian vector `v`: `v^r = r̂·v`, `v^θ = θ̂·v / r`, `v^φ = φ̂·v / (r sin θ)` (the inverse
/// Jacobian of [`cartesian_vector`]). Infinite on the axis, where `sin θ = 0`.
pub fn spherical_vector(s: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    let [r, theta, phi] = *s;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let radial = st * cp * v[0] + st * sp * v[1] + ct * v[2];
    let polar = ct * cp * v[0] + ct * sp * v[1] - st * v[2];
    let azimuthal = -sp * v[0] + cp * v[1];
    [radial, polar / r, azimuthal / (r * st)]
}

/// The Cartesian vector of the spherical components `v = (v^r, v^θ, v^φ)` at the chart point
/// `s = (r, θ, φ)`: `v^r r̂ + r v^θ θ̂ + r sin θ v^φ φ̂` (the Jacobian `∂(x, y, z)/∂(r, θ, φ)`).
pub fn cartesian_vector(s: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    let [r, theta, phi] = *s;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let (a, b, c) = (v[0], r * v[1], r * st * v[2]);
    [
        st * cp * a + ct * cp * b - sp * c,
        st * sp * a + ct * sp * b + cp * c,
        ct * a - st * b,
    ]
}

/// The spatial part of a chart velocity `(v^1, v^2, v^3)` at the chart point `x` as a Cartesian
/// vector: itself in a Cartesian chart, [`cartesian_vector`] in a spherical one.
#[inline]
pub fn chart_to_cartesian(chart: Chart, x: &[f64; 4], v: &[f64; 3]) -> [f64; 3] {
    match chart {
        Chart::Cartesian => *v,
        Chart::Spherical => cartesian_vector(&[x[1], x[2], x[3]], v),
    }
}

/// `g_ab u^a v^b`.
pub fn dot(g: &[[f64; 4]; 4], u: &[f64; 4], v: &[f64; 4]) -> f64 {
    let mut s = 0.0;
    for a in 0..4 {
        for b in 0..4 {
            s += g[a][b] * u[a] * v[b];
        }
    }
    s
}

/// `T_ab v^b`: lowers an index.
pub fn lower(g: &[[f64; 4]; 4], v: &[f64; 4]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for a in 0..4 {
        out[a] = (0..4).map(|b| g[a][b] * v[b]).sum();
    }
    out
}

/// `u + s v`.
pub fn axpy(u: &[f64; 4], s: f64, v: &[f64; 4]) -> [f64; 4] {
    [
        u[0] + s * v[0],
        u[1] + s * v[1],
        u[2] + s * v[2],
        u[3] + s * v[3],
    ]
}

/// `s v`.
pub fn scale(s: f64, v: &[f64; 4]) -> [f64; 4] {
    [s * v[0], s * v[1], s * v[2], s * v[3]]
}

/// `1/2 g^ab p_a p_b`, the Hamiltonian (zero for a photon).
pub fn hamiltonian<S: Spacetime>(st: &S, x: &[f64; 4], p: &[f64; 4]) -> f64 {
    0.5 * dot(&st.inverse_metric(x), p, p)
}
