//! Straight-line programs: the optimised form of a set of expressions that code generation
//! emits and that `metricgen eval` runs, so both compute exactly the same operations.
//!
//! Invariant: an instruction's operands are earlier registers; registers are numbered in
//! instruction order.

use crate::expr::rational::Q;
use crate::expr::Func;
use std::fmt;

/// A register: the value of one instruction.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Reg(pub u32);

impl Reg {
    /// Position in the program.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One instruction.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Inst {
    /// The `k`-th input value.
    Input(usize),
    /// A constant.
    Const(Q),
    /// `a + b`.
    Add(Reg, Reg),
    /// `a - b`.
    Sub(Reg, Reg),
    /// `a * b`.
    Mul(Reg, Reg),
    /// `a / b`.
    Div(Reg, Reg),
    /// `-a` (free: folded into the surrounding operation by the compiler).
    Neg(Reg),
    /// `sqrt(a)`.
    Sqrt(Reg),
    /// `a^q` for a non-integer rational `q` other than 1/2.
    Powf(Reg, Q),
    /// An elementary function.
    Call(Func, Reg),
}

impl Inst {
    /// The instruction with the operands of a commutative operation in register order, so
    /// that `a + b` and `b + a` hash-cons to one register.
    pub fn canonical(self) -> Inst {
        match self {
            Inst::Add(a, b) if a > b => Inst::Add(b, a),
            Inst::Mul(a, b) if a > b => Inst::Mul(b, a),
            other => other,
        }
    }

    /// Operands.
    pub fn operands(&self) -> Vec<Reg> {
        match self {
            Inst::Input(_) | Inst::Const(_) => vec![],
            Inst::Add(a, b) | Inst::Sub(a, b) | Inst::Mul(a, b) | Inst::Div(a, b) => vec![*a, *b],
            Inst::Neg(a) | Inst::Sqrt(a) | Inst::Powf(a, _) | Inst::Call(_, a) => vec![*a],
        }
    }
}

/// Operation counts, by the project's rules: a subtraction counts as an add, a negation as
/// nothing, integer powers as the multiplications they are emitted with, roots, non-integer
/// powers and elementary functions as calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub add: u64,
    /// Multiplications.
    pub mul: u64,
    /// Divisions.
    pub div: u64,
    /// Calls (`sqrt`, `sin`, `powf`, ...).
    pub call: u64,
}

impl OpCounts {
    /// All operations.
    pub fn total(&self) -> u64 {
        self.add + self.mul + self.div + self.call
    }

    /// Counts of one instruction.
    pub fn of(inst: &Inst) -> OpCounts {
        let mut c = OpCounts::default();
        match inst {
            Inst::Add(..) | Inst::Sub(..) => c.add = 1,
            Inst::Mul(..) => c.mul = 1,
            Inst::Div(..) => c.div = 1,
            Inst::Sqrt(_) | Inst::Powf(..) | Inst::Call(..) => c.call = 1,
            Inst::Input(_) | Inst::Const(_) | Inst::Neg(_) => {}
        }
        c
    }
}

impl std::ops::AddAssign for OpCounts {
    fn add_assign(&mut self, o: OpCounts) {
        self.add += o.add;
        self.mul += o.mul;
        self.div += o.div;
        self.call += o.call;
    }
}

impl fmt::Display for OpCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({} add, {} mul, {} div, {} call)",
            self.total(),
            self.add,
            self.mul,
            self.div,
            self.call
        )
    }
}

/// A straight-line program with named inputs and outputs.
#[derive(Clone, Debug, Default)]
pub struct Program {
    /// Instructions, in order.
    pub insts: Vec<Inst>,
    /// Output registers, in output order.
    pub outputs: Vec<Reg>,
    /// Registers that belong to the prelude (definitions such as the Kerr-Schild `r`),
    /// reported separately in operation counts.
    pub prelude: Vec<bool>,
}

