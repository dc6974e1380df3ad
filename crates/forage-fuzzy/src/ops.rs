//! Numeric primitives with fuzzylite's semantics: tolerant comparisons,
//! NaN-skipping min/max, norms and hedges.

/// fuzzylite's default machine epsilon for comparisons (`fuzzylite::macheps`).
pub const MACHEPS: f64 = 1e-6;

/// `a == b` within [`MACHEPS`]; two NaNs are equal (as in fuzzylite's `Op::isEq`).
#[inline]
pub fn is_eq(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() < MACHEPS || (a.is_nan() && b.is_nan())
}

/// `a < b` and not [`is_eq`].
#[inline]
pub fn is_lt(a: f64, b: f64) -> bool {
    !is_eq(a, b) && a < b
}

/// `a <= b` or [`is_eq`].
#[inline]
pub fn is_le(a: f64, b: f64) -> bool {
    is_eq(a, b) || a < b
}

/// `a > b` and not [`is_eq`].
#[inline]
pub fn is_gt(a: f64, b: f64) -> bool {
    !is_eq(a, b) && a > b
}

/// `a >= b` or [`is_eq`].
#[inline]
pub fn is_ge(a: f64, b: f64) -> bool {
    is_eq(a, b) || a > b
}

/// Minimum that ignores a NaN operand (fuzzylite's `Op::min`).
#[inline]
pub fn min(a: f64, b: f64) -> f64 {
    if a.is_nan() {
        b
    } else if b.is_nan() || a < b {
        a
    } else {
        b
    }
}

/// Maximum that ignores a NaN operand (fuzzylite's `Op::max`).
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    if a.is_nan() {
        b
    } else if b.is_nan() || a > b {
        a
    } else {
        b
    }
}

/// `x` bounded to `[lo, hi]` with tolerant comparisons; NaN stays NaN (fuzzylite's `Op::bound`).
#[inline]
pub fn bound(x: f64, lo: f64, hi: f64) -> f64 {
    if is_gt(x, hi) {
        hi
    } else if is_lt(x, lo) {
        lo
    } else {
        x
    }
}

/// A conjunction (T-norm) operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TNorm {
    /// min(a, b), NaN-skipping.
    Minimum,
    /// a · b.
    AlgebraicProduct,
    /// max(0, a + b − 1).
    BoundedDifference,
    /// min(a, b) if max(a, b) = 1, else 0.
    DrasticProduct,
    /// a·b / (2 − (a + b − a·b)).
    EinsteinProduct,
    /// min(a, b) if a + b > 1, else 0.
    NilpotentMinimum,
}

impl TNorm {
    /// All supported T-norms, for parsing.
    pub const ALL: [TNorm; 6] = [
        TNorm::Minimum,
        TNorm::AlgebraicProduct,
        TNorm::BoundedDifference,
        TNorm::DrasticProduct,
        TNorm::EinsteinProduct,
        TNorm::NilpotentMinimum,
    ];

    /// The FLL class name.
    pub fn name(self) -> &'static str {
        match self {
            TNorm::Minimum => "Minimum",
            TNorm::AlgebraicProduct => "AlgebraicProduct",
            TNorm::BoundedDifference => "BoundedDifference",
            TNorm::DrasticProduct => "DrasticProduct",
            TNorm::EinsteinProduct => "EinsteinProduct",
            TNorm::NilpotentMinimum => "NilpotentMinimum",
        }
    }

    /// Look a T-norm up by its FLL class name.
    pub fn from_name(s: &str) -> Option<TNorm> {
        TNorm::ALL.iter().copied().find(|t| t.name() == s)
    }

    /// Combine two degrees.
    #[inline]
    pub fn compute(self, a: f64, b: f64) -> f64 {
        match self {
            TNorm::Minimum => min(a, b),
            TNorm::AlgebraicProduct => a * b,
            TNorm::BoundedDifference => max(0.0, a + b - 1.0),
            TNorm::DrasticProduct => {
                if is_eq(max(a, b), 1.0) {
                    min(a, b)
                } else {
                    0.0
                }
            }
            TNorm::EinsteinProduct => (a * b) / (2.0 - (a + b - a * b)),
            TNorm::NilpotentMinimum => {
                if is_gt(a + b, 1.0) {
                    min(a, b)
                } else {
                    0.0
                }
            }
        }
    }
}

