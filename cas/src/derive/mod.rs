//! Curvature from a metric, written as tensor formulas and expanded in the metric's chart.
//!
//! Each quantity is one formula ([`CHRISTOFFEL`], [`RIEMANN`], …) read by
//! [`crate::tensor::Formula::parse`]. Before anything is expanded, the formula's symmetries are
//! detected symbolically ([`crate::symmetry::detect_symbolic`], using the symmetries already
//! found for the heads it uses), and only the independent components are expanded
//! ([`crate::tensor::expand_at`]). The explicit components are then checked once more by
//! [`crate::symmetry::detect`], which may find identities the canonical form cannot prove (the
//! cyclic identity of the Weyl tensor, or vanishing components of a particular metric), and the
//! basis shrinks accordingly.
//!
//! Invariants: a [`Stored`] tensor's `values` are the components at `basis.independent`, in
//! that order, as nodes of the caller's arena; the detected monoterm symmetry of each stored
//! tensor is declared on its head, so later formulas inherit it. Expansion follows the
//! formulas as written (a Kerr-Schild metric with a null vector raises with its rank-one
//! inverse, [`CHRISTOFFEL_RANK_ONE`]).
//!
//! This is the only place curvature is derived: the kernels ([`kernels`]), `metricgen eval`
//! and the tests all read it from a [`Derivation`].

pub mod error;
pub mod inverse;
pub mod kernels;
pub mod layout;

pub use error::DeriveError;
pub use inverse::{Inverse, InverseMethod, RankOneInverse, RankTwoInverse};

use crate::expr::{Arena, NodeId};
use crate::model::Metric;
use crate::symmetry::{detect, detect_symbolic, symbolic_basis, Basis, DetectOptions, Symmetry};
use crate::tensor::{
    expand_at, Bindings, Components, Context, Formula, HeadId, HeadKind, HeadSymmetry, Slot,
};
use indexmap::IndexMap;

/// `Γ^a_bc = ½ g^ad (∂_b g_dc + ∂_c g_db − ∂_d g_bc)`.
pub const CHRISTOFFEL: &str = "Gamma^a_bc = 1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)";
/// `Γ^a_bc` for a Kerr-Schild metric with a null vector, `g^ab = F^ab − f u^a u^b`:
/// `F^ad Γ_dbc − u^a (f (u^d Γ_dbc))`, so that `u·Γ_bc` is formed once (as
/// [`Derivation::raise`] does).
pub const CHRISTOFFEL_RANK_ONE: &str = "Gamma^a_bc = KSFinv^ad C_dbc - KSu^a (KSf (KSu^d C_dbc))";
/// `Γ_abc = ½ (∂_b g_ac + ∂_c g_ab − ∂_a g_bc)`, the Christoffel symbols of the first kind.
pub const FIRST_KIND: &str = "C_abc = 1/2 (d_b g_ac + d_c g_ab - d_a g_bc)";
/// `Γ^a_bc = g^ad Γ_dbc`, the definition used to prove the symmetries of [`RIEMANN`].
pub const CHRISTOFFEL_FROM_FIRST: &str = "Gamma^a_bc = g^ad C_dbc";
/// `R_abcd = ½(∂_b∂_c g_ad + ∂_a∂_d g_bc − ∂_a∂_c g_bd − ∂_b∂_d g_ac) + Γ_ebc Γ^e_ad − Γ_ebd Γ^e_ac`,
/// the lowered form of `R^a_bcd = ∂_c Γ^a_db − ∂_d Γ^a_cb + Γ^a_ce Γ^e_db − Γ^a_de Γ^e_cb`.
pub const RIEMANN: &str =
    "R_abcd = 1/2 (d_b d_c g_ad + d_a d_d g_bc - d_a d_c g_bd - d_b d_d g_ac) + C_ebc Gamma^e_ad - C_ebd Gamma^e_ac";
/// `R^a_bcd = g^ae R_ebcd`.
pub const RIEMANN_UP: &str = "Rm^a_bcd = g^ae R_ebcd";
/// `R^ab_cd = g^ae g^bf R_efcd`, Riemann as a map on bivectors.
pub const RIEMANN_BIVECTOR: &str = "Rb^ab_cd = g^ae g^bf R_efcd";
/// `R_bd = R^a_bad = g^ac R_abcd`.
pub const RICCI: &str = "Ric_bd = g^ac R_abcd";
/// `R = g^bd R_bd`.
pub const RICCI_SCALAR: &str = "RicciScalar = g^bd Ric_bd";
/// `G_ab = R_ab − ½ g_ab R`, the Einstein tensor.
pub const EINSTEIN: &str = "Ein_ab = Ric_ab - 1/2 g_ab RicciScalar";
/// `K = R_abcd R^abcd = R^ab_cd R^cd_ab`.
pub const KRETSCHMANN: &str = "Kretschmann = Rb^ab_cd Rb^cd_ab";