impl Program {
    /// Evaluates the program on `inputs`.
    pub fn eval(&self, inputs: &[f64]) -> Vec<f64> {
        let mut v = vec![0.0; self.insts.len()];
        for (i, inst) in self.insts.iter().enumerate() {
            let g = |r: &Reg| v[r.index()];
            v[i] = match inst {
                Inst::Input(k) => inputs[*k],
                Inst::Const(q) => q.to_f64(),
                Inst::Add(a, b) => g(a) + g(b),
                Inst::Sub(a, b) => g(a) - g(b),
                Inst::Mul(a, b) => g(a) * g(b),
                Inst::Div(a, b) => g(a) / g(b),
                Inst::Neg(a) => -g(a),
                Inst::Sqrt(a) => g(a).sqrt(),
                Inst::Powf(a, q) => g(a).powf(q.to_f64()),
                Inst::Call(f, a) => f.apply(g(a)),
            };
        }
        self.outputs.iter().map(|r| v[r.index()]).collect()
    }

    /// How many times each register is used (by instructions and outputs).
    pub fn use_counts(&self) -> Vec<u32> {
        let mut uses = vec![0u32; self.insts.len()];
        for inst in &self.insts {
            for r in inst.operands() {
                uses[r.index()] += 1;
            }
        }
        for r in &self.outputs {
            uses[r.index()] += 1;
        }
        uses
    }

    /// For every register, whether its value depends on one of the inputs marked in `varying`
    /// (`varying[k]` for input `k`). In a four-lane kernel those are the values that differ from
    /// lane to lane; the others (functions of the parameters and constants) are scalars.
    pub fn depends_on(&self, varying: &[bool]) -> Vec<bool> {
        let mut dep = vec![false; self.insts.len()];
        for (i, inst) in self.insts.iter().enumerate() {
            dep[i] = match inst {
                Inst::Input(k) => varying.get(*k).copied().unwrap_or(false),
                _ => inst.operands().iter().any(|r| dep[r.index()]),
            };
        }
        dep
    }

    /// All operations, prelude included, with a division weighing four (a division takes
    /// several times the latency and throughput of a multiplication): what the optimiser
    /// minimises when it chooses between equal programs.
    pub fn weighted_cost(&self) -> u64 {
        let (b, pre) = self.counts();
        b.total() + pre.total() + 3 * (b.div + pre.div)
    }

    /// Operation counts outside and inside the prelude.
    pub fn counts(&self) -> (OpCounts, OpCounts) {
        let mut body = OpCounts::default();
        let mut prelude = OpCounts::default();
        for (i, inst) in self.insts.iter().enumerate() {
            if self.prelude.get(i).copied().unwrap_or(false) {
                prelude += OpCounts::of(inst);
            } else {
                body += OpCounts::of(inst);
            }
        }
        (body, prelude)
    }

    /// Replaces divisions by multiplications where that is cheaper at run time: by a
    /// constant, multiply by its reciprocal; by a register that divides two or more values,
    /// compute its reciprocal once and multiply (one division instead of several — divisions
    /// are the slowest arithmetic instruction, several times a multiplication).
    pub fn share_reciprocals(&mut self) {
        let n = self.insts.len();
        let mut den_uses = vec![0u32; n];
        for inst in &self.insts {
            if let Inst::Div(_, b) = inst {
                den_uses[b.index()] += 1;
            }
        }
        let mut insts: Vec<Inst> = Vec::with_capacity(n + 8);
        let mut prelude: Vec<bool> = Vec::with_capacity(n + 8);
        let mut map = vec![Reg(0); n];
        let mut inv: Vec<Option<Reg>> = vec![None; n];
        let mut one: Option<Reg> = None;
        let push = |insts: &mut Vec<Inst>, prelude: &mut Vec<bool>, inst: Inst, pre: bool| {
            insts.push(inst);
            prelude.push(pre);
            Reg((insts.len() - 1) as u32)
        };
        for i in 0..n {
            let pre = self.prelude.get(i).copied().unwrap_or(false);
            let m = |r: &Reg| map[r.index()];
            let inst = match &self.insts[i] {
                Inst::Div(a, b) => {
                    if let Inst::Const(q) = &self.insts[b.index()] {
                        if !q.is_zero() {
                            let k = push(&mut insts, &mut prelude, Inst::Const(q.pow(-1)), pre);
                            Inst::Mul(m(a), k)
                        } else {
                            Inst::Div(m(a), m(b))
                        }
                    } else if let Some(r) = inv[b.index()] {
                        Inst::Mul(m(a), r)
                    } else {
                        Inst::Div(m(a), m(b))
                    }
                }
                other => {
                    let mut o = other.clone();
                    match &mut o {
                        Inst::Add(a, b) | Inst::Sub(a, b) | Inst::Mul(a, b) => {
                            *a = m(a);
                            *b = m(b);
                        }
                        Inst::Neg(a) | Inst::Sqrt(a) | Inst::Powf(a, _) | Inst::Call(_, a) => {
                            *a = m(a)
                        }
                        _ => {}
                    }
                    o
                }
            };
            map[i] = push(&mut insts, &mut prelude, inst, pre);
            if den_uses[i] >= 2 && !matches!(self.insts[i], Inst::Const(_)) {
                let o = *one.get_or_insert_with(|| {
                    push(&mut insts, &mut prelude, Inst::Const(Q::one()), false)
                });
                let r = push(&mut insts, &mut prelude, Inst::Div(o, map[i]), pre);
                inv[i] = Some(r);
            }
        }
        self.outputs = self.outputs.iter().map(|r| map[r.index()]).collect();
        self.insts = insts;
        self.prelude = prelude;
    }

