//! Index kinds and tensor heads: the declarations a tensor expression is checked against.
//!
//! Invariants: every letter belongs to at most one [`IndexKind`]; a head's declared symmetry
//! only exchanges slots of the same kind and position; heads are looked up by name *and* slot
//! pattern, so `g_ab` and `g^ab` are two heads (the metric and its inverse).

use super::error::{declaration, TensorError};
use super::expr::TensorExpr;
use super::perm::{Group, SignedPerm};

/// Index of an [`IndexKind`] in a [`Context`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct KindId(pub u16);

/// Index of a [`TensorHead`] in a [`Context`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct HeadId(pub u32);

/// What the indices of a kind stand for.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Role {
    /// Spacetime indices (`eta` is Minkowski, signature −,+,+,…).
    Spacetime,
    /// Spatial indices (`eta` is the identity).
    Spatial,
    /// Spinor indices (no coordinates: no derivatives).
    Spinor,
    /// Internal gauge indices (no coordinates: no derivatives).
    Gauge,
    /// Anything else.
    Other,
}

impl Role {
    /// Lower-case name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            Role::Spacetime => "spacetime",
            Role::Spatial => "spatial",
            Role::Spinor => "spinor",
            Role::Gauge => "gauge",
            Role::Other => "other",
        }
    }
}

/// A declared alphabet of index letters with a dimension and a role.
#[derive(Clone, Debug)]
pub struct IndexKind {
    /// Name used in messages (`spacetime`, `spatial`).
    pub name: String,
    /// Number of values an index takes.
    pub dim: usize,
    /// The letters that are indices of this kind.
    pub letters: Vec<char>,
    /// What the indices stand for.
    pub role: Role,
    /// For kinds whose values are chart coordinates: `coords[v]` is the position, in the chart,
    /// of the coordinate that value `v` differentiates by. `None`: derivatives are refused.
    pub coords: Option<Vec<usize>>,
}

/// Upper (contravariant) or lower (covariant).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Position {
    /// `^a`
    Upper,
    /// `_a`
    Lower,
}

/// One slot of a head: its index kind and position.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Slot {
    /// Kind of index the slot takes.
    pub kind: KindId,
    /// Whether the slot is upper.
    pub upper: bool,
}

/// What a head is, beyond its slots.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum HeadKind {
    /// A field: a function of position given by its components (or kept symbolic).
    Field,
    /// A constant (parameters such as `M`): its derivatives vanish.
    Constant,
    /// The coordinates `x^a`: `∂_b x^a = δ^a_b`.
    Coordinates,
    /// The identity `δ^a_b`.
    Delta,
    /// The flat metric `η` of the kind (constant).
    Flat,
    /// The metric `g_ab`.
    Metric,
    /// The inverse metric `g^ab`.
    InverseMetric,
    /// A scalar field with no explicit form, an opaque function of the coordinates; it may be
    /// written as a call, `f(t, r)`, whose arguments name what it depends on.
    Function,
}

impl HeadKind {
    /// Whether coordinate derivatives of the head vanish.
    pub fn is_constant(self) -> bool {
        matches!(self, HeadKind::Constant | HeadKind::Delta | HeadKind::Flat)
    }
}

/// The symmetry declared on a head, as generators of a group of signed slot permutations.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct HeadSymmetry {
    /// Generators (each acts on all the head's slots).
    pub generators: Vec<SignedPerm>,
}

impl HeadSymmetry {
    /// No symmetry.
    pub fn none() -> HeadSymmetry {
        HeadSymmetry::default()
    }

    /// Symmetric under any exchange among `slots` (of a head with `rank` slots).
    pub fn symmetric(rank: usize, slots: &[usize]) -> HeadSymmetry {
        HeadSymmetry::none().with_symmetric(rank, slots)
    }

    /// Antisymmetric under any exchange among `slots`.
    pub fn antisymmetric(rank: usize, slots: &[usize]) -> HeadSymmetry {
        HeadSymmetry::none().with_antisymmetric(rank, slots)
    }

    /// Riemann's monoterm symmetries on four slots: `R_abcd = −R_bacd = −R_abdc = R_cdab`.
    pub fn riemann() -> HeadSymmetry {
        HeadSymmetry::none()
            .with_antisymmetric(4, &[0, 1])
            .with_antisymmetric(4, &[2, 3])
            .with(SignedPerm::block_exchange(4, &[0, 1], &[2, 3], 1))
    }

