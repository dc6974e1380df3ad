//! Linguistic terms: membership functions of input variables and the Constant /
//! Linear consequents of Takagi–Sugeno output variables.
use crate::ops::{is_eq, is_ge, is_gt, is_le, is_lt};

/// The kind of a term, as its FLL class name says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TermKind {
    /// `Triangle a b c [h]`.
    Triangle,
    /// `Trapezoid a b c d [h]`.
    Trapezoid,
    /// `Rectangle start end [h]`.
    Rectangle,
    /// `Ramp start end [h]` (decreasing when start > end).
    Ramp,
    /// `Gaussian mean sd [h]`.
    Gaussian,
    /// `GaussianProduct meanA sdA meanB sdB [h]`.
    GaussianProduct,
    /// `Bell center width slope [h]`.
    Bell,
    /// `Sigmoid inflection slope [h]`.
    Sigmoid,
    /// `PiShape a b c d [h]`.
    PiShape,
    /// `SShape start end [h]`.
    SShape,
    /// `ZShape start end [h]`.
    ZShape,
    /// `Constant value`.
    Constant,
    /// `Linear c1 … cn c0`: one coefficient per input variable (declaration order) and a constant.
    Linear,
}

impl TermKind {
    /// All supported kinds, for parsing.
    pub const ALL: [TermKind; 13] = [
        TermKind::Triangle,
        TermKind::Trapezoid,
        TermKind::Rectangle,
        TermKind::Ramp,
        TermKind::Gaussian,
        TermKind::GaussianProduct,
        TermKind::Bell,
        TermKind::Sigmoid,
        TermKind::PiShape,
        TermKind::SShape,
        TermKind::ZShape,
        TermKind::Constant,
        TermKind::Linear,
    ];

    /// The FLL class name.
    pub fn name(self) -> &'static str {
        match self {
            TermKind::Triangle => "Triangle",
            TermKind::Trapezoid => "Trapezoid",
            TermKind::Rectangle => "Rectangle",
            TermKind::Ramp => "Ramp",
            TermKind::Gaussian => "Gaussian",
            TermKind::GaussianProduct => "GaussianProduct",
            TermKind::Bell => "Bell",
            TermKind::Sigmoid => "Sigmoid",
            TermKind::PiShape => "PiShape",
            TermKind::SShape => "SShape",
            TermKind::ZShape => "ZShape",
            TermKind::Constant => "Constant",
            TermKind::Linear => "Linear",
        }
    }

    /// Look a kind up by its FLL class name.
    pub fn from_name(s: &str) -> Option<TermKind> {
        TermKind::ALL.iter().copied().find(|k| k.name() == s)
    }

    /// Number of shape parameters (without the optional height); `None` for Linear (any).
    pub fn n_params(self) -> Option<usize> {
        Some(match self {
            TermKind::Rectangle
            | TermKind::Ramp
            | TermKind::Gaussian
            | TermKind::Sigmoid
            | TermKind::SShape
            | TermKind::ZShape => 2,
            TermKind::Triangle | TermKind::Bell => 3,
            TermKind::Trapezoid | TermKind::GaussianProduct | TermKind::PiShape => 4,
            TermKind::Constant => 1,
            TermKind::Linear => return None,
        })
    }

    /// Whether a trailing height parameter is allowed (membership functions only).
    pub fn has_height(self) -> bool {
        !matches!(self, TermKind::Constant | TermKind::Linear)
    }
}

/// A named term: kind, parameters and height (1 unless given).
#[derive(Clone, Debug)]
pub struct Term {
    pub(crate) name: String,
    pub(crate) kind: TermKind,
    pub(crate) params: Vec<f64>,
    pub(crate) height: f64,
}

/// NaN-aware float equality: structural equality of engines must survive `default: nan`.
pub(crate) fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

impl PartialEq for Term {
    fn eq(&self, o: &Term) -> bool {
        self.name == o.name
            && self.kind == o.kind
            && same(self.height, o.height)
            && self.params.len() == o.params.len()
            && self.params.iter().zip(&o.params).all(|(a, b)| same(*a, *b))
    }
}

