//! Exact rational numbers that never overflow: small values live in machine words, larger
//! ones are promoted to arbitrary precision automatically (checked arithmetic decides).

use num_bigint::BigInt;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive};
use std::fmt;
use std::hash::{Hash, Hasher};
use std::ops::{AddAssign, Mul, MulAssign, Neg, Sub};

/// An exact rational number in lowest terms with a positive denominator.
#[derive(Clone, Debug)]
pub enum Q {
    /// Numerator and denominator fit in `i64` (denominator > 0, gcd 1).
    Small(i64, i64),
    /// Arbitrary precision; never holds a value that fits `Small`.
    Big(Box<BigRational>),
}

impl PartialEq for Q {
    fn eq(&self, other: &Q) -> bool {
        match (self, other) {
            (Q::Small(a, b), Q::Small(c, d)) => a == c && b == d,
            (Q::Big(a), Q::Big(b)) => a == b,
            _ => false,
        }
    }
}
impl Eq for Q {}

impl Hash for Q {
    fn hash<H: Hasher>(&self, state: &mut H) {
        match self {
            Q::Small(a, b) => {
                a.hash(state);
                b.hash(state);
            }
            Q::Big(r) => r.hash(state),
        }
    }
}

impl From<i64> for Q {
    fn from(n: i64) -> Q {
        Q::Small(n, 1)
    }
}

impl Q {
    /// `n / d` reduced; panics if `d == 0` (callers check user input first).
    pub fn new(n: i64, d: i64) -> Q {
        assert!(d != 0, "rational with zero denominator");
        let (n, d) = if d < 0 {
            (-(n as i128), -(d as i128))
        } else {
            (n as i128, d as i128)
        };
        small(n, d)
            .unwrap_or_else(|| Q::from_big(BigRational::new(BigInt::from(n), BigInt::from(d))))
    }

    /// Zero.
    pub fn zero() -> Q {
        Q::Small(0, 1)
    }

    /// One.
    pub fn one() -> Q {
        Q::Small(1, 1)
    }

    /// From an arbitrary-precision rational, demoted to `Small` when it fits.
    pub fn from_big(r: BigRational) -> Q {
        match (r.numer().to_i64(), r.denom().to_i64()) {
            (Some(n), Some(d)) => Q::Small(n, d),
            _ => Q::Big(Box::new(r)),
        }
    }

    /// As an arbitrary-precision rational.
    pub fn to_big(&self) -> BigRational {
        match self {
            Q::Small(n, d) => BigRational::new_raw(BigInt::from(*n), BigInt::from(*d)),
            Q::Big(r) => (**r).clone(),
        }
    }

