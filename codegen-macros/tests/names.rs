//! Metric names that clash with Rust or with the generated code's own names: keywords that
//! cannot be raw identifiers (`self`, `crate`), a parameter named like a vector component
//! (`k0`), like an argument (`x`, `p`, `params`), like a temporary (`tmp3`), like a constant
//! of the module (`CHART`) or a prelude variant (`None`). Each metric compiles, and its kernels
//! compute what the same metric written with harmless names computes.

use codegen_macros::metric;

#[metric(
    coordinates = "t self y z",
    parameters = "k0 x p params",
    g = "g[t,t] = -(1 - k0 / (1 + self^2 + y^2 + z^2))
         g[t,self] = x y / 10
         g[self,self] = 1 + p z^2
         g[y,y] = 1 + params self^2
         g[z,z] = 1 + x y^2 + k0 z^2 / 7"
)]
pub struct Clashing;

#[metric(
    coordinates = "t u y z",
    parameters = "a b c e",
    g = "g[t,t] = -(1 - a / (1 + u^2 + y^2 + z^2))
         g[t,u] = b y / 10
         g[u,u] = 1 + c z^2
         g[y,y] = 1 + e u^2
         g[z,z] = 1 + b y^2 + a z^2 / 7"
)]
pub struct Harmless;

#[metric(
    coordinates = "t crate theta phi",
    parameters = "tmp3 CHART None type",
    g = "g[t,t] = -(1 - 2 tmp3 / crate)
         g[crate,crate] = 1 / (1 - 2 tmp3 / crate) + CHART^2
         g[theta,theta] = crate^2 + None
         g[phi,phi] = (crate^2 + type) sin(theta)^2",
    capture = "crate < 2 tmp3"
)]
pub struct Keywords;

#[metric(
    coordinates = "t r theta phi",
    parameters = "M A B C",
    g = "g[t,t] = -(1 - 2 M / r)
         g[r,r] = 1 / (1 - 2 M / r) + A^2
         g[theta,theta] = r^2 + B
         g[phi,phi] = (r^2 + C) sin(theta)^2",
    capture = "r < 2 M"
)]
pub struct Plain;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-13 * (1.0 + a.abs().max(b.abs()))
}

fn same<const N: usize>(a: &[f64; N], b: &[f64; N], what: &str) {
    for i in 0..N {
        assert!(close(a[i], b[i]), "{what}[{i}]: {} against {}", a[i], b[i]);
    }
}

/// Deterministic pseudo-random numbers in `[lo, hi)`.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn vec4(&mut self, lo: f64, hi: f64) -> [f64; 4] {
        [0; 4].map(|_| self.next(lo, hi))
    }
}

#[test]
fn clashing_parameter_and_coordinate_names_compute_the_harmless_kernels() {
    let mut rng = Lcg(7);
    for _ in 0..50 {
        let [a, b, c, d] = rng.vec4(0.1, 0.9);
        let ours = clashing::ClashingParams {
            k0: a,
            x: b,
            p: c,
            params: d,
        };
        let theirs = harmless::HarmlessParams { a, b, c, e: d };
        let x = rng.vec4(-2.0, 2.0);
        let k = rng.vec4(-1.0, 1.0);
        let g = (clashing::metric(&x, &ours), harmless::metric(&x, &theirs));
        let gamma = (
            clashing::christoffel(&x, &ours),
            harmless::christoffel(&x, &theirs),
        );
        for i in 0..4 {
            same(&g.0[i], &g.1[i], "g");
            for j in 0..4 {
                same(&gamma.0[i][j], &gamma.1[i][j], "christoffel");
            }
        }
        same(
            &clashing::geodesic_acceleration(&x, &ours, &k),
            &harmless::geodesic_acceleration(&x, &theirs, &k),
            "geodesic_acceleration",
        );
        let (dx, dp) = clashing::hamiltonian_rhs(&x, &ours, &k);
        let (hx, hp) = harmless::hamiltonian_rhs(&x, &theirs, &k);
        same(&dx, &hx, "hamiltonian_rhs dx");
        same(&dp, &hp, "hamiltonian_rhs dp");
        let j = rng.vec4(-1.0, 1.0);
        same(
            &clashing::geodesic_deviation(&x, &ours, &k, &j),
            &harmless::geodesic_deviation(&x, &theirs, &k, &j),
            "geodesic_deviation",
        );
    }
}

