//! Analytic ray casts: a beam from a robot's centre against the other robots
//! (circles), the boxes not yet delivered (oriented squares) and the walls.
//!
//! Shapes are solid, as in rapier's casts with `solid = true`: a ray starting
//! inside a shape hits it at distance 0.
use super::{Body, Shape};

/// Ray against an axis-aligned box centred (cx, cy) with half extents (ex, ey):
/// entry distance (0 from inside), or ∞.
#[inline]
pub(super) fn aabb(
    (cx, cy): (f64, f64),
    (ex, ey): (f64, f64),
    (ox, oy): (f64, f64),
    (dx, dy): (f64, f64),
) -> f64 {
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for (o, d, c, e) in [(ox, dx, cx, ex), (oy, dy, cy, ey)] {
        let (a, b) = (c - e - o, c + e - o);
        if d == 0.0 {
            if a > 0.0 || b < 0.0 {
                return f64::INFINITY;
            }
        } else {
            let inv = 1.0 / d;
            let (t0, t1) = (a * inv, b * inv);
            let (t0, t1) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
            lo = lo.max(t0);
            hi = hi.min(t1);
            if lo > hi {
                return f64::INFINITY;
            }
        }
    }
    lo
}

/// `t[k]` = the distance along each unit ray (ox, oy) + t·(dx[k], dy[k]) to the
/// first wall, from an origin strictly inside the arena [−hw, hw] × [−hh, hh]:
/// where the ray leaves that rectangle, a point on the wall boxes' inner faces
/// (their corners overlap, so no ray escapes between them). No branches: a zero
/// component gives (±h − o)/±0 = +∞, which the `min` ignores.
#[inline]
pub(super) fn walls_all<const N: usize>(
    hw: f64,
    hh: f64,
    ox: f64,
    oy: f64,
    dx: &[f64; N],
    dy: &[f64; N],
    t: &mut [f64; N],
) {
    for k in 0..N {
        let tx = (hw.copysign(dx[k]) - ox) / dx[k];
        let ty = (hh.copysign(dy[k]) - oy) / dy[k];
        t[k] = f64::INFINITY.min(tx).min(ty);
    }
}

/// Lower each `t[k]` to the entry distance of ray (ox, oy) + t·(dx[k], dy[k])
/// into the body's shape (0 from inside), where it hits.
#[inline]
pub(super) fn body_all<const N: usize>(
    b: &Body,
    ox: f64,
    oy: f64,
    dx: &[f64; N],
    dy: &[f64; N],
    t: &mut [f64; N],
) {
    let (mx, my) = (ox - b.x, oy - b.y);
    match b.shape {
        Shape::Disc(r) => {
            let c = mx * mx + my * my - r * r;
            if c <= 0.0 {
                *t = [0.0; N];
                return;
            }
            for k in 0..N {
                let p = mx * dx[k] + my * dy[k];
                let disc = p * p - c;
                let hit = -p - disc.max(0.0).sqrt();
                if p < 0.0 && disc >= 0.0 {
                    t[k] = t[k].min(hit);
                }
            }
        }
        Shape::Square(h) => {
            let (c, s) = (b.c, b.s);
            let (lx, ly) = (c * mx + s * my, -s * mx + c * my);
            // A beam that misses the bounding circle misses the square: skip its slab
            // test. The circle is widened a little so rounding never skips a beam
            // that grazes a corner (the corners lie on the circle).
            let r = b.bound * (1.0 + 1e-9) + 1e-12;
            let cb = mx * mx + my * my - r * r;
            for k in 0..N {
                let p = mx * dx[k] + my * dy[k];
                if cb > 0.0 && (p >= 0.0 || p * p < cb) {
                    continue;
                }
                let (ldx, ldy) = (c * dx[k] + s * dy[k], -s * dx[k] + c * dy[k]);
                t[k] = t[k].min(aabb((0.0, 0.0), (h, h), (lx, ly), (ldx, ldy)));
            }
        }
    }
}
