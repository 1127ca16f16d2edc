//! Straight-line programs to machine code with Cranelift.
//!
//! Invariant: the machine code performs the program's operations, one Cranelift instruction
//! per program instruction, in the program's order and with the program's operands, so it
//! rounds exactly where the emitted Rust kernel rounds: `+ − × ÷`, `fneg` and `sqrt` are
//! correctly rounded IEEE operations in both; `powf`, `sin`, `cos`, `tan`, `exp` and `ln`
//! call the same Rust functions (through the `extern "C"` shims below); a fused multiply-add
//! is used exactly where `cas::optimize::fma` fuses and the build targets FMA (as
//! `kernels::lanes::fma` does). A lane variant computes every lane with the scalar
//! operations (packed `F64X2` arithmetic, the calls lane by lane), so each lane has the scalar
//! function's bits.

use cas::optimize::fma::Fma;
use cas::optimize::program::{Inst, Program, Reg};
use cas::Func;
use cranelift_codegen::ir::{
    types, AbiParam, FuncRef, InstBuilder, MemFlagsData, Signature, Type, UserFuncName, Value,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_codegen::Context;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, FuncId, Linkage, Module};

/// The signature of every compiled function: `inputs` holds the program's inputs in order but
/// the parameters, which are compiled in as constants (so: the coordinates, then the extra
/// vectors; in a lane variant, value `k` of lane `l` at `inputs[2 k + l]`), `out` receives the
/// outputs (likewise interleaved).
pub type RawFn = unsafe extern "C" fn(inputs: *const f64, out: *mut f64);

/// Where one value of a compiled function's output comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// `0.0`.
    Zero,
    /// The register's value.
    Value(Reg),
    /// Minus the register's value.
    Neg(Reg),
}

extern "C" fn shim_powf(a: f64, q: f64) -> f64 {
    a.powf(q)
}
extern "C" fn shim_sin(a: f64) -> f64 {
    a.sin()
}
extern "C" fn shim_cos(a: f64) -> f64 {
    a.cos()
}
extern "C" fn shim_tan(a: f64) -> f64 {
    a.tan()
}
extern "C" fn shim_exp(a: f64) -> f64 {
    a.exp()
}
extern "C" fn shim_ln(a: f64) -> f64 {
    a.ln()
}

/// The shims the compiled code calls, by symbol name: `powf(a, q)` and the elementary
/// functions of one argument.
const SHIMS: [(&str, usize); 6] = [
    ("metric_jit_powf", 2),
    ("metric_jit_sin", 1),
    ("metric_jit_cos", 1),
    ("metric_jit_tan", 1),
    ("metric_jit_exp", 1),
    ("metric_jit_ln", 1),
];

fn shim_address(i: usize) -> *const u8 {
    match i {
        0 => shim_powf as *const u8,
        1 => shim_sin as *const u8,
        2 => shim_cos as *const u8,
        3 => shim_tan as *const u8,
        4 => shim_exp as *const u8,
        _ => shim_ln as *const u8,
    }
}

fn shim_index(f: Func) -> usize {
    match f {
        Func::Sin => 1,
        Func::Cos => 2,
        Func::Tan => 3,
        Func::Exp => 4,
        Func::Log => 5,
    }
}

/// A JIT module being filled with functions.
pub struct Jit {
    module: JITModule,
    ctx: Context,
    fctx: FunctionBuilderContext,
    shims: Vec<FuncId>,
    defined: usize,
}

impl Jit {
    /// A module for the host machine (optimising for speed), with the shims registered.
    pub fn new() -> Result<Jit, String> {
        let mut flags = settings::builder();
        for (k, v) in [
            ("opt_level", "speed"),
            ("use_colocated_libcalls", "false"),
            ("is_pic", "false"),
        ] {
            flags
                .set(k, v)
                .map_err(|e| format!("cranelift setting {k}={v}: {e}"))?;
        }
        let isa = cranelift_native::builder()
            .map_err(|e| format!("this machine is not supported by Cranelift: {e}"))?
            .finish(settings::Flags::new(flags))
            .map_err(|e| format!("cannot configure Cranelift for this machine: {e}"))?;
        let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
        for (i, (name, _)) in SHIMS.iter().enumerate() {
            builder.symbol(*name, shim_address(i));
        }
        let mut module = JITModule::new(builder);
        let mut shims = Vec::new();
        for (name, args) in SHIMS {
            let mut sig = module.make_signature();
            for _ in 0..args {
                sig.params.push(AbiParam::new(types::F64));
            }
            sig.returns.push(AbiParam::new(types::F64));
            let id = module
                .declare_function(name, Linkage::Import, &sig)
                .map_err(|e| format!("cannot declare `{name}`: {e}"))?;
            shims.push(id);
        }
        let ctx = module.make_context();
        Ok(Jit {
            module,
            ctx,
            fctx: FunctionBuilderContext::new(),
            shims,
            defined: 0,
        })
    }

