//! The spacetime of a scene's black holes: which generated kernel each hole gets, and how
//! several are added.
//!
//! Every hole is one Kerr-Schild term of a generated kernel, the cheapest that describes it
//! (a scene pays only for what its holes do):
//!
//! | the hole                                   | kernel                  |
//! |--------------------------------------------|-------------------------|
//! | at rest, spin 0                            | `schwarzschild_ks`      |
//! | at rest, spin along +z                     | `kerr`                  |
//! | at rest, spin along another axis           | `kerr_tilted`           |
//! | uniform velocity, spin 0 / spin            | `schwarzschild_moving` / `kerr_moving` |
//! | circular orbit, spin 0 / spin              | `schwarzschild_orbit` / `kerr_orbit`   |
//!
//! Holes at rest are moved to their position by [`Shifted`] (no time derivative is computed
//! for them); moving holes carry their worldline in the kernel's parameters. One hole is
//! rendered with its kernel alone (its own CAS-derived Hamiltonian right-hand side); several
//! are added by [`Superposition`], `g = η + Σ_i 2 H_i l_i l_i`, inverted as a rank-`N` update.
//!
//! Two holes at rest with spins along +z (or none) have a kernel of their own, the sum written
//! in one metric file ([`PairKernel`]: `kerr_pair`, or `schwarzschild_pair` when neither
//! spins), which the CAS inverts as a rank-two update in closed form: its right-hand side costs
//! about twice one hole's, where the sum of two separate kernels costs three to four times.

use crate::scene::BlackHole;
use crate::worldline::Motion;
use kernels::kerr::{Kerr, KerrParams};
use kernels::kerr_moving::{KerrMoving, KerrMovingParams};
use kernels::kerr_orbit::{KerrOrbit, KerrOrbitParams};
use kernels::kerr_pair::{KerrPair, KerrPairParams};
use kernels::kerr_tilted::{KerrTilted, KerrTiltedParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::schwarzschild_moving::{SchwarzschildMoving, SchwarzschildMovingParams};
use kernels::schwarzschild_orbit::{SchwarzschildOrbit, SchwarzschildOrbitParams};
use kernels::schwarzschild_pair::{SchwarzschildPair, SchwarzschildPairParams};
use kernels::shifted::Shifted;
use kernels::superposition::Superposition;
use kernels::KerrSchildTerm;

/// One hole's generated kernel, with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HoleKernel {
    /// At rest, no spin.
    Schwarzschild(Shifted<SchwarzschildKs>),
    /// At rest, spin along +z.
    Kerr(Shifted<Kerr>),
    /// At rest, spin along another axis.
    KerrTilted(KerrTilted),
    /// Uniform motion, no spin.
    SchwarzschildMoving(SchwarzschildMoving),
    /// Uniform motion with spin.
    KerrMoving(KerrMoving),
    /// Circular orbit, no spin.
    SchwarzschildOrbit(SchwarzschildOrbit),
    /// Circular orbit with spin.
    KerrOrbit(KerrOrbit),
}

impl HoleKernel {
    /// The kernel for `hole` (validated: positive mass, spin in `[0, 1)`, a nonzero spin axis,
    /// speeds below `c`).
    pub fn of(hole: &BlackHole) -> HoleKernel {
        let m = hole.mass;
        let a = hole.spin * m;
        let [nx, ny, nz] = hole.spin_direction();
        let spinless = hole.spin == 0.0;
        match hole.motion() {
            Motion::Rest { position } if spinless => HoleKernel::Schwarzschild(Shifted {
                inner: SchwarzschildKs {
                    params: SchwarzschildKsParams { M: m },
                },
                offset: position,
            }),
            Motion::Rest { position } if [nx, ny, nz] == [0.0, 0.0, 1.0] => {
                HoleKernel::Kerr(Shifted {
                    inner: Kerr {
                        params: KerrParams { M: m, a },
                    },
                    offset: position,
                })
            }
            Motion::Rest {
                position: [px, py, pz],
            } => HoleKernel::KerrTilted(KerrTilted {
                params: KerrTiltedParams {
                    M: m,
                    a,
                    nx,
                    ny,
                    nz,
                    px,
                    py,
                    pz,
                },
            }),
            Motion::Uniform {
                position: [px, py, pz],
                velocity: [vx, vy, vz],
            } => {
                if spinless {
                    HoleKernel::SchwarzschildMoving(SchwarzschildMoving {
                        params: SchwarzschildMovingParams {
                            M: m,
                            px,
                            py,
                            pz,
                            vx,
                            vy,
                            vz,
                        },
                    })
                } else {
                    HoleKernel::KerrMoving(KerrMoving {
                        params: KerrMovingParams {
                            M: m,
                            a,
                            nx,
                            ny,
                            nz,
                            px,
                            py,
                            pz,
                            vx,
                            vy,
                            vz,
                        },
                    })
                }
            }
            Motion::Orbit {
                center: [cx, cy, cz],
                radius: rho,
                omega,
                phase,
                e1: [ux, uy, uz],
                e2: [wx, wy, wz],
                ..
            } => {
                if spinless {
                    HoleKernel::SchwarzschildOrbit(SchwarzschildOrbit {
                        params: SchwarzschildOrbitParams {
                            M: m,
                            cx,
                            cy,
                            cz,
                            rho,
                            omega,
                            phase,
                            ux,
                            uy,
                            uz,
                            wx,
                            wy,
                            wz,
                        },
                    })
                } else {
                    HoleKernel::KerrOrbit(KerrOrbit {
                        params: KerrOrbitParams {
                            M: m,
                            a,
                            nx,
                            ny,
                            nz,
                            cx,
                            cy,
                            cz,
                            rho,
                            omega,
                            phase,
                            ux,
                            uy,
                            uz,
                            wx,
                            wy,
                            wz,
                        },
                    })
                }
            }
        }
    }

