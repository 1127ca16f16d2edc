//! What the boosted-hole tests (`boosted.rs`) share: the metric files' optimised programs, the
//! curvature contracted from them, and the Lorentz boosts, rotations and pull-backs that carry
//! Kerr at rest into the scene independently of the files' formulas.
#![allow(dead_code)]

use cas::derive::kernels::{Fill, Kernels};
use cas::optimize::cse::{compile, CseOptions};
use cas::optimize::program::Program;
use std::path::Path;

pub type M4 = [[f64; 4]; 4];

// ---------------------------------------------------------------------------------------
// Loading and running the kernels.

/// A metric file's kernels, with the optimised programs of the functions the tests run.
pub struct Kern {
    pub name: String,
    pub params: Vec<String>,
    pub coords: Vec<String>,
    pub ks: Kernels,
    pub arena: cas::Arena,
    pub programs: Vec<(&'static str, Program, Vec<Fill>)>,
}

pub const FUNCTIONS: [&str; 5] = [
    "metric",
    "inverse_metric",
    "metric_derivatives",
    "christoffel",
    "riemann",
];

impl Kern {
    pub fn load(stem: &str) -> Kern {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../kernels/metrics")
            .join(format!("{stem}.metric"));
        let mut l = cas::load_file(&path).unwrap_or_else(|e| panic!("{stem}: {e}"));
        let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
        let programs = FUNCTIONS
            .iter()
            .map(|&name| {
                let f = ks.get(name).unwrap();
                let inputs = ks.inputs(&l.metric, f);
                let p = compile(&l.arena, &f.roots, &inputs, &CseOptions::default()).unwrap();
                (name, p, f.fill.clone())
            })
            .collect();
        let names = |s: &[cas::SymId]| -> Vec<String> {
            s.iter().map(|&s| l.arena.symbol(s).name.clone()).collect()
        };
        Kern {
            name: stem.into(),
            params: names(&l.metric.params),
            coords: names(&l.metric.coords),
            ks,
            arena: l.arena,
            programs,
        }
    }

    /// The parameter vector in the file's order, from `(name, value)` pairs naming each
    /// parameter exactly once.
    pub fn params(&self, set: &[(&str, f64)]) -> Vec<f64> {
        assert_eq!(set.len(), self.params.len(), "{}: {set:?}", self.name);
        self.params
            .iter()
            .map(|p| {
                set.iter()
                    .find(|(n, _)| n == p)
                    .unwrap_or_else(|| panic!("{}: no value for {p}", self.name))
                    .1
            })
            .collect()
    }

    /// A function's full output, row-major, at the point `x` with the parameters `p`.
    pub fn run(&self, name: &str, x: [f64; 4], p: &[f64]) -> Vec<f64> {
        let (_, prog, fill) = self.programs.iter().find(|(n, _, _)| *n == name).unwrap();
        let mut inputs = x.to_vec();
        inputs.extend(p);
        let v = prog.eval(&inputs);
        fill.iter()
            .map(|f| match f {
                Fill::Zero => 0.0,
                Fill::Value(i) => v[*i],
                Fill::Neg(i) => -v[*i],
            })
            .collect()
    }

    pub fn metric(&self, x: [f64; 4], p: &[f64]) -> M4 {
        m4(&self.run("metric", x, p))
    }

    /// `R_abcd`, every component, rebuilt from the independent ones the kernel returns.
    pub fn riemann(&self, x: [f64; 4], p: &[f64]) -> Vec<f64> {
        let stored = self.run("riemann", x, p);
        self.ks.riemann_basis.rebuild[..256]
            .iter()
            .map(|terms| terms.iter().map(|&(s, i)| s as f64 * stored[i]).sum())
            .collect()
    }