    fn signature(&self) -> Signature {
        let ptr = self.module.target_config().pointer_type();
        let mut sig = self.module.make_signature();
        sig.params.push(AbiParam::new(ptr));
        sig.params.push(AbiParam::new(ptr));
        sig
    }

    /// Compiles `prog` as a function that writes `slots` to `out`, fusing the additions of
    /// `fuse` (`fuse[i]` for register `i`). With `lanes`, over two lanes (`F64X2`). The
    /// program's inputs are four coordinates, then the parameters, which are compiled in as
    /// the constants `params`, then the rest: `inputs` holds the coordinates and the rest.
    pub fn define(
        &mut self,
        name: &str,
        prog: &Program,
        slots: &[Slot],
        fuse: &[Option<Fma>],
        lanes: bool,
        params: &[f64],
    ) -> Result<FuncId, String> {
        let sig = self.signature();
        let symbol = format!("metric_jit_{}_{}", self.defined, name);
        let id = self
            .module
            .declare_function(&symbol, Linkage::Local, &sig)
            .map_err(|e| format!("cannot declare `{name}`: {e}"))?;
        self.defined += 1;
        self.ctx.func.signature = sig;
        self.ctx.func.name = UserFuncName::user(0, id.as_u32());
        let config = self.module.target_config();
        {
            let mut b = FunctionBuilder::new(&mut self.ctx.func, &mut self.fctx);
            let refs: Vec<FuncRef> = self
                .shims
                .iter()
                .map(|&s| self.module.declare_func_in_func(s, b.func))
                .collect();
            let block = b.create_block();
            b.append_block_params_for_function_params(block);
            b.switch_to_block(block);
            let (inp, out) = (b.block_params(block)[0], b.block_params(block)[1]);
            let mut e = Emitter {
                b,
                params,
                refs,
                lanes,
                ty: if lanes { types::F64X2 } else { types::F64 },
                vals: Vec::with_capacity(prog.insts.len()),
            };
            let width = if lanes { 16 } else { 8 };
            let flags = MemFlagsData::trusted();
            for (i, inst) in prog.insts.iter().enumerate() {
                let v = match fuse.get(i).copied().flatten() {
                    Some(f) => e.fma(prog, f),
                    None => e.inst(inst, inp, width, flags)?,
                };
                e.vals.push(v);
            }
            for (k, slot) in slots.iter().enumerate() {
                let v = match *slot {
                    Slot::Zero => e.constant(0.0),
                    Slot::Value(r) => e.val(r),
                    Slot::Neg(r) => {
                        let x = e.val(r);
                        e.b.ins().fneg(x)
                    }
                };
                e.b.ins().store(flags, v, out, (k * width) as i32);
            }
            e.b.ins().return_(&[]);
            e.b.seal_all_blocks();
            e.b.finalize(config);
        }
        let r = self
            .module
            .define_function(id, &mut self.ctx)
            .map_err(|e| format!("Cranelift cannot compile `{name}`: {e:?}"));
        self.module.clear_context(&mut self.ctx);
        r?;
        Ok(id)
    }

    /// Links the module and returns it with the address of each function of `ids`.
    pub fn finish(mut self, ids: &[FuncId]) -> Result<(JITModule, Vec<RawFn>), String> {
        self.module
            .finalize_definitions()
            .map_err(|e| format!("cannot link the compiled kernels: {e}"))?;
        let fns = ids
            .iter()
            .map(|&id| {
                let p = self.module.get_finalized_function(id);
                // SAFETY: `id` was defined with the signature of `RawFn` (two pointers, no
                // return value) in the host's default calling convention, which is
                // `extern "C"`'s.
                unsafe { std::mem::transmute::<*const u8, RawFn>(p) }
            })
            .collect();
        Ok((self.module, fns))
    }
}

