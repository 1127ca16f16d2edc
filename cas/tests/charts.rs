//! `chart` and `escape` statements: the chart a metric file is in (stated, or read off its
//! coordinate names), every escape condition in order, and located errors for misuse.

use cas::lower::{load, render_errors};
use cas::model::{Chart, Cmp};

fn chart_of(src: &str) -> Chart {
    load(src).unwrap_or_else(|e| panic!("{e:?}")).metric.chart
}

/// The single error of `src`, rendered as `metricgen` prints it.
fn error(src: &str) -> String {
    let errs = load(src).err().expect("an error");
    assert_eq!(errs.len(), 1, "{errs:?}");
    render_errors(&errs, "m.metric", src)
}

const SPHERICAL: &str = "metric m\ncoordinates t r theta phi\ng[t,t] = -1\ng[r,r] = 1\n\
                         g[theta,theta] = r^2\ng[phi,phi] = r^2 sin(theta)^2\n";
const CARTESIAN: &str = "metric m\ncoordinates t x y z\ng_ab = eta_ab\n";

#[test]
fn the_chart_defaults_from_the_coordinate_names() {
    assert_eq!(chart_of(CARTESIAN), Chart::Cartesian);
    assert_eq!(chart_of(SPHERICAL), Chart::Spherical);
    // Any names for the time and the radius: the wormhole's `t l theta phi`.
    let wormhole = SPHERICAL
        .replace("t r theta", "t l theta")
        .replace("g[r,r]", "g[l,l]")
        .replace("r^2", "(1 + l^2)");
    assert_eq!(chart_of(&wormhole), Chart::Spherical);
    // Other names, and other coordinate counts, are Cartesian.
    let other = CARTESIAN.replace("t x y z", "u v w q");
    assert_eq!(chart_of(&other), Chart::Cartesian);
    assert_eq!(
        chart_of("metric m\ncoordinates t x\ng_ab = eta_ab\n"),
        Chart::Cartesian
    );
}

#[test]
fn a_chart_statement_wins() {
    assert_eq!(
        chart_of(&format!("{CARTESIAN}chart spherical\n")),
        Chart::Spherical
    );
    assert_eq!(
        chart_of(&format!("chart cartesian\n{SPHERICAL}")),
        Chart::Cartesian
    );
    let other = CARTESIAN.replace("t x y z", "t rho th ph");
    assert_eq!(
        chart_of(&format!("{other}chart spherical # rho, th, ph\n")),
        Chart::Spherical
    );
}

#[test]
fn chart_mistakes_are_located() {
    assert_eq!(
        error("metric m\ncoordinates t r\nchart spherical\ng[t,t] = -1\ng[r,r] = 1\n"),
        "m.metric:3:7: error: `chart spherical` needs 4 coordinates (time first, as in \
         `t, r, theta, phi`); the metric has 2: t, r\nchart spherical\n      ^^^^^^^^^"
    );
    assert_eq!(
        error("metric m\ncoordinates t x y\nchart  cartesian\ng_ab = eta_ab\n"),
        "m.metric:3:8: error: `chart cartesian` needs 4 coordinates (time first, as in \
         `t, x, y, z`); the metric has 3: t, x, y\nchart  cartesian\n       ^^^^^^^^^"
    );
    assert_eq!(
        error(&format!("{CARTESIAN}chart polar\n")),
        "m.metric:4:7: error: unknown chart `polar`; expected `cartesian` or `spherical`\n\
         chart polar\n      ^^^^^"
    );
    assert_eq!(
        error(&format!("{CARTESIAN}chart cartesian\nchart spherical\n")),
        "m.metric:5:7: error: a second `chart` statement; a metric has one chart\n\
         chart spherical\n      ^^^^^^^^^"
    );
}

#[test]
fn every_escape_statement_is_kept_in_order() {
    let src = format!(
        "{SPHERICAL}parameters R\nescape r > R\nescape r <= -R  # the other side\ncapture r^2 < 1\n"
    );
    let l = load(&src).unwrap();
    let ops: Vec<Cmp> = l.metric.escape.iter().map(|c| c.op).collect();
    assert_eq!(ops, [Cmp::Gt, Cmp::Le]);
    assert!(l.metric.capture.is_some());
    assert!(load(CARTESIAN).unwrap().metric.escape.is_empty());
    // Escape conditions are scalars over the declared names, like capture conditions.
    let bad = format!("{CARTESIAN}escape x > R\n");
    assert!(
        error(&bad).starts_with("m.metric:4:12: error: unknown name `R`"),
        "{}",
        error(&bad)
    );
}
