//! The membership functions and the input and output bounds prepared for the
//! compiled engine: each tolerant vertex comparison replaced by one plain
//! comparison with a threshold found once, with the same results bit for bit.
#[cfg(doc)]
use crate::ops::MACHEPS;
use crate::ops::{bound, is_ge, is_le};
#[cfg(doc)]
use crate::term::{ramp, trapezoid, triangle};
use crate::term::{shape, RampDir, Term, TermKind};

/// A membership function with its kind resolved and its parameters inline.
///
/// The Ramp, Triangle and Trapezoid forms (finite parameters only) replace each
/// tolerant comparison with a vertex `v` by one plain comparison with a threshold
/// found once ([`le_limit`], [`ge_limit`]): for a non-NaN `x`, `is_le(x, v)` holds
/// exactly when `x <= le_limit(v)`, and `is_ge(x, v)` exactly when `x >= ge_limit(v)`
/// (both are monotone in `x`, see [`le_limit`]); `is_lt` and `is_gt` are their
/// negations and `is_eq` their conjunction. The arithmetic of each branch is
/// [`crate::term`]'s, written the same way, and `h * 0.0`, `h * 1.0` are computed
/// once; the unit tests compare every form with [`Term::membership`] bit for bit at
/// and around every vertex.
#[derive(Clone, Copy, Debug)]
pub(super) enum Mf {
    /// A rising `Ramp s e` (`ramp` with `RampDir::Up`): `ls` = le_limit(s),
    /// `ge` = ge_limit(e), `zero` = h·0, `one` = h·1.
    RampUp {
        s: f64,
        e: f64,
        h: f64,
        ls: f64,
        ge: f64,
        zero: f64,
        one: f64,
    },
    /// A falling `Ramp s e` (`ramp` with `RampDir::Down`): `gs` = ge_limit(s),
    /// `le` = le_limit(e).
    RampDown {
        s: f64,
        e: f64,
        h: f64,
        gs: f64,
        le: f64,
        zero: f64,
        one: f64,
    },
    /// `Triangle a b c` ([`triangle`]): `ga` = ge_limit(a), `lc` = le_limit(c),
    /// `gb`, `lb` the limits of `b`.
    Triangle {
        a: f64,
        b: f64,
        c: f64,
        h: f64,
        ga: f64,
        lc: f64,
        gb: f64,
        lb: f64,
        zero: f64,
        one: f64,
    },
    /// `Trapezoid a b c d` ([`trapezoid`]): `ga` = ge_limit(a), `ld` = le_limit(d),
    /// `gb` = ge_limit(b), `lc` = le_limit(c), `gd` = ge_limit(d).
    Trapezoid {
        a: f64,
        b: f64,
        c: f64,
        d: f64,
        h: f64,
        ga: f64,
        ld: f64,
        gb: f64,
        lc: f64,
        gd: f64,
        zero: f64,
        one: f64,
    },
    /// Any other kind (and the three above with a non-finite parameter), through
    /// [`shape`].
    Other { kind: TermKind, p: [f64; 4], h: f64 },
}

/// An order-preserving integer key of a non-NaN double (−0 just below +0): the
/// doubles between −∞ and +∞ are the keys between theirs, NaNs are outside.
pub(super) fn key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

/// The double of a [`key`] (the map is its own inverse).
pub(super) fn unkey(k: i64) -> f64 {
    f64::from_bits((k ^ (((k >> 63) as u64) >> 1) as i64) as u64)
}

