use cas::optimize::cse::{compile, CseOptions};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let name = std::env::args().nth(2).unwrap();
    let mut l = cas::load_file(std::path::Path::new(&path)).unwrap();
    let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
    let f = ks.get(&name).unwrap();
    let inputs = ks.inputs(&l.metric, f);
    let p = compile(&l.arena, &f.roots, &inputs, &CseOptions::default()).unwrap();
    print!("{p}");
}