struct Emitter<'a> {
    b: FunctionBuilder<'a>,
    /// The parameter values, compiled in as constants (program inputs `4..4 + len`).
    params: &'a [f64],
    refs: Vec<FuncRef>,
    lanes: bool,
    ty: Type,
    vals: Vec<Value>,
}

impl Emitter<'_> {
    fn val(&self, r: Reg) -> Value {
        self.vals[r.index()]
    }

    fn constant(&mut self, c: f64) -> Value {
        let s = self.b.ins().f64const(c);
        if self.lanes {
            self.b.ins().splat(types::F64X2, s)
        } else {
            s
        }
    }

    /// A shim call on each lane.
    fn call(&mut self, shim: usize, a: Value, q: Option<f64>) -> Value {
        let f = self.refs[shim];
        let one = |b: &mut FunctionBuilder<'_>, x: Value| -> Value {
            let mut args = vec![x];
            if let Some(q) = q {
                args.push(b.ins().f64const(q));
            }
            let c = b.ins().call(f, &args);
            b.inst_results(c)[0]
        };
        if !self.lanes {
            return one(&mut self.b, a);
        }
        let x0 = self.b.ins().extractlane(a, 0);
        let x1 = self.b.ins().extractlane(a, 1);
        let y0 = one(&mut self.b, x0);
        let y1 = one(&mut self.b, x1);
        let v = self.b.ins().splat(types::F64X2, y0);
        self.b.ins().insertlane(v, y1, 1)
    }

    fn inst(
        &mut self,
        inst: &Inst,
        inp: Value,
        width: usize,
        flags: MemFlagsData,
    ) -> Result<Value, String> {
        let v = match inst {
            Inst::Input(k) if (4..4 + self.params.len()).contains(k) => {
                self.constant(self.params[k - 4])
            }
            Inst::Input(k) => {
                let slot = if *k < 4 { *k } else { k - self.params.len() };
                let off = i32::try_from(slot * width).map_err(|_| "too many inputs".to_string())?;
                self.b.ins().load(self.ty, flags, inp, off)
            }
            Inst::Const(q) => self.constant(q.to_f64()),
            Inst::Add(a, c) => {
                let (a, c) = (self.val(*a), self.val(*c));
                self.b.ins().fadd(a, c)
            }
            Inst::Sub(a, c) => {
                let (a, c) = (self.val(*a), self.val(*c));
                self.b.ins().fsub(a, c)
            }
            Inst::Mul(a, c) => {
                let (a, c) = (self.val(*a), self.val(*c));
                self.b.ins().fmul(a, c)
            }
            Inst::Div(a, c) => {
                let (a, c) = (self.val(*a), self.val(*c));
                self.b.ins().fdiv(a, c)
            }
            Inst::Neg(a) => {
                let a = self.val(*a);
                self.b.ins().fneg(a)
            }
            Inst::Sqrt(a) => {
                let a = self.val(*a);
                self.b.ins().sqrt(a)
            }
            Inst::Powf(a, q) => self.call(0, self.val(*a), Some(q.to_f64())),
            Inst::Call(f, a) => self.call(shim_index(*f), self.val(*a), None),
        };
        Ok(v)
    }

    /// `±x·y ± c` as one fused multiply-add, as `kernels::lanes::fma(±x, y, ±c)` computes it.
    fn fma(&mut self, prog: &Program, f: Fma) -> Value {
        let Inst::Mul(x, y) = prog.insts[f.product.index()] else {
            // `fma::select` fuses only multiplications; anything else is computed as is.
            return self.val(f.product);
        };
        let mut x = self.val(x);
        if f.neg_product {
            x = self.b.ins().fneg(x);
        }
        let mut c = self.val(f.addend);
        if f.neg_addend {
            c = self.b.ins().fneg(c);
        }
        let y = self.val(y);
        self.b.ins().fma(x, y, c)
    }
}