/// A disjunction (S-norm) operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SNorm {
    /// max(a, b), NaN-skipping.
    Maximum,
    /// a + b − a·b (probabilistic sum).
    AlgebraicSum,
    /// min(1, a + b).
    BoundedSum,
    /// max(a, b) if min(a, b) = 0, else 1.
    DrasticSum,
    /// (a + b) / (1 + a·b).
    EinsteinSum,
    /// max(a, b) if a + b < 1, else 1.
    NilpotentMaximum,
    /// a + b.
    UnboundedSum,
}

impl SNorm {
    /// All supported S-norms, for parsing.
    pub const ALL: [SNorm; 7] = [
        SNorm::Maximum,
        SNorm::AlgebraicSum,
        SNorm::BoundedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
        SNorm::NilpotentMaximum,
        SNorm::UnboundedSum,
    ];

    /// The FLL class name.
    pub fn name(self) -> &'static str {
        match self {
            SNorm::Maximum => "Maximum",
            SNorm::AlgebraicSum => "AlgebraicSum",
            SNorm::BoundedSum => "BoundedSum",
            SNorm::DrasticSum => "DrasticSum",
            SNorm::EinsteinSum => "EinsteinSum",
            SNorm::NilpotentMaximum => "NilpotentMaximum",
            SNorm::UnboundedSum => "UnboundedSum",
        }
    }

    /// Look an S-norm up by its FLL class name.
    pub fn from_name(s: &str) -> Option<SNorm> {
        SNorm::ALL.iter().copied().find(|t| t.name() == s)
    }

    /// Combine two degrees.
    #[inline]
    pub fn compute(self, a: f64, b: f64) -> f64 {
        match self {
            SNorm::Maximum => max(a, b),
            SNorm::AlgebraicSum => a + b - (a * b),
            SNorm::BoundedSum => min(1.0, a + b),
            SNorm::DrasticSum => {
                if is_eq(min(a, b), 0.0) {
                    max(a, b)
                } else {
                    1.0
                }
            }
            SNorm::EinsteinSum => (a + b) / (1.0 + a * b),
            SNorm::NilpotentMaximum => {
                if is_lt(a + b, 1.0) {
                    max(a, b)
                } else {
                    1.0
                }
            }
            SNorm::UnboundedSum => a + b,
        }
    }
}

/// A linguistic hedge, written between `is` and the term (`x is very not near`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hedge {
    /// 1 − x.
    Not,
    /// x².
    Very,
    /// √x.
    Somewhat,
    /// 2x² if x ≤ 0.5, else 1 − 2(1 − x)².
    Extremely,
    /// √(x/2) if x ≤ 0.5, else 1 − √((1 − x)/2).
    Seldom,
}

impl Hedge {
    /// All supported hedges, for parsing.
    pub const ALL: [Hedge; 5] = [
        Hedge::Not,
        Hedge::Very,
        Hedge::Somewhat,
        Hedge::Extremely,
        Hedge::Seldom,
    ];

    /// The FLL keyword.
    pub fn name(self) -> &'static str {
        match self {
            Hedge::Not => "not",
            Hedge::Very => "very",
            Hedge::Somewhat => "somewhat",
            Hedge::Extremely => "extremely",
            Hedge::Seldom => "seldom",
        }
    }

    /// Look a hedge up by its keyword.
    pub fn from_name(s: &str) -> Option<Hedge> {
        Hedge::ALL.iter().copied().find(|h| h.name() == s)
    }

    /// Apply the hedge to a degree.
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Hedge::Not => 1.0 - x,
            Hedge::Very => x * x,
            Hedge::Somewhat => x.sqrt(),
            Hedge::Extremely => {
                if is_le(x, 0.5) {
                    2.0 * x * x
                } else {
                    let y = 1.0 - x;
                    1.0 - 2.0 * y * y
                }
            }
            Hedge::Seldom => {
                if is_le(x, 0.5) {
                    (0.5 * x).sqrt()
                } else {
                    1.0 - (0.5 * (1.0 - x)).sqrt()
                }
            }
        }
    }
}

/// Apply hedges as written (`very not near` = very(not(near))): innermost, i.e. last, first.
#[inline]
pub fn apply_hedges(hedges: &[Hedge], mut x: f64) -> f64 {
    for h in hedges.iter().rev() {
        x = h.apply(x);
    }
    x
}

#[cfg(test)]
mod tests;
