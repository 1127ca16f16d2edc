//! Prints the tables of `docs/superposition.md`: how far the superposed Kerr-Schild binaries
//! of `examples/binary/` are from vacuum, by the Ricci tensor's size against the Kretschmann
//! scalar along the line through the holes, derived and evaluated by the CAS.
//!
//!     cargo run --release -p cas --example superposition_ricci
#[path = "../tests/superposition/mod.rs"]
mod superposition;

use superposition::{markdown, rows, rows_kerr, Kern, MASS, SPIN};

fn main() {
    let binary = Kern::load("binary");
    println!(
        "Two Schwarzschild holes (examples/binary/binary.metric), M1 = M2 = {MASS}, \
         separation d:\n"
    );
    print!("{}", markdown(&rows(&binary)));
    let kerr = Kern::load("binary_kerr");
    println!(
        "\nTwo Kerr holes (examples/binary/binary_kerr.metric), M1 = M2 = {MASS}, \
         a1 = a2 = {SPIN} about +z, separation d:\n"
    );
    print!("{}", markdown(&rows_kerr(&kerr)));
}