    /// Parses a decimal literal such as `12`, `0.25` or `1.5e-3` exactly.
    pub fn parse_decimal(s: &str) -> Option<Q> {
        let (mant, exp) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
            None => (s, 0),
        };
        let (int, frac) = match mant.find('.') {
            Some(i) => (&mant[..i], &mant[i + 1..]),
            None => (mant, ""),
        };
        if int.is_empty() && frac.is_empty() {
            return None;
        }
        if !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit()) {
            return None;
        }
        let digits = format!("{int}{frac}");
        let n: BigInt = digits.parse().ok()?;
        let e = exp.checked_sub(i32::try_from(frac.len()).ok()?)?;
        if e.unsigned_abs() > 4096 {
            return None;
        }
        let ten = BigInt::from(10);
        let r = if e >= 0 {
            BigRational::from_integer(n * num_traits::pow(ten, e as usize))
        } else {
            BigRational::new(n, num_traits::pow(ten, (-e) as usize))
        };
        Some(Q::from_big(r))
    }

    /// Whether the value is 0.
    pub fn is_zero(&self) -> bool {
        matches!(self, Q::Small(0, _))
    }

    /// Whether the value is 1.
    pub fn is_one(&self) -> bool {
        matches!(self, Q::Small(1, 1))
    }

    /// Whether the value is below 0.
    pub fn is_negative(&self) -> bool {
        match self {
            Q::Small(n, _) => *n < 0,
            Q::Big(r) => r.is_negative(),
        }
    }

    /// Whether the value is an integer.
    pub fn is_integer(&self) -> bool {
        match self {
            Q::Small(_, d) => *d == 1,
            Q::Big(r) => r.is_integer(),
        }
    }

    /// The value as an `i32` if it is an integer that fits.
    pub fn to_i32(&self) -> Option<i32> {
        match self {
            Q::Small(n, 1) => i32::try_from(*n).ok(),
            _ => None,
        }
    }

    /// Numerator and denominator as `i64` when they fit.
    pub fn to_i64_pair(&self) -> Option<(i64, i64)> {
        match self {
            Q::Small(n, d) => Some((*n, *d)),
            Q::Big(_) => None,
        }
    }

    /// Whether the numerator is odd.
    pub fn numer_is_odd(&self) -> bool {
        match self {
            Q::Small(n, _) => n % 2 != 0,
            Q::Big(r) => r.numer().is_odd(),
        }
    }

    /// Absolute value.
    pub fn abs(&self) -> Q {
        if self.is_negative() {
            -self.clone()
        } else {
            self.clone()
        }
    }

    /// Rounded toward zero.
    pub fn trunc(&self) -> Q {
        Q::from_big(self.to_big().trunc())
    }

    /// The nearest `f64`.
    pub fn to_f64(&self) -> f64 {
        match self {
            Q::Small(n, d) => {
                if n.unsigned_abs() < (1 << 53) && d.unsigned_abs() < (1 << 53) {
                    *n as f64 / *d as f64
                } else {
                    self.to_big().to_f64().unwrap_or(f64::NAN)
                }
            }
            Q::Big(r) => r.to_f64().unwrap_or(f64::NAN),
        }
    }

    /// Integer power (`0^-n` is not allowed; callers keep it symbolic).
    pub fn pow(&self, e: i32) -> Q {
        assert!(
            !(self.is_zero() && e < 0),
            "rational zero raised to a negative power"
        );
        if let Q::Small(n, d) = self {
            if let (Some(a), Some(b)) = (
                checked_powi(*n, e.unsigned_abs()),
                checked_powi(*d, e.unsigned_abs()),
            ) {
                return if e >= 0 {
                    Q::Small(a, b)
                } else if a < 0 {
                    Q::Small(-b, -a)
                } else {
                    Q::Small(b, a)
                };
            }
        }
        Q::from_big(num_traits::Pow::pow(self.to_big(), e))
    }

    /// `self^e` for a rational `e` when the result is rational (`4^(1/2) = 2`).
    pub fn exact_pow(&self, e: &Q) -> Option<Q> {
        let (p, q) = e.to_i64_pair()?;
        let (n, d) = self.to_i64_pair()?;
        if n == 0 && p < 0 {
            return None;
        }
        if n < 0 && q % 2 == 0 {
            return None;
        }
        let root = |v: i64| -> Option<i64> {
            let neg = v < 0;
            let a = v.unsigned_abs() as f64;
            let guess = a.powf(1.0 / q as f64).round() as i64;
            for c in [guess - 1, guess, guess + 1] {
                if c >= 0 && checked_powi(c, q as u32) == Some(v.abs()) {
                    return Some(if neg { -c } else { c });
                }
            }
            None
        };
        if q > 64 || p.unsigned_abs() > 64 {
            return None;
        }
        let base = Q::Small(root(n)?, root(d)?);
        Some(base.pow(i32::try_from(p).ok()?))
    }
}

fn checked_powi(mut b: i64, mut e: u32) -> Option<i64> {
    let mut acc: i64 = 1;
    while e > 0 {
        if e & 1 == 1 {
            acc = acc.checked_mul(b)?;
        }
        e >>= 1;
        if e > 0 {
            b = b.checked_mul(b)?;
        }
    }
    Some(acc)
}

fn gcd(a: i64, b: i64) -> i64 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a as i64
}

fn small(n: i128, d: i128) -> Option<Q> {
    debug_assert!(d > 0);
    let g = {
        let (mut a, mut b) = (n.unsigned_abs(), d.unsigned_abs());
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a as i128
    };
    let (n, d) = if g > 1 { (n / g, d / g) } else { (n, d) };
    Some(Q::Small(i64::try_from(n).ok()?, i64::try_from(d).ok()?))
}

