//! Opaque functions (`function f(r)`) computed by Rust functions the user names with
//! `numeric = "..."`: the kernels equal those of the same metric with the function written
//! out, and a metric whose kernels need a form nobody gave is an error naming the
//! declaration.

use codegen_macros::metric;

/// `f(r) = 1 - 2 M / r` with `M = 1`, and its first two derivatives.
pub fn f(r: f64) -> f64 {
    1.0 - 2.0 / r
}
pub fn df(r: f64) -> f64 {
    2.0 / (r * r)
}
pub fn ddf(r: f64) -> f64 {
    -4.0 / (r * r * r)
}

#[metric(
    coordinates = "t r theta phi",
    functions = "f(r)",
    g = "g[t,t] = -f
         g[r,r] = 1 / f
         g[theta,theta] = r^2
         g[phi,phi] = r^2 sin(theta)^2",
    numeric = "f = crate::f, f_dr = crate::df, f_drr = crate::ddf"
)]
pub struct Opaque;

#[metric(
    coordinates = "t r theta phi",
    parameters = "M",
    g = "g[t,t] = -(1 - 2 M / r)
         g[r,r] = 1 / (1 - 2 M / r)
         g[theta,theta] = r^2
         g[phi,phi] = r^2 sin(theta)^2"
)]
pub struct Written;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn numeric_forms_give_the_kernels_of_the_written_out_metric() {
    let theirs = written::WrittenParams { M: 1.0 };
    let ours = opaque::OpaqueParams::default();
    for (i, r) in [2.5, 3.0, 7.0, 40.0].into_iter().enumerate() {
        let x = [0.3 * i as f64, r, 0.4 + 0.5 * i as f64, 1.1];
        let (a, b) = (
            opaque::christoffel(&x, &ours),
            written::christoffel(&x, &theirs),
        );
        for p in 0..4 {
            for q in 0..4 {
                for s in 0..4 {
                    assert!(close(a[p][q][s], b[p][q][s]), "Γ[{p}][{q}][{s}] at r = {r}");
                }
            }
        }
        let (ra, rb) = (opaque::riemann(&x, &ours), written::riemann(&x, &theirs));
        assert_eq!(ra.len(), rb.len());
        for (k, (u, v)) in ra.iter().zip(&rb).enumerate() {
            assert!(close(*u, *v), "riemann[{k}] at r = {r}: {u} against {v}");
        }
    }
}