    /// The generated module's name (what the summary reports).
    pub fn name(&self) -> &'static str {
        match self {
            HoleKernel::Schwarzschild(_) => "schwarzschild_ks",
            HoleKernel::Kerr(_) => "kerr",
            HoleKernel::KerrTilted(_) => "kerr_tilted",
            HoleKernel::SchwarzschildMoving(_) => "schwarzschild_moving",
            HoleKernel::KerrMoving(_) => "kerr_moving",
            HoleKernel::SchwarzschildOrbit(_) => "schwarzschild_orbit",
            HoleKernel::KerrOrbit(_) => "kerr_orbit",
        }
    }

    /// The kernel as a term of a [`Superposition`].
    pub fn boxed(self) -> Box<dyn KerrSchildTerm> {
        match self {
            HoleKernel::Schwarzschild(k) => Box::new(k),
            HoleKernel::Kerr(k) => Box::new(k),
            HoleKernel::KerrTilted(k) => Box::new(k),
            HoleKernel::SchwarzschildMoving(k) => Box::new(k),
            HoleKernel::KerrMoving(k) => Box::new(k),
            HoleKernel::SchwarzschildOrbit(k) => Box::new(k),
            HoleKernel::KerrOrbit(k) => Box::new(k),
        }
    }
}

/// The sum of the holes' terms.
pub fn superposition(holes: &[BlackHole]) -> Superposition<'static> {
    Superposition::new(holes.iter().map(|h| HoleKernel::of(h).boxed()).collect())
}

/// The generated kernel of two holes at rest, spins along +z or none: the sum of their terms in
/// one metric file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PairKernel {
    /// Neither spins.
    Schwarzschild(SchwarzschildPair),
    /// At least one spins.
    Kerr(KerrPair),
}

impl PairKernel {
    /// The kernel for `a` and `b` when both are at rest with spins along +z (or none); `None`
    /// otherwise (the two are then added as separate terms).
    pub fn of(a: &BlackHole, b: &BlackHole) -> Option<PairKernel> {
        let rest = |h: &BlackHole| match h.motion() {
            Motion::Rest { position } if h.spin == 0.0 || h.spin_direction() == [0.0, 0.0, 1.0] => {
                Some(position)
            }
            _ => None,
        };
        let ([px1, py1, pz1], [px2, py2, pz2]) = (rest(a)?, rest(b)?);
        let (m1, m2) = (a.mass, b.mass);
        Some(if a.spin == 0.0 && b.spin == 0.0 {
            PairKernel::Schwarzschild(SchwarzschildPair {
                params: SchwarzschildPairParams {
                    M1: m1,
                    px1,
                    py1,
                    pz1,
                    M2: m2,
                    px2,
                    py2,
                    pz2,
                },
            })
        } else {
            PairKernel::Kerr(KerrPair {
                params: KerrPairParams {
                    M1: m1,
                    a1: a.spin * m1,
                    px1,
                    py1,
                    pz1,
                    M2: m2,
                    a2: b.spin * m2,
                    px2,
                    py2,
                    pz2,
                },
            })
        })
    }

    /// The generated module's name (what the summary reports).
    pub fn name(&self) -> &'static str {
        match self {
            PairKernel::Schwarzschild(_) => "schwarzschild_pair",
            PairKernel::Kerr(_) => "kerr_pair",
        }
    }
}
