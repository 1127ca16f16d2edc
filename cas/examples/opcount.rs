use cas::optimize::cse::{compile, raw_counts, CseOptions};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mut l = cas::load_file(std::path::Path::new(&path)).unwrap();
    let t0 = std::time::Instant::now();
    let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
    let t1 = t0.elapsed();
    for f in &ks.functions {
        let inputs = ks.inputs(&l.metric, f);
        let t = std::time::Instant::now();
        let p = compile(&l.arena, &f.roots, &inputs, &CseOptions::default()).unwrap();
        let dt = t.elapsed();
        let (body, pre) = p.counts();
        let raw = raw_counts(&l.arena, &f.roots, &inputs).unwrap();
        println!(
            "{:24} comps {:3}  cse {}  prelude {}  raw {}  [{:?}]",
            f.name,
            f.components(&l.arena),
            body,
            pre.total(),
            raw.total(),
            dt
        );
    }
    println!("derive {:?}, total {:?}", t1, t0.elapsed());
}
