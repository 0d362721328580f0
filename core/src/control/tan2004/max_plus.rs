//! A small max-plus (tropical) scalar, as used by Tan, Xi & Wang (2004) to write the
//! switching functions.
//!
//! `R_max = R ∪ {-inf}` with `a ⊕ b = max(a, b)` (identity `-inf`, [`MaxPlus::ZERO`]) and
//! `a ⊗ b = a + b` (identity `0`, [`MaxPlus::ONE`]). The paper additionally juxtaposes two
//! factors (`ms2(t-) sgn(...)`) and says that juxtaposition means the classical product;
//! [`MaxPlus::times`] is that product, kept apart from `⊗` so that the code says which one
//! it uses.

/// A value of the max-plus semiring. Plain `f64` underneath; `Copy`, no allocation.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct MaxPlus(pub f64);

impl MaxPlus {
    /// The ⊕-identity ("zero" of the semiring): `-inf`.
    pub const ZERO: MaxPlus = MaxPlus(f64::NEG_INFINITY);
    /// The ⊗-identity ("one" of the semiring): `0`.
    pub const ONE: MaxPlus = MaxPlus(0.0);

    /// `self ⊕ other = max(self, other)`.
    #[inline]
    pub fn oplus(self, other: MaxPlus) -> MaxPlus {
        MaxPlus(self.0.max(other.0))
    }

    /// `self ⊗ other = self + other`.
    #[inline]
    pub fn otimes(self, other: MaxPlus) -> MaxPlus {
        MaxPlus(self.0 + other.0)
    }

    /// Classical product (the paper's juxtaposition `ab`).
    #[inline]
    pub fn times(self, other: MaxPlus) -> MaxPlus {
        MaxPlus(self.0 * other.0)
    }

    /// ⊕-sum of a sequence (`ZERO` when empty).
    #[inline]
    pub fn oplus_all<I: IntoIterator<Item = MaxPlus>>(items: I) -> MaxPlus {
        items.into_iter().fold(MaxPlus::ZERO, MaxPlus::oplus)
    }

    /// The signum the paper applies to threshold margins: `+1`, `-1`, or `0` exactly at
    /// the threshold (so that `sgn(x) ⊕ 0` is the indicator of `x > 0`).
    #[inline]
    pub fn sgn(x: f64) -> MaxPlus {
        if x > 0.0 {
            MaxPlus(1.0)
        } else if x < 0.0 {
            MaxPlus(-1.0)
        } else {
            MaxPlus(0.0)
        }
    }

    /// The underlying real value.
    #[inline]
    pub fn value(self) -> f64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::MaxPlus;

    #[test]
    fn semiring_identities_hold() {
        let a = MaxPlus(2.5);
        assert_eq!(a.oplus(MaxPlus::ZERO), a);
        assert_eq!(a.otimes(MaxPlus::ONE), a);
        assert_eq!(a.otimes(MaxPlus::ZERO), MaxPlus::ZERO);
        assert_eq!(MaxPlus(1.0).oplus(MaxPlus(-3.0)), MaxPlus(1.0));
        assert_eq!(MaxPlus(1.0).otimes(MaxPlus(-3.0)), MaxPlus(-2.0));
        assert_eq!(MaxPlus(-1.0).times(MaxPlus(1.0)), MaxPlus(-1.0));
    }

    #[test]
    fn otimes_distributes_over_oplus() {
        let (a, b, c) = (MaxPlus(0.3), MaxPlus(-1.2), MaxPlus(4.0));
        assert_eq!(a.otimes(b.oplus(c)), a.otimes(b).oplus(a.otimes(c)));
    }

    #[test]
    fn oplus_all_of_nothing_is_zero() {
        assert_eq!(MaxPlus::oplus_all([]), MaxPlus::ZERO);
        assert_eq!(
            MaxPlus::oplus_all([MaxPlus(-1.0), MaxPlus(0.0), MaxPlus(1.0)]),
            MaxPlus(1.0)
        );
    }

    #[test]
    fn sgn_is_zero_exactly_at_threshold() {
        assert_eq!(MaxPlus::sgn(0.0), MaxPlus(0.0));
        assert_eq!(MaxPlus::sgn(1e-300), MaxPlus(1.0));
        assert_eq!(MaxPlus::sgn(-2.0), MaxPlus(-1.0));
    }
}