    /// Adds symmetry among `slots`.
    pub fn with_symmetric(self, rank: usize, slots: &[usize]) -> HeadSymmetry {
        self.with_transpositions(rank, slots, 1)
    }

    /// Adds antisymmetry among `slots`.
    pub fn with_antisymmetric(self, rank: usize, slots: &[usize]) -> HeadSymmetry {
        self.with_transpositions(rank, slots, -1)
    }

    fn with_transpositions(mut self, rank: usize, slots: &[usize], sign: i8) -> HeadSymmetry {
        for w in slots.windows(2) {
            if w[0] < rank && w[1] < rank {
                self.generators
                    .push(SignedPerm::transposition(rank, w[0], w[1], sign));
            }
        }
        self
    }

    /// Adds one generator.
    pub fn with(mut self, g: SignedPerm) -> HeadSymmetry {
        self.generators.push(g);
        self
    }
}

/// A named tensor with typed slots and a declared symmetry.
#[derive(Clone, Debug)]
pub struct TensorHead {
    /// Name as written (`T`, `g`, `Gamma`).
    pub name: String,
    /// The slots, in order.
    pub slots: Vec<Slot>,
    /// Declared symmetry.
    pub symmetry: HeadSymmetry,
    /// What the head is.
    pub kind: HeadKind,
    /// The group generated by [`TensorHead::symmetry`].
    pub group: Group,
    /// A formula for the head (its free indices in slot order), used when symmetry detection
    /// is asked to look inside the head.
    pub definition: Option<TensorExpr>,
}

impl TensorHead {
    /// Number of slots.
    pub fn rank(&self) -> usize {
        self.slots.len()
    }
}

/// Index kinds and tensor heads.
#[derive(Clone, Debug)]
pub struct Context {
    kinds: Vec<IndexKind>,
    letter_kind: Vec<Option<KindId>>,
    heads: Vec<TensorHead>,
}

impl Default for Context {
    fn default() -> Self {
        Context::new()
    }
}

impl Context {
    /// A context with no kinds and no heads.
    pub fn new() -> Context {
        Context {
            kinds: Vec::new(),
            letter_kind: vec![None; 128],
            heads: Vec::new(),
        }
    }

    /// A context for an `n`-dimensional chart: one spacetime kind that owns every letter
    /// `a`–`z` and differentiates by the chart's coordinates in order, with the metric `g_ab`,
    /// its inverse `g^ab`, `δ^a_b`, `η_ab`, `η^ab` and the coordinates `x^a`.
    ///
    /// # Example
    /// ```
    /// use cas::tensor::{Context, TensorExpr};
    /// let ctx = Context::spacetime(4);
    /// let e = TensorExpr::parse("d_b x^a", &ctx).unwrap();
    /// assert_eq!(e.free().len(), 2);
    /// ```
    pub fn spacetime(n: usize) -> Context {
        let mut ctx = Context::new();
        let k = ctx
            .add_kind(
                "spacetime",
                n,
                "abcdefghijklmnopqrstuvwxyz",
                Role::Spacetime,
                Some((0..n).collect()),
            )
            .expect("a fresh context accepts its first kind");
        let sym = HeadSymmetry::symmetric(2, &[0, 1]);
        let lo = Slot {
            kind: k,
            upper: false,
        };
        let up = Slot {
            kind: k,
            upper: true,
        };
        ctx.add_head("g", vec![lo, lo], sym.clone(), HeadKind::Metric)
            .expect("fresh");
        ctx.add_head("g", vec![up, up], sym, HeadKind::InverseMetric)
            .expect("fresh");
        ctx.add_head("x", vec![up], HeadSymmetry::none(), HeadKind::Coordinates)
            .expect("fresh");
        ctx
    }