/// The Weyl tensor in `n` dimensions:
/// `C_abcd = R_abcd − (g_ac R_bd − g_ad R_bc + g_bd R_ac − g_bc R_ad)/(n−2) + R (g_ac g_bd − g_ad g_bc)/((n−1)(n−2))`.
pub fn weyl_formula(n: usize) -> String {
    let (p, q) = (
        n.saturating_sub(2).max(1),
        (n.saturating_sub(1) * n.saturating_sub(2)).max(1),
    );
    format!(
        "W_abcd = R_abcd - 1/{p} (g_ac Ric_bd - g_ad Ric_bc + g_bd Ric_ac - g_bc Ric_ad) + 1/{q} RicciScalar (g_ac g_bd - g_ad g_bc)"
    )
}

/// A tensor stored by its independent components.
#[derive(Clone, Debug)]
pub struct Stored {
    /// The defining formula.
    pub formula: Formula,
    /// The symmetries found.
    pub symmetry: Symmetry,
    /// Independent components and how the others are rebuilt.
    pub basis: Basis,
    /// The independent components, in `basis.independent` order.
    pub values: Vec<NodeId>,
    /// Index positions per slot.
    pub upper: Vec<bool>,
}

impl Stored {
    /// Every component, rebuilt from the independent ones.
    pub fn components(&self, arena: &mut Arena) -> Components {
        let data = self.basis.rebuild_nodes(arena, &self.values);
        Components::new(self.basis.shape.clone(), self.upper.clone(), data)
    }

    /// Number of independent components.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether every component vanishes.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The value of a scalar (rank 0), zero if it vanishes.
    pub fn scalar(&self, arena: &mut Arena) -> NodeId {
        self.values.first().copied().unwrap_or_else(|| arena.int(0))
    }
}

/// The curvature of a metric, derived through tensor formulas.
#[derive(Clone, Debug)]
pub struct Derivation {
    /// Index kinds and heads (the metric's scalars, `g`, and every stored tensor).
    pub ctx: Context,
    /// The components of every head formulas are expanded with.
    pub bindings: Bindings,
    /// The inverse metric `g^ab`, how it was found, and its rank-one pieces.
    pub inverse: Inverse,
    /// `g^ab` as components.
    pub g_inv: Components,
    /// `dg[c][a][b] = ∂_c g_ab`.
    pub dg: Vec<Vec<Vec<NodeId>>>,
    /// Stored tensors by name (`Gamma`, `C`, `R`, …).
    pub stored: IndexMap<String, Stored>,
    /// Options of the explicit check after expansion.
    pub detect: DetectOptions,
}

impl Derivation {
    /// Derives the inverse metric, `∂g`, the Christoffel symbols and `R_abcd` of `metric`.
    ///
    /// # Example
    /// ```
    /// use cas::derive::Derivation;
    /// let src = "metric flat\ncoordinates t r\ng[t,t] = -1\ng[r,r] = 1\n";
    /// let cas::Lowered { mut arena, metric } = cas::load(src).unwrap();
    /// let d = Derivation::new(&mut arena, &metric).unwrap();
    /// assert!(d.riemann().is_empty());
    /// ```
    pub fn new(arena: &mut Arena, metric: &Metric) -> Result<Derivation, DeriveError> {
        let n = metric.coords.len();
        let inverse = inverse::inverse_metric(arena, metric);
        let mut dg = vec![vec![vec![arena.int(0); n]; n]; n];
        for c in 0..n {
            for a in 0..n {
                for b in a..n {
                    let d = arena.diff(metric.g[a][b], metric.coords[c]);
                    dg[c][a][b] = d;
                    dg[c][b][a] = d;
                }
            }
        }
        let mut ctx = Context::spacetime(n);
        let bindings = Bindings::from_metric(arena, &mut ctx, metric, &inverse.matrix)?;
        let g_inv = Components::matrix(&inverse.matrix, [true, true]);
        let mut d = Derivation {
            ctx,
            bindings,
            inverse,
            g_inv,
            dg,
            stored: IndexMap::new(),
            detect: DetectOptions {
                exact: false,
                ..DetectOptions::default()
            },
        };
        d.store(arena, FIRST_KIND, &[])?;
        match d.inverse.null_rank_one().cloned() {
            Some(ro) => {
                let k = crate::tensor::KindId(0);
                let up = Slot {
                    kind: k,
                    upper: true,
                };
                let sym = HeadSymmetry::symmetric(2, &[0, 1]);
                let finv = d
                    .ctx
                    .add_head("KSFinv", vec![up, up], sym, HeadKind::Constant)?;
                let u = d
                    .ctx
                    .add_head("KSu", vec![up], HeadSymmetry::none(), HeadKind::Field)?;
                let f = d
                    .ctx
                    .add_head("KSf", vec![], HeadSymmetry::none(), HeadKind::Field)?;
                d.bindings
                    .set(finv, Components::matrix(&ro.flat_inv, [true, true]));
                d.bindings
                    .set(u, Components::new(vec![n], vec![true], ro.up.clone()));
                d.bindings.set(f, Components::scalar(ro.factor));
                d.store(arena, CHRISTOFFEL_RANK_ONE, &[])?;
            }
            None => {
                d.store(arena, CHRISTOFFEL, &[])?;
            }
        }
        let gamma = d.head("Gamma")?;
        let def = Formula::parse(CHRISTOFFEL_FROM_FIRST, &d.ctx)?;
        d.ctx.define(gamma, def.rhs)?;
        d.store(arena, RIEMANN, &["Gamma"])?;
        Ok(d)
    }