/// The last non-NaN `x` (in [`key`] order) for which `pred` holds, given that `pred`
/// holds on a down-set that contains −∞ and not +∞: a binary search over the keys.
fn last_true(pred: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (key(f64::NEG_INFINITY), key(f64::INFINITY));
    debug_assert!(pred(unkey(lo)) && !pred(unkey(hi)));
    // The key span exceeds i64, so the midpoint is taken in i128.
    while (hi as i128) - (lo as i128) > 1 {
        let mid = ((lo as i128 + hi as i128) / 2) as i64;
        if pred(unkey(mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    unkey(lo)
}

/// The largest `L` with `is_le(x, v) ⟺ x <= L` for every non-NaN `x`, `v` finite.
///
/// `is_le(x, v)` is `x == v || |x − v| < macheps || x < v` (the NaN clause is false):
/// true for every `x <= v`, and for `x > v` true exactly when the rounded `x − v`,
/// which does not decrease as `x` grows, is below macheps. So the `x` where it holds
/// form a down-set, from −∞ (true) to below +∞ (`∞ − v = ∞`, false), and its last
/// element is the limit. (±0 compare equal as doubles and give the same `is_le`.)
pub(super) fn le_limit(v: f64) -> f64 {
    last_true(|x| is_le(x, v))
}

/// The smallest `G` with `is_ge(x, v) ⟺ x >= G` for every non-NaN `x`, `v` finite:
/// the mirror of [`le_limit`] (`is_ge` holds on an up-set from below +∞ to +∞).
pub(super) fn ge_limit(v: f64) -> f64 {
    let below = last_true(|x| !is_ge(x, v));
    unkey(key(below) + 1)
}

impl Mf {
    pub(super) fn new(t: &Term) -> Mf {
        let p = t.shape_params();
        let h = t.height;
        let (zero, one) = (h * 0.0, h * 1.0);
        let finite = |n: usize| p[..n].iter().all(|v| v.is_finite());
        match t.kind {
            TermKind::Ramp if finite(2) => match RampDir::of(p[0], p[1]) {
                RampDir::Up => Mf::RampUp {
                    s: p[0],
                    e: p[1],
                    h,
                    ls: le_limit(p[0]),
                    ge: ge_limit(p[1]),
                    zero,
                    one,
                },
                RampDir::Down => Mf::RampDown {
                    s: p[0],
                    e: p[1],
                    h,
                    gs: ge_limit(p[0]),
                    le: le_limit(p[1]),
                    zero,
                    one,
                },
                RampDir::Flat => Mf::Other { kind: t.kind, p, h },
            },
            TermKind::Triangle if finite(3) => Mf::Triangle {
                a: p[0],
                b: p[1],
                c: p[2],
                h,
                ga: ge_limit(p[0]),
                lc: le_limit(p[2]),
                gb: ge_limit(p[1]),
                lb: le_limit(p[1]),
                zero,
                one,
            },
            TermKind::Trapezoid if finite(4) => Mf::Trapezoid {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
                h,
                ga: ge_limit(p[0]),
                ld: le_limit(p[3]),
                gb: ge_limit(p[1]),
                lc: le_limit(p[2]),
                gd: ge_limit(p[3]),
                zero,
                one,
            },
            kind => Mf::Other { kind, p, h },
        }
    }

    /// The degree at a non-NaN `x`: what [`shape`] (so [`Term::membership`]) gives.
    /// Each branch mirrors [`ramp`], [`triangle`] or [`trapezoid`] line for line, a
    /// vertex's infinity test dropped where the parameters are finite.
    #[inline]
    pub(super) fn at(&self, x: f64) -> f64 {
        match *self {
            Mf::RampUp {
                s,
                e,
                h,
                ls,
                ge,
                zero,
                one,
            } => {
                if x <= ls {
                    zero
                } else if x >= ge {
                    one
                } else {
                    h * (x - s) / (e - s)
                }
            }
            Mf::RampDown {
                s,
                e,
                h,
                gs,
                le,
                zero,
                one,
            } => {
                if x >= gs {
                    zero
                } else if x <= le {
                    one
                } else {
                    h * (s - x) / (s - e)
                }
            }
            Mf::Triangle {
                a,
                b,
                c,
                h,
                ga,
                lc,
                gb,
                lb,
                zero,
                one,
            } => {
                if x < ga || x > lc {
                    zero
                } else if gb <= x && x <= lb {
                    one
                } else if x < gb {
                    h * (x - a) / (b - a)
                } else {
                    h * (c - x) / (c - b)
                }
            }
            Mf::Trapezoid {
                a,
                b,
                c,
                d,
                h,
                ga,
                ld,
                gb,
                lc,
                gd,
                zero,
                one,
            } => {
                if x < ga || x > ld {
                    zero
                } else if x < gb {
                    h * crate::ops::min(1.0, (x - a) / (b - a))
                } else if x <= lc {
                    one
                } else if x < gd {
                    h * (d - x) / (d - c)
                } else {
                    zero
                }
            }
            Mf::Other { kind, ref p, h } => shape(kind, p, h, x),
        }
    }
}

/// `bound(x, lo, hi)` prepared: with finite `lo` and `hi`, its tolerant `is_gt(x, hi)`
/// is `x > le_limit(hi)` and `is_lt(x, lo)` is `x < ge_limit(lo)` (NaN `x`: both
/// false on either side), see [`le_limit`].
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounds {
    lo: f64,
    hi: f64,
    /// Both finite: the limits below apply.
    finite: bool,
    lhi: f64,
    glo: f64,
}

impl Bounds {
    pub(super) fn new(lo: f64, hi: f64) -> Bounds {
        let finite = lo.is_finite() && hi.is_finite();
        let (lhi, glo) = if finite {
            (le_limit(hi), ge_limit(lo))
        } else {
            (f64::NAN, f64::NAN)
        };
        Bounds {
            lo,
            hi,
            finite,
            lhi,
            glo,
        }
    }

    /// `bound(x, lo, hi)`, bit for bit.
    #[inline]
    pub(super) fn apply(&self, x: f64) -> f64 {
        if !self.finite {
            bound(x, self.lo, self.hi)
        } else if x > self.lhi {
            self.hi
        } else if x < self.glo {
            self.lo
        } else {
            x
        }
    }
}