impl Term {
    /// Build a term; `params` must have the arity of `kind` (checked by the parser, not here).
    pub fn new(name: &str, kind: TermKind, params: Vec<f64>, height: f64) -> Term {
        Term {
            name: name.to_string(),
            kind,
            params,
            height,
        }
    }

    /// The term's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The term's kind.
    pub fn kind(&self) -> TermKind {
        self.kind
    }

    /// The shape parameters (Linear: coefficients then the constant).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// The height (scale) of a membership function; 1 by default.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// The parameter at `i`, NaN if missing (never panics on a hand-built term).
    #[inline]
    fn p(&self, i: usize) -> f64 {
        self.params.get(i).copied().unwrap_or(f64::NAN)
    }

    /// Membership degree at `x` with fuzzylite's semantics (NaN in → NaN out, tolerant
    /// comparisons at the vertices, infinite vertices give shoulders). Constant returns its
    /// value; Linear cannot be evaluated from `x` alone and returns NaN here (see
    /// [`Term::linear_value`]).
    pub fn membership(&self, x: f64) -> f64 {
        shape(self.kind, &self.shape_params(), self.height, x)
    }

    /// The first four parameters, NaN where missing: what [`shape`] reads.
    pub(crate) fn shape_params(&self) -> [f64; 4] {
        [self.p(0), self.p(1), self.p(2), self.p(3)]
    }

    /// Value of a Constant or Linear consequent given the (possibly range-locked) input
    /// values in declaration order: Σ cᵢ·xᵢ + c₀. NaN for membership-function kinds.
    #[inline]
    pub fn linear_value(&self, inputs: &[f64]) -> f64 {
        match self.kind {
            TermKind::Constant => self.p(0),
            TermKind::Linear => {
                let n = inputs.len();
                let mut r = 0.0;
                for (c, x) in self.params.iter().zip(inputs) {
                    r += c * x;
                }
                if self.params.len() > n {
                    r += self.params[self.params.len() - 1];
                }
                r
            }
            _ => f64::NAN,
        }
    }
}

/// Membership degree of a term of `kind` with parameters `p` (NaN where absent) and
/// height `h` at `x`: [`Term::membership`]'s formulas, shared with the compiled engine
/// ([`crate::compiled`]) so both give the same bits.
#[inline]
pub(crate) fn shape(kind: TermKind, p: &[f64; 4], h: f64, x: f64) -> f64 {
    match kind {
        TermKind::Constant => return p[0],
        TermKind::Linear => return f64::NAN,
        _ => {}
    }
    if x.is_nan() {
        return f64::NAN;
    }
    match kind {
        TermKind::Triangle => triangle(x, p[0], p[1], p[2], h),
        TermKind::Trapezoid => trapezoid(x, p[0], p[1], p[2], p[3], h),
        TermKind::Rectangle => {
            if is_ge(x, p[0]) && is_le(x, p[1]) {
                h * 1.0
            } else {
                h * 0.0
            }
        }
        TermKind::Ramp => ramp(x, p[0], p[1], h, RampDir::of(p[0], p[1])),
        TermKind::Gaussian => {
            let (m, sd) = (p[0], p[1]);
            h * (-((x - m) * (x - m)) / (2.0 * sd * sd)).exp()
        }
        TermKind::GaussianProduct => {
            let (ma, sa, mb, sb) = (p[0], p[1], p[2], p[3]);
            let a = if is_lt(x, ma) {
                (-((x - ma) * (x - ma)) / (2.0 * sa * sa)).exp()
            } else {
                1.0
            };
            let b = if is_gt(x, mb) {
                (-((x - mb) * (x - mb)) / (2.0 * sb * sb)).exp()
            } else {
                1.0
            };
            h * a * b
        }
        TermKind::Bell => {
            let (c, w, s) = (p[0], p[1], p[2]);
            h * (1.0 / (1.0 + ((x - c) / w).abs().powf(2.0 * s)))
        }
        TermKind::Sigmoid => {
            let (i, s) = (p[0], p[1]);
            h * 1.0 / (1.0 + (-s * (x - i)).exp())
        }
        TermKind::SShape => h * s_shape(x, p[0], p[1]),
        TermKind::ZShape => h * z_shape(x, p[0], p[1]),
        TermKind::PiShape => h * s_shape(x, p[0], p[1]) * z_shape(x, p[2], p[3]),
        TermKind::Constant | TermKind::Linear => f64::NAN,
    }
}