    /// Declares an index kind owning `letters`; also declares its `delta^a_b`, `delta_a^b`,
    /// `eta_ab` and `eta^ab`.
    pub fn add_kind(
        &mut self,
        name: &str,
        dim: usize,
        letters: &str,
        role: Role,
        coords: Option<Vec<usize>>,
    ) -> Result<KindId, TensorError> {
        if dim == 0 {
            return Err(declaration(format!(
                "index kind `{name}` must have dimension at least 1"
            )));
        }
        let letters: Vec<char> = letters.chars().collect();
        for &c in &letters {
            if !c.is_ascii_alphabetic() {
                return Err(declaration(format!(
                    "index letters must be ASCII letters, found `{c}` in kind `{name}`"
                )));
            }
            if let Some(k) = self.letter_kind[c as usize] {
                return Err(declaration(format!(
                    "letter `{c}` already belongs to the index kind `{}`",
                    self.kinds[k.0 as usize].name
                )));
            }
        }
        if let Some(cs) = &coords {
            if cs.len() != dim {
                return Err(declaration(format!(
                    "kind `{name}` has dimension {dim} but {} coordinates",
                    cs.len()
                )));
            }
        }
        let id = KindId(self.kinds.len() as u16);
        for &c in &letters {
            self.letter_kind[c as usize] = Some(id);
        }
        self.kinds.push(IndexKind {
            name: name.to_string(),
            dim,
            letters,
            role,
            coords,
        });
        let lo = Slot {
            kind: id,
            upper: false,
        };
        let up = Slot {
            kind: id,
            upper: true,
        };
        let sym = HeadSymmetry::symmetric(2, &[0, 1]);
        self.add_head("delta", vec![up, lo], HeadSymmetry::none(), HeadKind::Delta)?;
        self.add_head("delta", vec![lo, up], HeadSymmetry::none(), HeadKind::Delta)?;
        self.add_head("eta", vec![lo, lo], sym.clone(), HeadKind::Flat)?;
        self.add_head("eta", vec![up, up], sym, HeadKind::Flat)?;
        Ok(id)
    }