    /// Ricci and the Kretschmann scalar from the `riemann` and `inverse_metric` kernels, with
    /// the sizes of what their sums add up.
    pub fn curvature(&self, x: [f64; 4], p: &[f64]) -> Curvature {
        let low = self.riemann(x, p);
        let gi = m4(&self.run("inverse_metric", x, p));
        let gi_abs = gi.map(|row| row.map(f64::abs));
        let (mut ricci, mut ricci_terms) = (vec![0.0; 16], 0.0f64);
        for b in 0..4 {
            for d in 0..4 {
                let mut terms = 0.0;
                for a in 0..4 {
                    for c in 0..4 {
                        ricci[4 * b + d] += gi[a][c] * low[idx(a, b, c, d)];
                        terms += (gi[a][c] * low[idx(a, b, c, d)]).abs();
                    }
                }
                ricci_terms = ricci_terms.max(terms);
            }
        }
        let (mut up, mut up_abs) = (low.clone(), low.iter().map(|v| v.abs()).collect::<Vec<_>>());
        for slot in 0..4 {
            up = raise(&up, &gi, slot);
            up_abs = raise(&up_abs, &gi_abs, slot);
        }
        Curvature {
            ricci,
            ricci_terms,
            kretschmann: low.iter().zip(&up).map(|(a, b)| a * b).sum(),
            kretschmann_terms: low.iter().zip(&up_abs).map(|(a, b)| a.abs() * b).sum(),
        }
    }
}

/// Curvature at a point, from the kernels.
pub struct Curvature {
    /// `R_bd = g^ac R_abcd`.
    pub ricci: Vec<f64>,
    /// The largest `Σ_ac |g^ac R_abcd|`: the size of what Ricci's sums cancel.
    pub ricci_terms: f64,
    /// `R_abcd R^abcd`.
    pub kretschmann: f64,
    /// `Σ |R_abcd| |g^ae| |g^bf| |g^cg| |g^dh| |R_efgh|`: the size of what its sum cancels.
    pub kretschmann_terms: f64,
}

impl Curvature {
    pub fn ricci_max(&self) -> f64 {
        self.ricci.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

pub fn m4(v: &[f64]) -> M4 {
    let mut m = [[0.0; 4]; 4];
    for a in 0..4 {
        for b in 0..4 {
            m[a][b] = v[4 * a + b];
        }
    }
    m
}

pub fn idx(a: usize, b: usize, c: usize, d: usize) -> usize {
    ((a * 4 + b) * 4 + c) * 4 + d
}

/// Raises index `slot` of a rank-4 array with `g^ab`.
pub fn raise(t: &[f64], gi: &M4, slot: usize) -> Vec<f64> {
    let mut out = vec![0.0; 256];
    for (flat, o) in out.iter_mut().enumerate() {
        let mut ix = [flat / 64, flat / 16 % 4, flat / 4 % 4, flat % 4];
        let a = ix[slot];
        let mut s = 0.0;
        for e in 0..4 {
            ix[slot] = e;
            s += gi[a][e] * t[idx(ix[0], ix[1], ix[2], ix[3])];
        }
        *o = s;
    }
    out
}

// ---------------------------------------------------------------------------------------
// Linear algebra and the independent transformations.

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// The boost from the scene to the rest frame of velocity `v`: `x'^a = L[a][b] x^b`, with
/// `(gamma - 1)/v^2` computed as such (the files write `gamma^2/(gamma + 1)`).
pub fn boost(v: [f64; 3]) -> M4 {
    let v2 = dot(v, v);
    let g = 1.0 / (1.0 - v2).sqrt();
    let k = if v2 == 0.0 { 0.0 } else { (g - 1.0) / v2 };
    let mut l = [[0.0; 4]; 4];
    l[0][0] = g;
    for i in 0..3 {
        l[0][i + 1] = -g * v[i];
        l[i + 1][0] = -g * v[i];
        for j in 0..3 {
            l[i + 1][j + 1] = if i == j { 1.0 } else { 0.0 } + k * v[i] * v[j];
        }
    }
    l
}

pub fn apply(l: &M4, x: [f64; 4]) -> [f64; 4] {
    let mut y = [0.0; 4];
    for a in 0..4 {
        for b in 0..4 {
            y[a] += l[a][b] * x[b];
        }
    }
    y
}

pub fn inverse(l: &M4) -> M4 {
    // Gauss-Jordan with partial pivoting.
    let mut a = *l;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        inv.swap(c, p);
        let d = a[c][c];
        for j in 0..4 {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..4 {
            if r != c {
                let f = a[r][c];
                for j in 0..4 {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    inv
}

/// The rotation (as a 4x4 map, time untouched) about `z` by `phi`, then taking `z` to `n`.
pub fn rotation(n: [f64; 3], phi: f64) -> M4 {
    let (s, c) = phi.sin_cos();
    let rz = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
    // Rodrigues: about k = z x n / |z x n| by the angle between z and n.
    let k = unit(cross([0.0, 0.0, 1.0], n));
    let (st, ct) = ((1.0 - n[2] * n[2]).sqrt(), n[2]);
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    let mut ra = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let kk: f64 = (0..3).map(|m| kx[i][m] * kx[m][j]).sum();
            ra[i][j] = if i == j { 1.0 } else { 0.0 } + st * kx[i][j] + (1.0 - ct) * kk;
        }
    }
    let mut r = [[0.0; 4]; 4];
    r[0][0] = 1.0;
    for i in 0..3 {
        for j in 0..3 {
            r[i + 1][j + 1] = (0..3).map(|m| ra[i][m] * rz[m][j]).sum();
        }
    }
    r
}

/// `g_ab = A^c_a A^d_b g'_cd` for the linear change of coordinates `x' = A x + const`.
pub fn pull_metric(a: &M4, gp: &M4) -> M4 {
    let mut g = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    g[i][j] += a[c][i] * a[d][j] * gp[c][d];
                }
            }
        }
    }
    g
}

/// `∂_c g_ab = A^e_c A^f_a A^h_b ∂'_e g'_fh` (`dg[c][a][b]`, flat).
pub fn pull_dg(a: &M4, dgp: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; 64];
    for c in 0..4 {
        for i in 0..4 {
            for j in 0..4 {
                let mut s = 0.0;
                for e in 0..4 {
                    for f in 0..4 {
                        for h in 0..4 {
                            s += a[e][c] * a[f][i] * a[h][j] * dgp[16 * e + 4 * f + h];
                        }
                    }
                }
                out[16 * c + 4 * i + j] = s;
            }
        }
    }
    out
}

