//! The code generator on a hand-made program with every instruction and output slot kind
//! (some of which no shipped metric's trait functions use, such as a negated output): its
//! machine code gives `Program::eval`'s bits, in the scalar and in the two-lane variant.

use cas::optimize::program::{Inst, Program, Reg};
use cas::{Func, Q};
use metric_jit::codegen::{Jit, Slot};

fn program() -> Program {
    use Inst::*;
    let r = Reg;
    let insts = vec![
        Input(0),                 // r0: x0
        Input(1),                 // r1: x1
        Input(4),                 // r2: the parameter (compiled in)
        Input(5),                 // r3: the first extra input
        Const(Q::new(3, 2)),      // r4
        Add(r(0), r(1)),          // r5 (positive)
        Sub(r(5), r(2)),          // r6
        Mul(r(6), r(3)),          // r7
        Div(r(7), r(4)),          // r8
        Neg(r(8)),                // r9
        Sqrt(r(5)),               // r10
        Powf(r(5), Q::new(1, 3)), // r11
        Call(Func::Sin, r(7)),    // r12
        Call(Func::Cos, r(7)),    // r13
        Call(Func::Tan, r(3)),    // r14
        Call(Func::Exp, r(3)),    // r15
        Call(Func::Log, r(5)),    // r16
        Const(Q::new(-7, 3)),     // r17
        Mul(r(16), r(17)),        // r18
    ];
    let n = insts.len();
    Program {
        insts,
        outputs: (5..n as u32).map(Reg).collect(),
        prelude: vec![false; n],
    }
}

fn slots(prog: &Program) -> Vec<Slot> {
    let mut s: Vec<Slot> = prog.outputs.iter().map(|&r| Slot::Value(r)).collect();
    s.push(Slot::Neg(Reg(8)));
    s.push(Slot::Zero);
    s.push(Slot::Neg(Reg(9)));
    s
}

/// What the program gives at `inputs` (coordinates, the parameter, the rest), through `slots`.
fn expected(prog: &Program, slots: &[Slot], inputs: &[f64]) -> Vec<u64> {
    let mut all = prog.clone();
    all.outputs = (0..prog.insts.len() as u32).map(Reg).collect();
    let v = all.eval(inputs);
    slots
        .iter()
        .map(|s| match *s {
            Slot::Zero => 0.0f64,
            Slot::Value(r) => v[r.index()],
            Slot::Neg(r) => -v[r.index()],
        })
        .map(f64::to_bits)
        .collect()
}

#[test]
fn every_instruction_and_slot_gives_the_programs_bits() {
    let prog = program();
    let slots = slots(&prog);
    let param = 0.625;
    let mut jit = Jit::new().unwrap();
    let none = vec![None; prog.insts.len()];
    let scalar = jit
        .define("test", &prog, &slots, &none, false, &[param])
        .unwrap();
    let lanes = jit
        .define("test", &prog, &slots, &none, true, &[param])
        .unwrap();
    let (module, fns) = jit.finish(&[scalar, lanes]).unwrap();
    let points = [
        [0.0, 1.5, 2.25, -0.5, 0.75],
        [3.0, 0.125, -1.0, 7.0, -0.3],
        [1e-3, 2.0, 0.0, 0.0, 1.1],
    ];
    for (i, pt) in points.iter().enumerate() {
        // The program's inputs: four coordinates, the parameter, one more.
        let full = [pt[0], pt[1], pt[2], pt[3], param, pt[4]];
        let want = expected(&prog, &slots, &full);
        let inp = [pt[0], pt[1], pt[2], pt[3], pt[4]];
        let mut out = vec![f64::NAN; slots.len()];
        // SAFETY: the function reads the 5 values of `inp` and writes `slots.len()` values.
        unsafe { (fns[0])(inp.as_ptr(), out.as_mut_ptr()) };
        let got: Vec<u64> = out.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, want, "point {i}");

        // Two lanes: this point and the next.
        let other = &points[(i + 1) % points.len()];
        #[repr(C, align(16))]
        struct A([f64; 10]);
        let mut inp2 = A([0.0; 10]);
        for k in 0..5 {
            inp2.0[2 * k] = pt[k];
            inp2.0[2 * k + 1] = other[k];
        }
        #[repr(C, align(16))]
        struct B([f64; 64]);
        let mut out2 = B([f64::NAN; 64]);
        // SAFETY: 5 two-lane inputs (aligned) and `slots.len()` two-lane outputs (within 64).
        unsafe { (fns[1])(inp2.0.as_ptr(), out2.0.as_mut_ptr()) };
        let full2 = [other[0], other[1], other[2], other[3], param, other[4]];
        let want2 = expected(&prog, &slots, &full2);
        for (k, (w, w2)) in want.iter().zip(&want2).enumerate() {
            assert_eq!(out2.0[2 * k].to_bits(), *w, "point {i} lane 0 slot {k}");
            assert_eq!(
                out2.0[2 * k + 1].to_bits(),
                *w2,
                "point {i} lane 1 slot {k}"
            );
        }
    }
    // SAFETY: the functions are not called again.
    unsafe { module.free_memory() };
}