    /// Removes instructions no output depends on, renumbering registers.
    pub fn dead_code_elimination(&mut self) {
        let n = self.insts.len();
        let mut live = vec![false; n];
        for r in &self.outputs {
            live[r.index()] = true;
        }
        for i in (0..n).rev() {
            if live[i] {
                for r in self.insts[i].operands() {
                    live[r.index()] = true;
                }
            }
        }
        let mut map = vec![Reg(u32::MAX); n];
        let mut insts = Vec::with_capacity(n);
        let mut prelude = Vec::with_capacity(n);
        for i in 0..n {
            if !live[i] {
                continue;
            }
            let m = |r: Reg| map[r.index()];
            let inst = match &self.insts[i] {
                Inst::Input(k) => Inst::Input(*k),
                Inst::Const(q) => Inst::Const(q.clone()),
                Inst::Add(a, b) => Inst::Add(m(*a), m(*b)),
                Inst::Sub(a, b) => Inst::Sub(m(*a), m(*b)),
                Inst::Mul(a, b) => Inst::Mul(m(*a), m(*b)),
                Inst::Div(a, b) => Inst::Div(m(*a), m(*b)),
                Inst::Neg(a) => Inst::Neg(m(*a)),
                Inst::Sqrt(a) => Inst::Sqrt(m(*a)),
                Inst::Powf(a, q) => Inst::Powf(m(*a), q.clone()),
                Inst::Call(f, a) => Inst::Call(*f, m(*a)),
            };
            map[i] = Reg(insts.len() as u32);
            insts.push(inst);
            prelude.push(self.prelude.get(i).copied().unwrap_or(false));
        }
        self.outputs = self.outputs.iter().map(|r| map[r.index()]).collect();
        self.insts = insts;
        self.prelude = prelude;
    }
}

impl fmt::Display for Program {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, inst) in self.insts.iter().enumerate() {
            let pre = if self.prelude.get(i).copied().unwrap_or(false) {
                "*"
            } else {
                " "
            };
            let s = match inst {
                Inst::Input(k) => format!("in{k}"),
                Inst::Const(q) => format!("{q}"),
                Inst::Add(a, b) => format!("r{} + r{}", a.0, b.0),
                Inst::Sub(a, b) => format!("r{} - r{}", a.0, b.0),
                Inst::Mul(a, b) => format!("r{} * r{}", a.0, b.0),
                Inst::Div(a, b) => format!("r{} / r{}", a.0, b.0),
                Inst::Neg(a) => format!("-r{}", a.0),
                Inst::Sqrt(a) => format!("sqrt(r{})", a.0),
                Inst::Powf(a, q) => format!("r{}^{q}", a.0),
                Inst::Call(func, a) => format!("{}(r{})", func.name(), a.0),
            };
            writeln!(f, "{pre}r{i} = {s}")?;
        }
        let outs: Vec<String> = self.outputs.iter().map(|r| format!("r{}", r.0)).collect();
        writeln!(f, "out {}", outs.join(" "))
    }
}
