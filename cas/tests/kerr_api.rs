//! Kerr-Schild Kerr built through the library API: curvature against analytic truth.
use cas::derive::{Derivation, InverseMethod};
use cas::expr::eval::{eval_all, Env};
use cas::model::{KerrSchild, Metric};
use cas::{Arena, NodeId, SymKind, Q};

fn kerr(a: &mut Arena) -> Metric {
    let coords: Vec<_> = ["t", "x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, n)| a.new_symbol(*n, SymKind::Coord(i)))
        .collect();
    let m = a.new_symbol("M", SymKind::Param);
    let sp = a.new_symbol("a", SymKind::Param);
    let [_, x, y, z] = [0, 1, 2, 3].map(|i| a.sym(coords[i]));
    let (mn, an) = (a.sym(m), a.sym(sp));
    let x2 = a.powi(x, 2);
    let y2 = a.powi(y, 2);
    let z2 = a.powi(z, 2);
    let r2v = a.add(&[x2, y2, z2]);
    let r2s = a.new_symbol(
        "R2",
        SymKind::Def {
            value: r2v,
            relation: None,
        },
    );
    let rr2 = a.sym(r2s);
    let a2 = a.powi(an, 2);
    let w = a.sub(rr2, a2);
    let half_w = a.scale(Q::new(1, 2), w);
    let hw2 = a.powi(half_w, 2);
    let a2z2 = a.mul(&[a2, z2]);
    let inner = a.add(&[hw2, a2z2]);
    let sq = a.sqrt(inner);
    let r2e = a.add(&[half_w, sq]);
    let rv = a.sqrt(r2e);
    let r = a.new_symbol(
        "r",
        SymKind::Def {
            value: rv,
            relation: None,
        },
    );
    let rn = a.sym(r);
    let r4 = a.powi(rn, 4);
    let r2 = a.powi(rn, 2);
    let wr2 = a.mul(&[w, r2]);
    let t = a.sub(r4, wr2);
    let rel = a.sub(t, a2z2);
    a.set_symbol_kind(
        r,
        SymKind::Def {
            value: rv,
            relation: Some(rel),
        },
    );
    let r3 = a.powi(rn, 3);
    let num = a.mul(&[mn, r3]);
    let den = a.add(&[r4, a2z2]);
    let hv = a.div(num, den);
    let h = a.new_symbol(
        "H",
        SymKind::Def {
            value: hv,
            relation: None,
        },
    );
    let hn = a.sym(h);
    let one = a.int(1);
    let ra2 = a.add(&[r2, a2]);
    let rx = a.mul(&[rn, x]);
    let ay = a.mul(&[an, y]);
    let ry = a.mul(&[rn, y]);
    let ax = a.mul(&[an, x]);
    let n1 = a.add(&[rx, ay]);
    let n2 = a.sub(ry, ax);
    let l1 = a.div(n1, ra2);
    let l2 = a.div(n2, ra2);
    let l3 = a.div(z, rn);
    let l = vec![one, l1, l2, l3];
    let scale = a.scale(Q::from(2), hn);
    let mut flat = vec![vec![a.int(0); 4]; 4];
    flat[0][0] = a.int(-1);
    for i in 1..4 {
        flat[i][i] = a.int(1);
    }
    let mut g = vec![vec![a.int(0); 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let p = a.mul(&[scale, l[i], l[j]]);
            g[i][j] = a.add(&[flat[i][j], p]);
        }
    }
    Metric {
        name: "kerr".into(),
        coords,
        params: vec![m, sp],
        g,
        kerr_schild: Some(KerrSchild { flat, scale, l }),
        kerr_schild_sum: Vec::new(),
        capture: None,
        escape: vec![],
        chart: cas::model::Chart::Cartesian,
        declared: Default::default(),
        g_span: Default::default(),
    }
}

#[test]
fn kerr_is_vacuum_and_matches_kretschmann() {
    let mut a = Arena::new();
    let metric = kerr(&mut a);
    let t0 = std::time::Instant::now();
    let mut c = Derivation::new(&mut a, &metric).unwrap();
    eprintln!("derive: {:?}, {} nodes", t0.elapsed(), a.len());
    assert_eq!(c.inverse_method(), InverseMethod::KerrSchildNull);
    let ric = c.ricci(&mut a).unwrap().components(&mut a).data;
    let k = c.kretschmann(&mut a).unwrap();
    eprintln!("ricci+K: {:?}, {} nodes", t0.elapsed(), a.len());
    let roots: Vec<NodeId> = ric
        .iter()
        .copied()
        .chain([k])
        .chain(c.riemann().values.iter().copied())
        .collect();
    for &(m, spin, x, y, z) in &[
        (1.0, 0.9, 3.0, 4.0, 5.0),
        (1.0, 0.998, 1.2, -0.3, 0.4),
        (1.0, 0.5, 1e-6, 1e-6, 2.0),
    ] {
        let mut env = Env::new();
        env.set(metric.coords[0], 0.0)
            .set(metric.coords[1], x)
            .set(metric.coords[2], y)
            .set(metric.coords[3], z);
        env.set(metric.params[0], m).set(metric.params[1], spin);
        let v = eval_all(&a, &env, &roots);
        let riem_max = v[17..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let ric_max = v[..16].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // analytic K
        let r2 = x * x + y * y + z * z;
        let w = (r2 - spin * spin) / 2.0;
        let r = (w + (w * w + spin * spin * z * z).sqrt()).sqrt();
        let cth = z / r;
        let (a2, c2) = (spin * spin, cth * cth);
        let kk = 48.0
            * m
            * m
            * (r.powi(6) - 15.0 * a2 * r.powi(4) * c2 + 15.0 * a2 * a2 * r * r * c2 * c2
                - a2.powi(3) * c2.powi(3))
            / (r * r + a2 * c2).powi(6);
        eprintln!("ricci/riem {:e}  K {} vs {}", ric_max / riem_max, v[16], kk);
        assert!(ric_max / riem_max < 1e-9);
        assert!(((v[16] - kk) / kk).abs() < 1e-10);
    }
}