#[test]
fn keyword_and_reserved_names_compute_the_plain_kernels() {
    let mut rng = Lcg(11);
    for _ in 0..50 {
        let [m, a, b, c] = rng.vec4(0.1, 0.9);
        let ours = keywords::KeywordsParams {
            tmp3: m,
            CHART: a,
            None: b,
            r#type: c,
        };
        let theirs = plain::PlainParams {
            M: m,
            A: a,
            B: b,
            C: c,
        };
        let x = [
            rng.next(-5.0, 5.0),
            rng.next(3.0, 30.0),
            rng.next(0.2, 2.9),
            rng.next(-3.0, 3.0),
        ];
        let k = rng.vec4(-1.0, 1.0);
        let g = (keywords::metric(&x, &ours), plain::metric(&x, &theirs));
        let gamma = (
            keywords::christoffel(&x, &ours),
            plain::christoffel(&x, &theirs),
        );
        for i in 0..4 {
            same(&g.0[i], &g.1[i], "g");
            for j in 0..4 {
                same(&gamma.0[i][j], &gamma.1[i][j], "christoffel");
            }
        }
        same(
            &keywords::geodesic_acceleration(&x, &ours, &k),
            &plain::geodesic_acceleration(&x, &theirs, &k),
            "geodesic_acceleration",
        );
        let (dx, dp) = keywords::hamiltonian_rhs(&x, &ours, &k);
        let (hx, hp) = plain::hamiltonian_rhs(&x, &theirs, &k);
        same(&dx, &hx, "hamiltonian_rhs dx");
        same(&dp, &hp, "hamiltonian_rhs dp");
        assert_eq!(
            keywords::is_captured(&x, &ours),
            plain::is_captured(&x, &theirs)
        );
    }
    assert_eq!(keywords::COORDINATES, ["t", "crate", "theta", "phi"]);
    assert_eq!(keywords::PARAMETERS, ["tmp3", "CHART", "None", "type"]);
}

/// The `Clashing` metric as a metric file, evaluated the way `metricgen eval` evaluates it
/// (the CAS's own optimised programs, no generated Rust involved): the kernels the macro
/// compiled, whose names had to give way, compute the same numbers. (A parameter merged with
/// a vector component inside the CAS would corrupt both sides alike; the comparison with
/// harmless names above is what catches that.)
#[test]
fn clashing_kernels_agree_with_the_evaluation_of_metricgen_eval() {
    let src = "metric clashing
coordinates t self y z
parameters k0 x p params
g[t,t] = -(1 - k0 / (1 + self^2 + y^2 + z^2))
g[t,self] = x y / 10
g[self,self] = 1 + p z^2
g[y,y] = 1 + params self^2
g[z,z] = 1 + x y^2 + k0 z^2 / 7
";
    let cas::Lowered { mut arena, metric } = cas::load(src).expect("loads");
    let kernels = cas::kernels(&mut arena, &metric).expect("derives");
    let eval = |name: &str, inputs: &[f64]| {
        cas::optimize::evaluate(&arena, &metric, &kernels, name, inputs)
            .expect("a kernel of that name")
            .expect("compiles")
    };
    let mut rng = Lcg(23);
    for _ in 0..20 {
        let [a, b, c, d] = rng.vec4(0.1, 0.9);
        let params = clashing::ClashingParams {
            k0: a,
            x: b,
            p: c,
            params: d,
        };
        let x = rng.vec4(-2.0, 2.0);
        let k = rng.vec4(-1.0, 1.0);
        let mut inputs = x.to_vec();
        inputs.extend([a, b, c, d]);
        let g = eval("metric", &inputs);
        let gamma = eval("christoffel", &inputs);
        let compiled_g = clashing::metric(&x, &params);
        let compiled_gamma = clashing::christoffel(&x, &params);
        for i in 0..4 {
            for j in 0..4 {
                assert!(close(compiled_g[i][j], g[i * 4 + j]), "g[{i}][{j}]");
                for l in 0..4 {
                    let v = gamma[(i * 4 + j) * 4 + l];
                    assert!(
                        close(compiled_gamma[i][j][l], v),
                        "christoffel[{i}][{j}][{l}]"
                    );
                }
            }
        }
        inputs.extend(k);
        let acc = eval("geodesic_acceleration", &inputs);
        let compiled = clashing::geodesic_acceleration(&x, &params, &k);
        for i in 0..4 {
            assert!(close(compiled[i], acc[i]), "geodesic_acceleration[{i}]");
        }
    }
}