    /// Declares a head. Its symmetry may only exchange slots of the same kind and position.
    pub fn add_head(
        &mut self,
        name: &str,
        slots: Vec<Slot>,
        symmetry: HeadSymmetry,
        kind: HeadKind,
    ) -> Result<HeadId, TensorError> {
        // A name with indices is letters and digits (the parser splits `l_a` at `_`); a scalar
        // is any identifier (`r_s`).
        let scalar = slots.is_empty();
        let ok_name = name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || (scalar && c == '_'))
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || (scalar && c == '_'));
        if !ok_name || name == "d" {
            return Err(declaration(format!(
                "a tensor name is letters and digits, starts with a letter and is not `d`; found `{name}`"
            )));
        }
        if self.find(name, &slots).is_some() {
            return Err(declaration(format!(
                "`{name}` is already declared with these index positions"
            )));
        }
        check_symmetry(name, &slots, &symmetry)?;
        let group = Group::generate(slots.len(), &symmetry.generators);
        let id = HeadId(self.heads.len() as u32);
        self.heads.push(TensorHead {
            name: name.to_string(),
            slots,
            symmetry,
            kind,
            group,
            definition: None,
        });
        Ok(id)
    }

    /// Declares a field from a pattern such as `T^a_bc` (kinds from the letters).
    ///
    /// # Example
    /// ```
    /// use cas::tensor::{Context, HeadSymmetry};
    /// let mut ctx = Context::spacetime(4);
    /// let f = ctx.declare("F_ab", HeadSymmetry::antisymmetric(2, &[0, 1])).unwrap();
    /// assert_eq!(ctx.head(f).rank(), 2);
    /// ```
    pub fn declare(
        &mut self,
        pattern: &str,
        symmetry: HeadSymmetry,
    ) -> Result<HeadId, TensorError> {
        let (name, slots) = self.pattern(pattern)?;
        self.add_head(&name, slots, symmetry, HeadKind::Field)
    }

    /// Declares a scalar: a field of position, or a constant (parameter).
    pub fn scalar(&mut self, name: &str, constant: bool) -> Result<HeadId, TensorError> {
        let kind = if constant {
            HeadKind::Constant
        } else {
            HeadKind::Field
        };
        self.add_head(name, vec![], HeadSymmetry::none(), kind)
    }

    /// Declares an opaque function of the coordinates: a scalar field that expressions may also
    /// write as a call, `f(t, r)` (see [`HeadKind::Function`]).
    pub fn function(&mut self, name: &str) -> Result<HeadId, TensorError> {
        self.add_head(name, vec![], HeadSymmetry::none(), HeadKind::Function)
    }

    /// The name and slots of a pattern `T^a_bc`.
    pub fn pattern(&self, pattern: &str) -> Result<(String, Vec<Slot>), TensorError> {
        let end = pattern.find(['^', '_']).unwrap_or(pattern.len());
        let name = &pattern[..end];
        let mut slots = Vec::new();
        let mut upper = None;
        for c in pattern[end..].chars() {
            match c {
                '^' => upper = Some(true),
                '_' => upper = Some(false),
                c => {
                    let Some(kind) = self.kind_of(c) else {
                        return Err(declaration(format!(
                            "`{c}` in `{pattern}` is not an index letter of any declared kind"
                        )));
                    };
                    slots.push(Slot {
                        kind,
                        upper: upper.unwrap_or(false),
                    });
                }
            }
        }
        Ok((name.to_string(), slots))
    }

    /// Replaces a head's declared symmetry.
    pub fn set_symmetry(
        &mut self,
        head: HeadId,
        symmetry: HeadSymmetry,
    ) -> Result<(), TensorError> {
        let h = &self.heads[head.0 as usize];
        check_symmetry(&h.name, &h.slots, &symmetry)?;
        let group = Group::generate(h.slots.len(), &symmetry.generators);
        let h = &mut self.heads[head.0 as usize];
        h.symmetry = symmetry;
        h.group = group;
        Ok(())
    }

    /// Attaches a formula to a head (its free indices must match the head's slots in order).
    pub fn define(&mut self, head: HeadId, expr: TensorExpr) -> Result<(), TensorError> {
        let h = &self.heads[head.0 as usize];
        let got: Vec<Slot> = expr
            .free()
            .iter()
            .map(|i| Slot {
                kind: i.kind,
                upper: i.upper,
            })
            .collect();
        if got != h.slots {
            return Err(declaration(format!(
                "the formula for `{}` has free indices that do not match its slots",
                h.name
            )));
        }
        self.heads[head.0 as usize].definition = Some(expr);
        Ok(())
    }

    /// All index kinds.
    pub fn kinds(&self) -> &[IndexKind] {
        &self.kinds
    }

    /// One index kind.
    pub fn kind(&self, k: KindId) -> &IndexKind {
        &self.kinds[k.0 as usize]
    }

    /// The kind owning a letter.
    pub fn kind_of(&self, letter: char) -> Option<KindId> {
        self.letter_kind.get(letter as usize).copied().flatten()
    }

    /// All heads.
    pub fn heads(&self) -> &[TensorHead] {
        &self.heads
    }

    /// One head.
    pub fn head(&self, h: HeadId) -> &TensorHead {
        &self.heads[h.0 as usize]
    }

    /// The head with this name and exactly these slots.
    pub fn find(&self, name: &str, slots: &[Slot]) -> Option<HeadId> {
        self.heads
            .iter()
            .position(|h| h.name == name && h.slots == slots)
            .map(|i| HeadId(i as u32))
    }

    /// Heads with this name (any slots).
    pub fn named(&self, name: &str) -> Vec<HeadId> {
        (0..self.heads.len())
            .filter(|&i| self.heads[i].name == name)
            .map(|i| HeadId(i as u32))
            .collect()
    }

    /// The `δ^a_b` of a kind.
    pub fn delta(&self, kind: KindId) -> HeadId {
        let up = Slot { kind, upper: true };
        let lo = Slot { kind, upper: false };
        self.find("delta", &[up, lo])
            .expect("every kind declares its delta")
    }

    /// The head of a given [`HeadKind`] with these slots, if declared.
    pub fn find_kind(&self, kind: HeadKind, slots: &[Slot]) -> Option<HeadId> {
        self.heads
            .iter()
            .position(|h| h.kind == kind && h.slots == slots)
            .map(|i| HeadId(i as u32))
    }
}

fn check_symmetry(name: &str, slots: &[Slot], sym: &HeadSymmetry) -> Result<(), TensorError> {
    for g in &sym.generators {
        let mut seen = vec![false; slots.len()];
        let valid = g.perm.len() == slots.len()
            && g.perm
                .iter()
                .all(|&p| p < slots.len() && !std::mem::replace(&mut seen[p], true))
            && (g.sign == 1 || g.sign == -1);
        if !valid {
            return Err(declaration(format!(
                "a symmetry of `{name}` is not a signed permutation of its {} slots",
                slots.len()
            )));
        }
        if g.perm
            .iter()
            .enumerate()
            .any(|(k, &p)| slots[k] != slots[p])
        {
            return Err(declaration(format!(
                "a symmetry of `{name}` exchanges slots of different kinds or positions"
            )));
        }
    }
    Ok(())
}