/// `Γ^a_bc = (A^-1)^a_d Γ'^d_ef A^e_b A^f_c` (`gamma[a][b][c]`, flat).
pub fn pull_christoffel(a: &M4, gp: &[f64]) -> Vec<f64> {
    let ai = inverse(a);
    let mut out = vec![0.0; 64];
    for i in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                let mut s = 0.0;
                for d in 0..4 {
                    for e in 0..4 {
                        for f in 0..4 {
                            s += ai[i][d] * gp[16 * d + 4 * e + f] * a[e][b] * a[f][c];
                        }
                    }
                }
                out[16 * i + 4 * b + c] = s;
            }
        }
    }
    out
}

/// Asserts `|got - want| <= tol · max |want|` componentwise.
pub fn close(what: &str, got: &[f64], want: &[f64], tol: f64) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    let mut worst = 0.0f64;
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let e = (g - w).abs() / scale;
        assert!(
            e <= tol,
            "{what}: component {i}: {g} vs {w} (error {e:e} of the largest, {scale:e})"
        );
        worst = worst.max(e);
    }
    worst
}

pub fn flat(m: &M4) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// A small deterministic generator (xorshift), uniform in [0, 1).
pub struct Rng(pub u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    pub fn direction(&mut self) -> [f64; 3] {
        loop {
            let v = [
                self.range(-1., 1.),
                self.range(-1., 1.),
                self.range(-1., 1.),
            ];
            let n2 = dot(v, v);
            if n2 > 0.05 && n2 < 1.0 {
                return unit(v);
            }
        }
    }
    /// A rest-frame position at distance 4 to 12 from the hole and at least 1 from its axis.
    pub fn away(&mut self, n: [f64; 3]) -> [f64; 3] {
        loop {
            let d = self.direction();
            let r = self.range(4.0, 12.0);
            let xi = [r * d[0], r * d[1], r * d[2]];
            if dot(cross(xi, n), cross(xi, n)) > 1.0 {
                return xi;
            }
        }
    }
}

/// Is the rest-frame position `xi` at least 3.5 from the hole and 1 from the axis `n`?
pub fn is_away(xi: [f64; 3], n: [f64; 3]) -> bool {
    dot(xi, xi) > 3.5 * 3.5 && dot(cross(xi, n), cross(xi, n)) > 1.0
}

pub const Z: [f64; 3] = [0.0, 0.0, 1.0];
pub const M: f64 = 1.0;

