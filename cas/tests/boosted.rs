//! The boosted and tilted holes of `kernels/metrics/` (`kerr_moving`, `schwarzschild_moving`,
//! `kerr_orbit`, `schwarzschild_orbit`, `kerr_tilted`) against truth computed independently of
//! their files' formulas: Kerr and Schwarzschild at rest (`kerr.metric`,
//! `schwarzschild_ks.metric`), carried numerically in this test by a 4x4 Lorentz boost or a
//! 3x3 rotation as a linear change of coordinates; vacuum Ricci; Kerr's analytic Kretschmann
//! scalar at the rest-frame point; finite differences in time. Every kernel is the optimised
//! program that is emitted, run at seeded points away from the holes and off their axes.
use cas::derive::kernels::{Fill, Kernels};
use cas::derive::InverseMethod;
use cas::optimize::cse::{compile, CseOptions};
use cas::optimize::program::Program;
use std::path::Path;

type M4 = [[f64; 4]; 4];

// ---------------------------------------------------------------------------------------
// Loading and running the kernels.

/// A metric file's kernels, with the optimised programs of the functions the tests run.
struct Kern {
    name: String,
    params: Vec<String>,
    coords: Vec<String>,
    ks: Kernels,
    arena: cas::Arena,
    programs: Vec<(&'static str, Program, Vec<Fill>)>,
}

const FUNCTIONS: [&str; 5] = [
    "metric",
    "inverse_metric",
    "metric_derivatives",
    "christoffel",
    "riemann",
];

impl Kern {
    fn load(stem: &str) -> Kern {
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
    fn params(&self, set: &[(&str, f64)]) -> Vec<f64> {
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
    fn run(&self, name: &str, x: [f64; 4], p: &[f64]) -> Vec<f64> {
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

    fn metric(&self, x: [f64; 4], p: &[f64]) -> M4 {
        m4(&self.run("metric", x, p))
    }

    /// `R_abcd`, every component, rebuilt from the independent ones the kernel returns.
    fn riemann(&self, x: [f64; 4], p: &[f64]) -> Vec<f64> {
        let stored = self.run("riemann", x, p);
        self.ks.riemann_basis.rebuild[..256]
            .iter()
            .map(|terms| terms.iter().map(|&(s, i)| s as f64 * stored[i]).sum())
            .collect()
    }

    /// Ricci and the Kretschmann scalar from the `riemann` and `inverse_metric` kernels, with
    /// the sizes of what their sums add up.
    fn curvature(&self, x: [f64; 4], p: &[f64]) -> Curvature {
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
struct Curvature {
    /// `R_bd = g^ac R_abcd`.
    ricci: Vec<f64>,
    /// The largest `Σ_ac |g^ac R_abcd|`: the size of what Ricci's sums cancel.
    ricci_terms: f64,
    /// `R_abcd R^abcd`.
    kretschmann: f64,
    /// `Σ |R_abcd| |g^ae| |g^bf| |g^cg| |g^dh| |R_efgh|`: the size of what its sum cancels.
    kretschmann_terms: f64,
}

impl Curvature {
    fn ricci_max(&self) -> f64 {
        self.ricci.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

fn m4(v: &[f64]) -> M4 {
    let mut m = [[0.0; 4]; 4];
    for a in 0..4 {
        for b in 0..4 {
            m[a][b] = v[4 * a + b];
        }
    }
    m
}

fn idx(a: usize, b: usize, c: usize, d: usize) -> usize {
    ((a * 4 + b) * 4 + c) * 4 + d
}

/// Raises index `slot` of a rank-4 array with `g^ab`.
fn raise(t: &[f64], gi: &M4, slot: usize) -> Vec<f64> {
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

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// The boost from the scene to the rest frame of velocity `v`: `x'^a = L[a][b] x^b`, with
/// `(gamma - 1)/v^2` computed as such (the files write `gamma^2/(gamma + 1)`).
fn boost(v: [f64; 3]) -> M4 {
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

fn apply(l: &M4, x: [f64; 4]) -> [f64; 4] {
    let mut y = [0.0; 4];
    for a in 0..4 {
        for b in 0..4 {
            y[a] += l[a][b] * x[b];
        }
    }
    y
}

fn inverse(l: &M4) -> M4 {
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
fn rotation(n: [f64; 3], phi: f64) -> M4 {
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
fn pull_metric(a: &M4, gp: &M4) -> M4 {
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
fn pull_dg(a: &M4, dgp: &[f64]) -> Vec<f64> {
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
fn pull_christoffel(a: &M4, gp: &[f64]) -> Vec<f64> {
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
fn close(what: &str, got: &[f64], want: &[f64], tol: f64) -> f64 {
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

fn flat(m: &M4) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// A small deterministic generator (xorshift), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn direction(&mut self) -> [f64; 3] {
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
    fn away(&mut self, n: [f64; 3]) -> [f64; 3] {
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
fn is_away(xi: [f64; 3], n: [f64; 3]) -> bool {
    dot(xi, xi) > 3.5 * 3.5 && dot(cross(xi, n), cross(xi, n)) > 1.0
}

const Z: [f64; 3] = [0.0, 0.0, 1.0];
const M: f64 = 1.0;

fn kerr_params(k: &Kern, a: f64, n: [f64; 3], p: [f64; 3], v: [f64; 3]) -> Vec<f64> {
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

fn schwarzschild_params(k: &Kern, p: [f64; 3], v: [f64; 3]) -> Vec<f64> {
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

fn tilted_params(k: &Kern, a: f64, n: [f64; 3], p: [f64; 3]) -> Vec<f64> {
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
struct Orbit {
    c: [f64; 3],
    rho: f64,
    omega: f64,
    phase: f64,
    u: [f64; 3],
    w: [f64; 3],
}

impl Orbit {
    fn seeded(rng: &mut Rng, speed: f64) -> Orbit {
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
    fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let (s, c) = (self.omega * t + self.phase).sin_cos();
        let x = std::array::from_fn(|i| self.c[i] + self.rho * (c * self.u[i] + s * self.w[i]));
        let v = std::array::from_fn(|i| self.rho * self.omega * (c * self.w[i] - s * self.u[i]));
        (x, v)
    }
    fn params(&self, k: &Kern, kerr: Option<(f64, [f64; 3])>) -> Vec<f64> {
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
fn separation(xi: [f64; 3], v: [f64; 3]) -> [f64; 3] {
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
fn scene_event(xi: [f64; 3], tau: f64, p: [f64; 3], v: [f64; 3]) -> [f64; 4] {
    let y = apply(&inverse(&boost(v)), [tau, xi[0], xi[1], xi[2]]);
    [y[0], y[1] + p[0], y[2] + p[1], y[3] + p[2]]
}

// ---------------------------------------------------------------------------------------
// The tests.

#[test]
fn parameters_inverse_forms_and_curvature_are_as_documented() {
    let kerr = ["M", "a", "nx", "ny", "nz"];
    let pv = ["px", "py", "pz", "vx", "vy", "vz"];
    let orbit = [
        "cx", "cy", "cz", "rho", "omega", "phase", "ux", "uy", "uz", "wx", "wy", "wz",
    ];
    let cat = |a: &[&str], b: &[&str]| -> Vec<String> {
        a.iter().chain(b).map(|s| s.to_string()).collect()
    };
    for (stem, params, method) in [
        (
            "kerr_moving",
            cat(&kerr, &pv),
            InverseMethod::KerrSchildNull,
        ),
        (
            "schwarzschild_moving",
            cat(&["M"], &pv),
            InverseMethod::KerrSchildNull,
        ),
        (
            "kerr_orbit",
            cat(&kerr, &orbit),
            InverseMethod::ShermanMorrison,
        ),
        (
            "schwarzschild_orbit",
            cat(&["M"], &orbit),
            InverseMethod::ShermanMorrison,
        ),
        (
            "kerr_tilted",
            cat(&kerr, &pv[..3]),
            InverseMethod::KerrSchildNull,
        ),
    ] {
        let k = Kern::load(stem);
        assert_eq!(k.params, params, "{stem}");
        assert_eq!(k.coords, ["t", "x", "y", "z"], "{stem}");
        assert_eq!(k.ks.derivation.inverse_method(), method, "{stem}");
        // Every Christoffel symbol and Riemann component is computed: none was taken for
        // zero by the symmetry detection (which needs finite samples of the Lorentz factor).
        for (f, want) in [("christoffel", 40), ("riemann", 20)] {
            let n = k.ks.get(f).unwrap().components(&k.arena);
            assert_eq!(n, want, "{stem}: {f} computes {n} components");
        }
    }
}

#[test]
fn at_rest_with_the_axis_along_z_they_are_kerr_and_schwarzschild() {
    let kerr = Kern::load("kerr");
    let schw = Kern::load("schwarzschild_ks");
    let moving = Kern::load("kerr_moving");
    let tilted = Kern::load("kerr_tilted");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(1);
    for i in 0..8 {
        let a = [0.0, 0.5, 0.9, 0.998][i % 4];
        let xi = rng.away(Z);
        let x = [rng.range(-5.0, 5.0), xi[0], xi[1], xi[2]];
        let pk = kerr.params(&[("M", M), ("a", a)]);
        let pm = kerr_params(&moving, a, Z, [0.0; 3], [0.0; 3]);
        let pt = tilted_params(&tilted, a, Z, [0.0; 3]);
        for f in ["metric", "metric_derivatives", "christoffel"] {
            let want = kerr.run(f, x, &pk);
            close(
                &format!("kerr_moving {f}"),
                &moving.run(f, x, &pm),
                &want,
                1e-12,
            );
            close(
                &format!("kerr_tilted {f}"),
                &tilted.run(f, x, &pt),
                &want,
                1e-12,
            );
        }
        let ps = schw.params(&[("M", M)]);
        let pm = schwarzschild_params(&smoving, [0.0; 3], [0.0; 3]);
        for f in ["metric", "metric_derivatives", "christoffel"] {
            let want = schw.run(f, x, &ps);
            let got = smoving.run(f, x, &pm);
            close(&format!("schwarzschild_moving {f}"), &got, &want, 1e-12);
        }
    }
}

#[test]
fn kerr_tilted_is_kerr_rotated() {
    let kerr = Kern::load("kerr");
    let tilted = Kern::load("kerr_tilted");
    let mut rng = Rng::new(2);
    for i in 0..8 {
        let a = [0.5, 0.9, 0.998, 0.3][i % 4];
        let n = rng.direction();
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        // Any rotation taking z to n, whatever it does about z: Kerr is axisymmetric.
        let r = rotation(n, rng.range(0.0, 6.28));
        let xk = rng.away(Z);
        let xk = [rng.range(-5.0, 5.0), xk[0], xk[1], xk[2]];
        let y = apply(&r, xk);
        let xt = [y[0], y[1] + p[0], y[2] + p[1], y[3] + p[2]];
        let pk = kerr.params(&[("M", M), ("a", a)]);
        let pt = tilted_params(&tilted, a, n, p);
        // x_kerr = R^T (x - p): g_tilted = R g_kerr R^T, and so on.
        let rt = inverse(&r);
        let want = pull_metric(&rt, &kerr.metric(xk, &pk));
        close(
            "metric",
            &flat(&tilted.metric(xt, &pt)),
            &flat(&want),
            1e-12,
        );
        let want = pull_dg(&rt, &kerr.run("metric_derivatives", xk, &pk));
        close(
            "∂g",
            &tilted.run("metric_derivatives", xt, &pt),
            &want,
            1e-12,
        );
        let want = pull_christoffel(&rt, &kerr.run("christoffel", xk, &pk));
        close("Γ", &tilted.run("christoffel", xt, &pt), &want, 1e-12);
    }
}

#[test]
fn moving_holes_are_boosted_holes_at_rest() {
    let kerr = Kern::load("kerr");
    let tilted = Kern::load("kerr_tilted");
    let moving = Kern::load("kerr_moving");
    let schw = Kern::load("schwarzschild_ks");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(3);
    let mut worst = 0.0f64;
    for i in 0..12 {
        let speed = [0.5, 0.9, 0.99, 0.2][i % 4];
        let a = [0.9, 0.5, 0.998, 0.7][i / 3 % 4];
        let d = rng.direction();
        let v = [speed * d[0], speed * d[1], speed * d[2]];
        // Tilted axes, and n = z, where the rest-frame truth is kerr.metric itself.
        let n = if i % 3 == 2 { Z } else { rng.direction() };
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        let xi = rng.away(n);
        let x = scene_event(xi, rng.range(-20.0, 20.0), p, v);
        // x' = L (x - (0, p)), so g_ab(x) = L^c_a L^d_b g'_cd(x').
        let l = boost(v);
        let xr = apply(&l, [x[0], x[1] - p[0], x[2] - p[1], x[3] - p[2]]);
        let (rest, pr) = if n == Z {
            (&kerr, kerr.params(&[("M", M), ("a", a)]))
        } else {
            (&tilted, tilted_params(&tilted, a, n, [0.0; 3]))
        };
        let pm = kerr_params(&moving, a, n, p, v);
        let want = pull_metric(&l, &rest.metric(xr, &pr));
        worst = worst.max(close(
            "kerr_moving metric",
            &flat(&moving.metric(x, &pm)),
            &flat(&want),
            1e-12,
        ));
        let want = pull_dg(&l, &rest.run("metric_derivatives", xr, &pr));
        let got = moving.run("metric_derivatives", x, &pm);
        worst = worst.max(close("kerr_moving ∂g", &got, &want, 1e-12));
        let want = pull_christoffel(&l, &rest.run("christoffel", xr, &pr));
        let got = moving.run("christoffel", x, &pm);
        worst = worst.max(close("kerr_moving Γ", &got, &want, 1e-12));

        let ps = schw.params(&[("M", M)]);
        let pm = schwarzschild_params(&smoving, p, v);
        let want = pull_metric(&l, &schw.metric(xr, &ps));
        let got = flat(&smoving.metric(x, &pm));
        worst = worst.max(close(
            "schwarzschild_moving metric",
            &got,
            &flat(&want),
            1e-12,
        ));
        let want = pull_christoffel(&l, &schw.run("christoffel", xr, &ps));
        let got = smoving.run("christoffel", x, &pm);
        worst = worst.max(close("schwarzschild_moving Γ", &got, &want, 1e-12));
    }
    eprintln!("boost: worst error {worst:e} of the largest component");
}

#[test]
fn inverse_metrics_invert() {
    let moving = Kern::load("kerr_moving");
    let smoving = Kern::load("schwarzschild_moving");
    let tilted = Kern::load("kerr_tilted");
    let orbit = Kern::load("kerr_orbit");
    let sorbit = Kern::load("schwarzschild_orbit");
    let mut rng = Rng::new(4);
    for i in 0..6 {
        let speed = [0.5, 0.9, 0.99][i % 3];
        let d = rng.direction();
        let v = [speed * d[0], speed * d[1], speed * d[2]];
        let n = rng.direction();
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        let x = scene_event(rng.away(n), rng.range(-20.0, 20.0), p, v);
        let o = Orbit::seeded(&mut rng, speed);
        let t = rng.range(-20.0, 20.0);
        let (xo, vo) = o.at(t);
        let dx = separation(rng.away(n), vo);
        let xo = [t, xo[0] + dx[0], xo[1] + dx[1], xo[2] + dx[2]];
        for (k, x, p) in [
            (&moving, x, kerr_params(&moving, 0.9, n, p, v)),
            (&smoving, x, schwarzschild_params(&smoving, p, v)),
            (&tilted, x, tilted_params(&tilted, 0.9, n, p)),
            (&orbit, xo, o.params(&orbit, Some((0.9, n)))),
            (&sorbit, xo, o.params(&sorbit, None)),
        ] {
            let g = k.metric(x, &p);
            let gi = m4(&k.run("inverse_metric", x, &p));
            let scale = g.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
                * gi.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for a in 0..4 {
                for b in 0..4 {
                    let s: f64 = (0..4).map(|c| g[a][c] * gi[c][b]).sum();
                    let want = if a == b { 1.0 } else { 0.0 };
                    assert!(
                        (s - want).abs() < 1e-13 * scale,
                        "{}: (g g^-1)[{a}][{b}] = {s}",
                        k.name
                    );
                }
            }
        }
    }
}

/// Kerr's Kretschmann scalar at the Kerr-Schild `r` and `a cos θ = a ζ / r`.
fn kerr_kretschmann(a: f64, xi: [f64; 3], n: [f64; 3]) -> f64 {
    let zeta = dot(n, xi);
    let w = (dot(xi, xi) - a * a) / 2.0;
    let r = (w + (w * w + a * a * zeta * zeta).sqrt()).sqrt();
    let (r2, c2) = (r * r, (a * zeta / r).powi(2));
    48.0 * M * M * (r2 - c2) * (r2 * r2 - 14.0 * r2 * c2 + c2 * c2) / (r2 + c2).powi(6)
}

#[test]
fn moving_holes_are_vacuum_with_the_kretschmann_scalar_of_their_rest_frame() {
    let moving = Kern::load("kerr_moving");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(5);
    let (mut worst_ricci, mut worst_k) = (0.0f64, 0.0f64);
    for i in 0..8 {
        let speed = [0.5, 0.9, 0.99, 0.0][i % 4];
        let a = [0.9, 0.998, 0.5, 0.7][i / 2 % 4];
        let d = rng.direction();
        let v = [speed * d[0], speed * d[1], speed * d[2]];
        let n = rng.direction();
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        let xi = rng.away(n);
        let x = scene_event(xi, rng.range(-20.0, 20.0), p, v);
        // The rest-frame position again, from the boost of the event.
        let xr = apply(&boost(v), [x[0], x[1] - p[0], x[2] - p[1], x[3] - p[2]]);
        let xr = [xr[1], xr[2], xr[3]];
        assert!(is_away(xr, n));
        for (k, params, kk) in [
            (
                &moving,
                kerr_params(&moving, a, n, p, v),
                kerr_kretschmann(a, xr, n),
            ),
            (
                &smoving,
                schwarzschild_params(&smoving, p, v),
                48.0 * M * M / dot(xr, xr).powi(3),
            ),
        ] {
            let c = k.curvature(x, &params);
            // Against the size of what the sums cancel: at 0.99 c the components are large
            // (the boost's gamma = 7 enters each index) while the invariants are not.
            let e = c.ricci_max() / c.ricci_terms;
            assert!(
                e < 1e-11,
                "{} at v = {speed}: |Ricci| {:e}, {e:e} of its terms",
                k.name,
                c.ricci_max()
            );
            worst_ricci = worst_ricci.max(e);
            // Relative to Schwarzschild's value at that distance (Kerr's K passes through 0),
            // allowing for the rounding of a sum whose terms are far larger than K.
            let scale = 48.0 * M * M / dot(xr, xr).powi(3);
            let e = (c.kretschmann - kk).abs();
            let bound = 1e-12 * scale + 1e-15 * c.kretschmann_terms;
            assert!(
                e < bound,
                "{} at v = {speed}: Kretschmann {} vs {kk}",
                k.name,
                c.kretschmann
            );
            worst_k = worst_k.max(e / bound);
        }
    }
    eprintln!(
        "vacuum: worst |Ricci| {worst_ricci:e} of its terms, Kretschmann error {worst_k:.3} of its bound"
    );
}

#[test]
fn orbits_agree_with_uniform_motion_at_each_instant() {
    let orbit = Kern::load("kerr_orbit");
    let moving = Kern::load("kerr_moving");
    let sorbit = Kern::load("schwarzschild_orbit");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(6);
    for i in 0..8 {
        let speed = [0.5, 0.9, 0.3, 0.99][i % 4];
        let a = [0.9, 0.5][i % 2];
        let n = rng.direction();
        let o = Orbit::seeded(&mut rng, speed);
        let t = rng.range(-30.0, 30.0);
        let (xh, v) = o.at(t);
        // A point at scene time t whose rest-frame position is away from the hole.
        let dx = separation(rng.away(n), v);
        let x = [t, xh[0] + dx[0], xh[1] + dx[1], xh[2] + dx[2]];
        let p = std::array::from_fn(|j| xh[j] - v[j] * t);
        for (ko, po, km, pm) in [
            (
                &orbit,
                o.params(&orbit, Some((a, n))),
                &moving,
                kerr_params(&moving, a, n, p, v),
            ),
            (
                &sorbit,
                o.params(&sorbit, None),
                &smoving,
                schwarzschild_params(&smoving, p, v),
            ),
        ] {
            let what = format!("{} at t = {t}", ko.name);
            let g = flat(&ko.metric(x, &po));
            close(
                &format!("{what}: metric"),
                &g,
                &flat(&km.metric(x, &pm)),
                1e-12,
            );
            // At a fixed time the two agree everywhere in space, so their spatial derivatives
            // agree too (the time derivatives do not: the orbit's velocity turns).
            let dgo = ko.run("metric_derivatives", x, &po);
            let dgm = km.run("metric_derivatives", x, &pm);
            close(&format!("{what}: ∂_i g"), &dgo[16..], &dgm[16..], 1e-12);
        }
    }
}

#[test]
fn orbit_time_derivatives_match_finite_differences() {
    let orbit = Kern::load("kerr_orbit");
    let sorbit = Kern::load("schwarzschild_orbit");
    let mut rng = Rng::new(7);
    let mut worst = 0.0f64;
    for i in 0..6 {
        let speed = [0.5, 0.9, 0.99][i % 3];
        let n = rng.direction();
        let o = Orbit::seeded(&mut rng, speed);
        let t = rng.range(-30.0, 30.0);
        let (xh, v) = o.at(t);
        let dx = separation(rng.away(n), v);
        let x = [t, xh[0] + dx[0], xh[1] + dx[1], xh[2] + dx[2]];
        for (k, p) in [
            (&orbit, o.params(&orbit, Some((0.9, n)))),
            (&sorbit, o.params(&sorbit, None)),
        ] {
            // Sixth-order central difference in t, step 1e-3.
            let h = 1e-3;
            let at = |s: f64| flat(&k.metric([t + s * h, x[1], x[2], x[3]], &p));
            let (m3, m2, m1) = (at(-3.0), at(-2.0), at(-1.0));
            let (p1, p2, p3) = (at(1.0), at(2.0), at(3.0));
            let fd: Vec<f64> = (0..16)
                .map(|j| {
                    (45.0 * (p1[j] - m1[j]) - 9.0 * (p2[j] - m2[j]) + (p3[j] - m3[j])) / (60.0 * h)
                })
                .collect();
            let dg = k.run("metric_derivatives", x, &p);
            // Relative to the largest ∂_c g_ab, so that components that vanish at this
            // instant do not demand an impossible relative accuracy.
            let scale = dg.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for j in 0..16 {
                let e = (dg[j] - fd[j]).abs() / scale;
                assert!(
                    e < 1e-8,
                    "{}: ∂_t g[{}][{}] = {} vs finite differences {}",
                    k.name,
                    j / 4,
                    j % 4,
                    dg[j],
                    fd[j]
                );
                worst = worst.max(e);
            }
            // The time derivative is not only the hole's translation: the boost turns. At
            // uniform motion ∂_t g = -v·∇g; on the orbit it is not.
            let drift: Vec<f64> = (0..16)
                .map(|j| -(0..3).map(|c| v[c] * dg[16 * (c + 1) + j]).sum::<f64>())
                .collect();
            let gap = (0..16).fold(0.0f64, |m, j| m.max((dg[j] - drift[j]).abs()));
            assert!(gap > 1e-6 * scale, "{}: ∂_t g is a translation", k.name);
        }
    }
    eprintln!("orbit ∂_t g: worst error {worst:e} of the largest ∂g");
}

#[test]
fn orbits_at_rest_are_kerr_and_schwarzschild_at_rest_and_accelerated_ones_are_not_vacuum() {
    let orbit = Kern::load("kerr_orbit");
    let moving = Kern::load("kerr_moving");
    let sorbit = Kern::load("schwarzschild_orbit");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(8);
    for _ in 0..4 {
        let n = rng.direction();
        let mut o = Orbit::seeded(&mut rng, 0.5);
        let t = rng.range(-30.0, 30.0);
        let xi = rng.away(n);
        // omega = 0: the hole sits at X = c + rho (cos(phase) u + sin(phase) w).
        let speed = o.omega * o.rho;
        o.omega = 0.0;
        let (xh, _) = o.at(t);
        let x = [t, xh[0] + xi[0], xh[1] + xi[1], xh[2] + xi[2]];
        for (ko, po, km, pm) in [
            (
                &orbit,
                o.params(&orbit, Some((0.9, n))),
                &moving,
                kerr_params(&moving, 0.9, n, xh, [0.0; 3]),
            ),
            (
                &sorbit,
                o.params(&sorbit, None),
                &smoving,
                schwarzschild_params(&smoving, xh, [0.0; 3]),
            ),
        ] {
            for f in ["metric", "metric_derivatives", "christoffel"] {
                let what = format!("{} at rest: {f}", ko.name);
                close(&what, &ko.run(f, x, &po), &km.run(f, x, &pm), 1e-12);
            }
            let c = ko.curvature(x, &po);
            assert!(
                c.ricci_max() < 1e-11 * c.ricci_terms,
                "{} at rest: Ricci",
                ko.name
            );
        }
        // Turning: the boost changes with time, and the spacetime is no longer vacuum.
        o.omega = speed / o.rho;
        let (xh, v) = o.at(t);
        let dx = separation(xi, v);
        let x = [t, xh[0] + dx[0], xh[1] + dx[1], xh[2] + dx[2]];
        for (k, p) in [
            (&orbit, o.params(&orbit, Some((0.9, n)))),
            (&sorbit, o.params(&sorbit, None)),
        ] {
            let c = k.curvature(x, &p);
            assert!(
                c.ricci_max() > 1e-3 * c.ricci_terms,
                "{} on its orbit: |Ricci| {:e}, {:e} of its terms",
                k.name,
                c.ricci_max(),
                c.ricci_max() / c.ricci_terms
            );
        }
    }
}