    /// How `g^ab` was found.
    pub fn inverse_method(&self) -> InverseMethod {
        self.inverse.method
    }

    /// Raises an index: `T^a = g^ab T_b`. With a Kerr-Schild inverse `g^ab = F^ab − f u^a u^b`
    /// (null vector) this is `F^ab T_b − f u^a (u·T)`, so the scalar `u·T` is formed once
    /// instead of contracting a dense `g^ab` row by row.
    pub fn raise(&self, arena: &mut Arena, low: &[NodeId]) -> Vec<NodeId> {
        let n = low.len();
        match self.inverse.null_rank_one() {
            Some(ro) => {
                let dot: Vec<NodeId> = (0..n).map(|b| arena.mul(&[ro.up[b], low[b]])).collect();
                let dot = arena.add(&dot);
                let fd = arena.mul(&[ro.factor, dot]);
                (0..n)
                    .map(|a| {
                        let mut t: Vec<NodeId> = (0..n)
                            .map(|b| arena.mul(&[ro.flat_inv[a][b], low[b]]))
                            .collect();
                        let r = arena.mul(&[ro.up[a], fd]);
                        t.push(arena.neg(r));
                        arena.add(&t)
                    })
                    .collect()
            }
            None => {
                let g_inv = &self.inverse.matrix;
                (0..n)
                    .map(|a| {
                        let t: Vec<NodeId> =
                            (0..n).map(|b| arena.mul(&[g_inv[a][b], low[b]])).collect();
                        arena.add(&t)
                    })
                    .collect()
            }
        }
    }

    fn head(&self, name: &str) -> Result<HeadId, DeriveError> {
        self.ctx
            .named(name)
            .into_iter()
            .find(|&h| self.ctx.head(h).kind == HeadKind::Field)
            .ok_or_else(|| DeriveError::NotDerived {
                name: name.to_string(),
            })
    }

    /// `Γ^a_bc`.
    pub fn christoffel(&self) -> &Stored {
        &self.stored["Gamma"]
    }

    /// `R_abcd`.
    pub fn riemann(&self) -> &Stored {
        &self.stored["R"]
    }

    /// A stored tensor by name.
    pub fn get(&self, name: &str) -> Option<&Stored> {
        self.stored.get(name)
    }

    fn ensure(
        &mut self,
        arena: &mut Arena,
        name: &str,
        formula: &str,
    ) -> Result<&Stored, DeriveError> {
        if !self.stored.contains_key(name) {
            self.store(arena, formula, &[])?;
        }
        Ok(&self.stored[name])
    }

    /// `R^a_bcd` (the convention of `metricgen eval --quantity riemann`).
    pub fn riemann_up(&mut self, arena: &mut Arena) -> Result<&Stored, DeriveError> {
        self.ensure(arena, "Rm", RIEMANN_UP)
    }

    /// `R_bd`.
    pub fn ricci(&mut self, arena: &mut Arena) -> Result<&Stored, DeriveError> {
        self.ensure(arena, "Ric", RICCI)
    }

    /// The Ricci scalar.
    pub fn ricci_scalar(&mut self, arena: &mut Arena) -> Result<NodeId, DeriveError> {
        self.ricci(arena)?;
        let s = self.ensure(arena, "RicciScalar", RICCI_SCALAR)?.clone();
        Ok(s.scalar(arena))
    }

    /// The Einstein tensor `G_ab = R_ab − ½ g_ab R` (head `Ein`).
    pub fn einstein(&mut self, arena: &mut Arena) -> Result<&Stored, DeriveError> {
        self.ricci_scalar(arena)?;
        self.ensure(arena, "Ein", EINSTEIN)
    }