pub fn kerr_params(k: &Kern, a: f64, n: [f64; 3], p: [f64; 3], v: [f64; 3]) -> Vec<f64> {
    k.params(&[
        ("M", M),
        ("a", a),
        ("nx", n[0]),
        ("ny", n[1]),
        ("nz", n[2]),
        ("px", p[0]),
        ("py", p[1]),
        ("pz", p[2]),
        ("vx", v[0]),
        ("vy", v[1]),
        ("vz", v[2]),
    ])
}

pub fn schwarzschild_params(k: &Kern, p: [f64; 3], v: [f64; 3]) -> Vec<f64> {
    k.params(&[
        ("M", M),
        ("px", p[0]),
        ("py", p[1]),
        ("pz", p[2]),
        ("vx", v[0]),
        ("vy", v[1]),
        ("vz", v[2]),
    ])
}

pub fn tilted_params(k: &Kern, a: f64, n: [f64; 3], p: [f64; 3]) -> Vec<f64> {
    k.params(&[
        ("M", M),
        ("a", a),
        ("nx", n[0]),
        ("ny", n[1]),
        ("nz", n[2]),
        ("px", p[0]),
        ("py", p[1]),
        ("pz", p[2]),
    ])
}

/// A circular orbit: centre, radius, angular velocity, phase and the orthonormal pair
/// `(u, w)` of its plane.
#[derive(Clone, Copy)]
pub struct Orbit {
    pub c: [f64; 3],
    pub rho: f64,
    pub omega: f64,
    pub phase: f64,
    pub u: [f64; 3],
    pub w: [f64; 3],
}

impl Orbit {
    pub fn seeded(rng: &mut Rng, speed: f64) -> Orbit {
        let u = rng.direction();
        let w = unit(cross(u, rng.direction()));
        let rho = rng.range(5.0, 15.0);
        Orbit {
            c: [rng.range(-3., 3.), rng.range(-3., 3.), rng.range(-3., 3.)],
            rho,
            omega: speed / rho,
            phase: rng.range(0.0, 6.28),
            u,
            w,
        }
    }
    /// `(X(t), v(t))`.
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let (s, c) = (self.omega * t + self.phase).sin_cos();
        let x = std::array::from_fn(|i| self.c[i] + self.rho * (c * self.u[i] + s * self.w[i]));
        let v = std::array::from_fn(|i| self.rho * self.omega * (c * self.w[i] - s * self.u[i]));
        (x, v)
    }
    pub fn params(&self, k: &Kern, kerr: Option<(f64, [f64; 3])>) -> Vec<f64> {
        let mut set = vec![
            ("M", M),
            ("cx", self.c[0]),
            ("cy", self.c[1]),
            ("cz", self.c[2]),
            ("rho", self.rho),
            ("omega", self.omega),
            ("phase", self.phase),
            ("ux", self.u[0]),
            ("uy", self.u[1]),
            ("uz", self.u[2]),
            ("wx", self.w[0]),
            ("wy", self.w[1]),
            ("wz", self.w[2]),
        ];
        if let Some((a, n)) = kerr {
            set.extend([("a", a), ("nx", n[0]), ("ny", n[1]), ("nz", n[2])]);
        }
        k.params(&set)
    }
}

/// The separation `x - X(t)` at one scene time whose rest-frame position (velocity `v`) is
/// `xi`: the component along `v` contracted by `gamma`.
pub fn separation(xi: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let v2 = dot(v, v);
    if v2 == 0.0 {
        return xi;
    }
    let g = 1.0 / (1.0 - v2).sqrt();
    let along = dot(v, xi) / v2 * (1.0 - 1.0 / g);
    std::array::from_fn(|i| xi[i] - along * v[i])
}

/// The scene event whose rest-frame position (hole at `p` at t = 0, velocity `v`) is `xi`,
/// at rest-frame time `tau`.
pub fn scene_event(xi: [f64; 3], tau: f64, p: [f64; 3], v: [f64; 3]) -> [f64; 4] {
    let y = apply(&inverse(&boost(v)), [tau, xi[0], xi[1], xi[2]]);
    [y[0], y[1] + p[0], y[2] + p[1], y[3] + p[2]]
}
