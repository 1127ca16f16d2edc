//! Functions of the coordinates with no explicit form keep symbolic derivatives.
use cas::derive::Derivation;

#[test]
fn opaque_function_derivatives_stay_symbolic() {
    let src = "metric static\ncoordinates t r theta phi\nfunction f(r)\nfunction h(r)\n\
               g[t,t] = -f\ng[r,r] = h\ng[theta,theta] = r^2\ng[phi,phi] = r^2 sin(theta)^2\n";
    let mut l = cas::load(src).unwrap();
    let c = Derivation::new(&mut l.arena, &l.metric).unwrap();
    let gamma = c.christoffel().components(&mut l.arena);
    // Γ^r_tt = f' / (2 h), Γ^t_tr = f' / (2 f).
    let shown = format!("{}", l.arena.display(gamma.get(&[1, 0, 0])));
    assert!(shown.contains("f_dr"), "{shown}");
    let f = l.arena.symbol_by_name("f").unwrap();
    let fp = l.arena.symbol_by_name("f_dr").unwrap();
    let h = l.arena.symbol_by_name("h").unwrap();
    let mut env = cas::expr::eval::Env::new();
    env.set(f, 0.7).set(fp, 0.3).set(h, 1.9);
    for (i, v) in [0.0, 5.0, 1.0, 0.2].into_iter().enumerate() {
        env.set(l.metric.coords[i], v);
    }
    let mut ev = cas::expr::eval::Evaluator::new(&l.arena, env);
    assert!((ev.eval(gamma.get(&[1, 0, 0])) - 0.3 / (2.0 * 1.9)).abs() < 1e-15);
    assert!((ev.eval(gamma.get(&[0, 0, 1])) - 0.3 / (2.0 * 0.7)).abs() < 1e-15);
    // Second derivatives appear in the Riemann tensor as further symbols.
    let _ = c.riemann().components(&mut l.arena);
    assert!(l.arena.symbol_by_name("f_drr").is_some());
}

#[test]
fn opaque_function_of_an_undeclared_coordinate_is_a_located_error() {
    let src = "metric m\ncoordinates t r\nfunction f(q)\ng[t,t] = -f\ng[r,r] = 1\n";
    let errs = cas::load(src).err().expect("error");
    let shown = cas::lower::render_errors(&errs, "m.metric", src);
    assert!(
        shown.contains("m.metric:3:12") && shown.contains("unknown coordinate `q`"),
        "{shown}"
    );
}