/// `Triangle a b c` of height `h` at a non-NaN `x` ([`shape`]'s formula, also called
/// directly by the compiled engine).
#[inline]
pub(crate) fn triangle(x: f64, a: f64, b: f64, c: f64, h: f64) -> f64 {
    if is_lt(x, a) || is_gt(x, c) {
        h * 0.0
    } else if is_eq(x, b) {
        h * 1.0
    } else if is_lt(x, b) {
        if a == f64::NEG_INFINITY {
            h * 1.0
        } else {
            h * (x - a) / (b - a)
        }
    } else if c == f64::INFINITY {
        h * 1.0
    } else {
        h * (c - x) / (c - b)
    }
}

/// `Trapezoid a b c d` of height `h` at a non-NaN `x` ([`shape`]'s formula, also called
/// directly by the compiled engine).
#[inline]
pub(crate) fn trapezoid(x: f64, a: f64, b: f64, c: f64, d: f64, h: f64) -> f64 {
    if is_lt(x, a) || is_gt(x, d) {
        h * 0.0
    } else if is_lt(x, b) {
        if a == f64::NEG_INFINITY {
            h * 1.0
        } else {
            h * crate::ops::min(1.0, (x - a) / (b - a))
        }
    } else if is_le(x, c) {
        h * 1.0
    } else if is_lt(x, d) {
        if d == f64::INFINITY {
            h * 1.0
        } else {
            h * (d - x) / (d - c)
        }
    } else if d == f64::INFINITY {
        h * 1.0
    } else {
        h * 0.0
    }
}

/// Which way a Ramp runs: decided by its parameters alone, so the compiled engine
/// decides it once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RampDir {
    /// `start` = `end` (within macheps): 0 everywhere.
    Flat,
    /// Rising from `start` to `end`.
    Up,
    /// Falling from `start` to `end`.
    Down,
}

impl RampDir {
    /// The direction of `Ramp start end`.
    pub(crate) fn of(s: f64, e: f64) -> RampDir {
        if is_eq(s, e) {
            RampDir::Flat
        } else if is_lt(s, e) {
            RampDir::Up
        } else {
            RampDir::Down
        }
    }
}

/// `Ramp s e` of height `h` at a non-NaN `x`, running `dir` (= `RampDir::of(s, e)`).
#[inline]
pub(crate) fn ramp(x: f64, s: f64, e: f64, h: f64, dir: RampDir) -> f64 {
    match dir {
        RampDir::Flat => h * 0.0,
        RampDir::Up => {
            if is_le(x, s) {
                h * 0.0
            } else if is_ge(x, e) {
                h * 1.0
            } else {
                h * (x - s) / (e - s)
            }
        }
        RampDir::Down => {
            if is_ge(x, s) {
                h * 0.0
            } else if is_le(x, e) {
                h * 1.0
            } else {
                h * (s - x) / (s - e)
            }
        }
    }
}

/// The rising S-curve between `s` and `e` (height 1).
#[inline]
fn s_shape(x: f64, s: f64, e: f64) -> f64 {
    if is_le(x, s) {
        0.0
    } else if is_le(x, 0.5 * (s + e)) {
        let t = (x - s) / (e - s);
        2.0 * t * t
    } else if is_lt(x, e) {
        let t = (x - e) / (e - s);
        1.0 - 2.0 * t * t
    } else {
        1.0
    }
}

/// The falling Z-curve between `s` and `e` (height 1).
#[inline]
fn z_shape(x: f64, s: f64, e: f64) -> f64 {
    if is_le(x, s) {
        1.0
    } else if is_le(x, 0.5 * (s + e)) {
        let t = (x - s) / (e - s);
        1.0 - 2.0 * t * t
    } else if is_lt(x, e) {
        let t = (x - e) / (e - s);
        2.0 * t * t
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests;