impl AddAssign<&Q> for Q {
    fn add_assign(&mut self, o: &Q) {
        if let (Q::Small(a, b), Q::Small(c, d)) = (&*self, o) {
            if *b == 1 && *d == 1 {
                if let Some(s) = a.checked_add(*c) {
                    *self = Q::Small(s, 1);
                    return;
                }
            }
            let (a, b, c, d) = (*a as i128, *b as i128, *c as i128, *d as i128);
            if let Some(q) = small(a * d + c * b, b * d) {
                *self = q;
                return;
            }
        }
        *self = Q::from_big(self.to_big() + o.to_big());
    }
}

impl MulAssign<&Q> for Q {
    fn mul_assign(&mut self, o: &Q) {
        *self = &*self * o;
    }
}

impl Mul<&Q> for &Q {
    type Output = Q;
    fn mul(self, o: &Q) -> Q {
        if let (Q::Small(a, b), Q::Small(c, d)) = (self, o) {
            if *b == 1 && *d == 1 {
                if let Some(p) = a.checked_mul(*c) {
                    return Q::Small(p, 1);
                }
            }
            let (g1, g2) = (gcd(*a, *d).max(1), gcd(*c, *b).max(1));
            let (a, d) = ((a / g1) as i128, (d / g1) as i128);
            let (c, b) = ((c / g2) as i128, (b / g2) as i128);
            if let Some(q) = small(a * c, b * d) {
                return q;
            }
        }
        Q::from_big(self.to_big() * o.to_big())
    }
}

impl Sub<&Q> for &Q {
    type Output = Q;
    fn sub(self, o: &Q) -> Q {
        let mut r = -o.clone();
        r += self;
        r
    }
}

impl Neg for Q {
    type Output = Q;
    fn neg(self) -> Q {
        match self {
            Q::Small(n, d) if n != i64::MIN => Q::Small(-n, d),
            other => Q::from_big(-other.to_big()),
        }
    }
}

impl PartialOrd for Q {
    fn partial_cmp(&self, o: &Q) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Q {
    fn cmp(&self, o: &Q) -> std::cmp::Ordering {
        if let (Q::Small(a, b), Q::Small(c, d)) = (self, o) {
            return (*a as i128 * *d as i128).cmp(&(*c as i128 * *b as i128));
        }
        self.to_big().cmp(&o.to_big())
    }
}

impl fmt::Display for Q {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Q::Small(n, 1) => write!(f, "{n}"),
            Q::Small(n, d) => write!(f, "{n}/{d}"),
            Q::Big(r) => write!(f, "{r}"),
        }
    }
}

impl One for Q {
    fn one() -> Q {
        Q::one()
    }
}
impl Mul for Q {
    type Output = Q;
    fn mul(self, o: Q) -> Q {
        &self * &o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn promotes_instead_of_overflowing() {
        let big = Q::from(i64::MAX);
        let mut s = big.clone();
        s += &big;
        assert!(matches!(s, Q::Big(_)));
        let p = &big * &big;
        assert_eq!(p.to_big(), big.to_big() * big.to_big());
        let mut back = p.clone();
        back += &(-p);
        assert!(back.is_zero());
    }

    #[test]
    fn decimals_are_exact() {
        assert_eq!(Q::parse_decimal("0.25"), Some(Q::new(1, 4)));
        assert_eq!(Q::parse_decimal("1.5e-3"), Some(Q::new(3, 2000)));
        assert_eq!(Q::parse_decimal("12"), Some(Q::from(12)));
        assert_eq!(Q::parse_decimal("."), None);
    }

    #[test]
    fn exact_roots() {
        assert_eq!(Q::from(4).exact_pow(&Q::new(1, 2)), Some(Q::from(2)));
        assert_eq!(Q::new(8, 27).exact_pow(&Q::new(-2, 3)), Some(Q::new(9, 4)));
        assert_eq!(Q::from(2).exact_pow(&Q::new(1, 2)), None);
        assert_eq!(Q::from(-8).exact_pow(&Q::new(1, 3)), Some(Q::from(-2)));
    }
}