    /// The Kretschmann scalar `R_abcd R^abcd`.
    pub fn kretschmann(&mut self, arena: &mut Arena) -> Result<NodeId, DeriveError> {
        self.ensure(arena, "Rb", RIEMANN_BIVECTOR)?;
        let s = self.ensure(arena, "Kretschmann", KRETSCHMANN)?.clone();
        Ok(s.scalar(arena))
    }

    /// The Weyl tensor `C_abcd` (head `W`).
    pub fn weyl(&mut self, arena: &mut Arena) -> Result<&Stored, DeriveError> {
        self.ricci_scalar(arena)?;
        let n = self.ctx.kind(crate::tensor::KindId(0)).dim;
        let f = weyl_formula(n);
        self.ensure(arena, "W", &f)
    }

    /// All components of a quantity of `metricgen eval`: `metric` (`g_ab`), `inverse-metric`,
    /// `christoffel` (`Γ^a_bc`), `riemann` (`R^a_bcd`), `ricci` (`R_bd`), `kretschmann`
    /// (a scalar), or the name of any stored tensor. `None` for an unknown name.
    pub fn quantity(
        &mut self,
        arena: &mut Arena,
        name: &str,
    ) -> Result<Option<Components>, DeriveError> {
        let c = match name {
            "metric" => {
                let lo = crate::tensor::Slot {
                    kind: crate::tensor::KindId(0),
                    upper: false,
                };
                self.ctx
                    .find_kind(HeadKind::Metric, &[lo, lo])
                    .and_then(|h| self.bindings.get(h))
                    .cloned()
            }
            "inverse-metric" => Some(self.g_inv.clone()),
            "christoffel" => Some(self.christoffel().components(arena)),
            "riemann" => Some(self.riemann_up(arena)?.components(arena)),
            "ricci" => Some(self.ricci(arena)?.components(arena)),
            "kretschmann" => Some(Components::scalar(self.kretschmann(arena)?)),
            other => match self.stored.get(other) {
                Some(s) => {
                    let s = s.clone();
                    Some(s.components(arena))
                }
                None => None,
            },
        };
        Ok(c)
    }

    /// Derives and stores the tensor defined by `formula` (`NAME_indices = expression`, over
    /// `g`, `g^-1`, the metric's scalars and the tensors stored so far). Heads named in
    /// `inline` are replaced by their definitions when proving symmetries.
    pub fn store(
        &mut self,
        arena: &mut Arena,
        formula: &str,
        inline: &[&str],
    ) -> Result<&Stored, DeriveError> {
        let f = Formula::parse(formula, &self.ctx)?;
        let inline: Vec<HeadId> = inline
            .iter()
            .flat_map(|n| self.ctx.named(n))
            .filter(|&h| self.ctx.head(h).definition.is_some())
            .collect();
        let sym = detect_symbolic(&f.rhs, &self.ctx, &inline, true)?;
        let basis0 = symbolic_basis(&f.rhs, &self.ctx, &sym);
        let values0 = expand_at(
            arena,
            &self.ctx,
            &self.bindings,
            &f.rhs,
            &basis0.independent,
        )?;
        let upper: Vec<bool> = f.indices.iter().map(|i| i.upper).collect();
        let full0 = Components::new(
            basis0.shape.clone(),
            upper.clone(),
            basis0.rebuild_nodes(arena, &values0),
        );
        // The explicit check: identities the canonical form could not prove.
        let (symmetry, basis, values) = if f.rhs.rank() == 0 {
            (sym, basis0, values0)
        } else {
            let found = detect(arena, &full0, &self.detect);
            let basis1 = Basis::new(&full0.shape, &found);
            let subset: Option<Vec<NodeId>> = basis1
                .independent
                .iter()
                .map(|t| basis0.position(t).map(|p| values0[p]))
                .collect();
            match subset {
                Some(v) if basis1.len() <= basis0.len() => (found, basis1, v),
                _ => (sym, basis0, values0),
            }
        };
        let slots = f.rhs.slots();
        let name = f.name.clone();
        let head = match self.ctx.find(&name, &slots) {
            Some(h) => h,
            None => self
                .ctx
                .add_head(&name, slots, HeadSymmetry::none(), HeadKind::Field)?,
        };
        let decl = symmetry.to_head_symmetry();
        if self.ctx.set_symmetry(head, decl).is_err() {
            self.ctx.set_symmetry(head, HeadSymmetry::none())?;
        }
        let stored = Stored {
            formula: f,
            symmetry,
            basis,
            values,
            upper,
        };
        let full = stored.components(arena);
        self.bindings.set(head, full);
        self.stored.insert(name.clone(), stored);
        Ok(&self.stored[&name])
    }
}
