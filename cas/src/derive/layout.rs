//! The storage layout of a tensor with Riemann's symmetries, used when symmetry detection
//! finds a basis whose components are not each plus or minus one stored value.

/// Index pairs `(a, b)` with `a < b`, in lexicographic order.
pub fn pairs(n: usize) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            v.push((a, b));
        }
    }
    v
}

/// The independent components of a tensor with Riemann's symmetries in `n` dimensions:
/// `(a<b, c<d, (ab) <= (cd))` less, for every `a<b<c<d`, the component `R_adbc` fixed by the
/// cyclic identity `R_abcd + R_acdb + R_adbc = 0`.
pub fn riemann_independent(n: usize, cyclic: bool) -> Vec<[usize; 4]> {
    let ps = pairs(n);
    let mut out = Vec::new();
    for (i, &(a, b)) in ps.iter().enumerate() {
        for &(c, d) in &ps[i..] {
            if cyclic && is_cyclic_dependent([a, b, c, d]) {
                continue;
            }
            out.push([a, b, c, d]);
        }
    }
    out
}

/// Whether a stored key `[a,b,c,d]` (a<b, c<d, (ab)<=(cd)) is the pairing `(wz, xy)` of four
/// distinct indices `w<x<y<z`; the other two pairings `(wx, yz)` and `(wy, xz)` are kept and
/// the cyclic identity `R_wxyz + R_wyzx + R_wzxy = 0` rebuilds this one.
fn is_cyclic_dependent(ix: [usize; 4]) -> bool {
    let [a, b, c, d] = ix;
    a < c && c < d && d < b
}

/// Expresses any `R_abcd` through the independent ones: `(sign, index of stored component)`
/// terms, or an empty list for a component that vanishes by antisymmetry.
pub fn riemann_lookup(stored: &[[usize; 4]], ix: [usize; 4]) -> Vec<(i64, usize)> {
    let [a, b, c, d] = ix;
    if a == b || c == d {
        return vec![];
    }
    let mut sign = 1;
    let (a, b) = if a < b {
        (a, b)
    } else {
        sign = -sign;
        (b, a)
    };
    let (c, d) = if c < d {
        (c, d)
    } else {
        sign = -sign;
        (d, c)
    };
    let (p, q) = if (a, b) <= (c, d) {
        ((a, b), (c, d))
    } else {
        ((c, d), (a, b))
    };
    let key = [p.0, p.1, q.0, q.1];
    if let Some(i) = stored.iter().position(|s| *s == key) {
        return vec![(sign, i)];
    }
    // Dependent member R_{wz,xy} = -R_{wx,yz}... from R_wxyz + R_wyzx + R_wzxy = 0:
    // R_{wz,xy} = -R_{wx,yz} - R_{wy,zx} = -R_{wx,yz} + R_{wy,xz}.
    let [w, z, x, y] = key;
    let first = riemann_lookup(stored, [w, x, y, z]);
    let second = riemann_lookup(stored, [w, y, x, z]);
    let mut out: Vec<(i64, usize)> = first.into_iter().map(|(s, i)| (-s * sign, i)).collect();
    out.extend(second.into_iter().map(|(s, i)| (s * sign, i)));
    out
}
