//! Analytic ray casts: a beam from a robot's centre against the other robots
//! (circles), the boxes not yet delivered (oriented squares) and the walls.
//!
//! [`Scanner`] holds a world's beam directions and casts a whole scan; the
//! functions below are its per-shape tests. Shapes are solid, as in rapier's
//! casts with `solid = true`: a ray starting inside a shape hits it at distance 0.
use crate::config::LidarConfig;

use super::body::{Body, Shape, Walls};
use super::grid::{Grid, Item};
use super::trig::sin_cos;

/// Beams a block of the scan handles: the paper's 13, so the scan's loops
/// have a fixed length the compiler unrolls (measured: fewer instructions than
/// 16 padded lanes). A platform with more beams is scanned in blocks of 13; a
/// longer `out` keeps its tail.
const MAX_BEAMS: usize = crate::config::N_BEAMS;

/// One world's LiDAR beams, ready for scans.
#[derive(Clone, Debug)]
pub(super) struct Scanner {
    /// Beam directions (cos, sin) relative to the heading.
    beams: Vec<(f64, f64)>,
    /// The same in blocks of [`MAX_BEAMS`] lanes (the block's last beam
    /// repeated past the end of the list).
    blocks: Vec<[(f64, f64); MAX_BEAMS]>,
}

impl Scanner {
    /// The beams of `cfg` (see [`crate::lidar::beam_offsets`]).
    pub(super) fn new(cfg: &LidarConfig) -> Scanner {
        let beams: Vec<(f64, f64)> = crate::lidar::beam_offsets(cfg)
            .iter()
            .map(|a| (a.cos(), a.sin()))
            .collect();
        let blocks = beams
            .chunks(MAX_BEAMS)
            .map(|chunk| {
                let mut lanes = [(1.0, 0.0); MAX_BEAMS];
                for (k, lane) in lanes.iter_mut().enumerate() {
                    if let Some(&d) = chunk.get(k).or(chunk.last()) {
                        *lane = d;
                    }
                }
                lanes
            })
            .collect();
        Scanner { beams, blocks }
    }

    /// Exact beam distances from the centre of body `own` (a robot; see
    /// [`crate::World::scan_exact`]): the nearest other enabled body or wall along
    /// each beam, capped at `range`.
    /// Every test runs over all [`MAX_BEAMS`] lanes (fixed-length loops the
    /// compiler unrolls, no per-beam branches for the walls); only the first `n`
    /// are written out. Each lane does the same operations as the per-beam loop it
    /// replaced, so the readings are bit for bit the same.
    pub(super) fn scan(
        &self,
        bodies: &[Body],
        own: usize,
        walls: Walls,
        range: f64,
        grid: Option<&Grid>,
        out: &mut [f64],
    ) {
        let n = out.len().min(self.beams.len());
        for (lanes, out) in self.blocks.iter().zip(out[..n].chunks_mut(MAX_BEAMS)) {
            scan_block(lanes, bodies, own, walls, range, grid, out);
        }
    }
}

/// [`Scanner::scan`] of one block of up to [`MAX_BEAMS`] beams into `out`.
fn scan_block(
    lanes: &[(f64, f64); MAX_BEAMS],
    bodies: &[Body],
    own: usize,
    walls: Walls,
    range: f64,
    grid: Option<&Grid>,
    out: &mut [f64],
) {
    let me = &bodies[own];
    let (ox, oy) = (me.x, me.y);
    let (s, c) = sin_cos(me.th);
    let Walls { hw, hh } = walls;
    let n = out.len();
    let (mut dx, mut dy) = ([0.0; MAX_BEAMS], [0.0; MAX_BEAMS]);
    for k in 0..MAX_BEAMS {
        let (bc, bs) = lanes[k];
        dx[k] = c * bc - s * bs;
        dy[k] = s * bc + c * bs;
    }
    let mut t = [0.0; MAX_BEAMS];
    let inside = ox.abs() < hw && oy.abs() < hh;
    if inside {
        walls_all(hw, hh, ox, oy, &dx, &dy, &mut t);
    } else {
        for k in 0..n {
            t[k] = wall_boxes_ray(walls, ox, oy, dx[k], dy[k]);
        }
    }
    // A crowd: walk each beam through the grid (the same tests, fewer).
    if let (Some(grid), true) = (grid, inside) {
        let from = grid.origin((ox, oy));
        let own = own as u32;
        for k in 0..n {
            let (dxk, dyk) = (dx[k], dy[k]);
            grid.walk(&from, (dxk, dyk), range, &mut t[k], |item, t| {
                if item.id == own {
                    t
                } else if item.rr >= 0.0 {
                    disc_lane(item, ox, oy, dxk, dyk, t)
                } else {
                    body_lane(&bodies[item.id as usize], ox, oy, dxk, dyk, t)
                }
            });
        }
        for (o, t) in out[..n].iter_mut().zip(t) {
            *o = t.min(range);
        }
        return;
    }
    // Body by body over all beams: each shape's per-scan terms once. A body
    // whose bounding circle lies wholly beyond the range cannot lower a
    // reading below it, so it is skipped: one distance test instead of 13
    // beam tests (the 1 µm slack covers rounding, so the readings are bit
    // for bit those of the full loop). A crowd inside every robot's range
    // is walked through the grid above instead (`super::grid`).
    for (j, b) in bodies.iter().enumerate() {
        let (mx, my) = (b.x - ox, b.y - oy);
        let reach = range + b.bound + 1e-6;
        if j != own && b.enabled && mx * mx + my * my <= reach * reach {
            body_all(b, ox, oy, &dx, &dy, &mut t);
        }
    }
    for (o, t) in out[..n].iter_mut().zip(t) {
        *o = t.min(range);
    }
}

/// The general wall test for an origin outside the arena's interior.
fn wall_boxes_ray(walls: Walls, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
    let Walls { hw, hh } = walls;
    // Any thickness ≥ the largest range is the same for the rays: 1e3 m.
    let t = 1e3;
    [
        (0.0, hh + t / 2.0, hw + t, t / 2.0),
        (0.0, -hh - t / 2.0, hw + t, t / 2.0),
        (hw + t / 2.0, 0.0, t / 2.0, hh + t),
        (-hw - t / 2.0, 0.0, t / 2.0, hh + t),
    ]
    .into_iter()
    .map(|(cx, cy, ex, ey)| aabb((cx, cy), (ex, ey), (ox, oy), (dx, dy)))
    .fold(f64::INFINITY, f64::min)
}

/// Ray against an axis-aligned box centred (cx, cy) with half extents (ex, ey):
/// entry distance (0 from inside), or ∞.
#[inline]
fn aabb(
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
fn walls_all<const N: usize>(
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
fn body_all<const N: usize>(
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

/// The all-bodies loop's test of body `b` on one beam, from `(ox, oy)` along
/// `(dx, dy)`: `t` lowered to the entry distance where the beam hits the
/// body (0 from inside). The same operations, in the same order, as
/// `lidar::body_all` does on each lane.
#[inline]
pub(super) fn body_lane(b: &Body, ox: f64, oy: f64, dx: f64, dy: f64, t: f64) -> f64 {
    let (mx, my) = (ox - b.x, oy - b.y);
    match b.shape {
        Shape::Disc(r) => {
            let c = mx * mx + my * my - r * r;
            if c <= 0.0 {
                return 0.0;
            }
            let p = mx * dx + my * dy;
            let disc = p * p - c;
            let hit = -p - disc.max(0.0).sqrt();
            if p < 0.0 && disc >= 0.0 {
                t.min(hit)
            } else {
                t
            }
        }
        Shape::Square(h) => {
            let (c, s) = (b.c, b.s);
            let (lx, ly) = (c * mx + s * my, -s * mx + c * my);
            let r = b.bound * (1.0 + 1e-9) + 1e-12;
            let cb = mx * mx + my * my - r * r;
            let p = mx * dx + my * dy;
            if cb > 0.0 && (p >= 0.0 || p * p < cb) {
                return t;
            }
            let (ldx, ldy) = (c * dx + s * dy, -s * dx + c * dy);
            t.min(aabb((0.0, 0.0), (h, h), (lx, ly), (ldx, ldy)))
        }
    }
}

/// [`body_lane`] of a disc as the grid files it (centre and r², the same
/// operations on the same values, so the same bits).
#[inline]
fn disc_lane(item: &Item, ox: f64, oy: f64, dx: f64, dy: f64, t: f64) -> f64 {
    let (mx, my) = (ox - item.x, oy - item.y);
    let c = mx * mx + my * my - item.rr;
    if c <= 0.0 {
        return 0.0;
    }
    let p = mx * dx + my * dy;
    let disc = p * p - c;
    if p < 0.0 && disc >= 0.0 {
        t.min(-p - disc.sqrt())
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::super::grid::Grid;
    use super::super::trig::sin_cos;
    use super::*;
    use crate::config::LidarConfig;
    use crate::geometry::Pose;
    use rand::{RngExt, SeedableRng};

    /// Crowds, sparse worlds, bodies overlapping the scanning robot, rotated
    /// boxes, disabled bodies: walking the grid reads the same bits as testing
    /// every body.
    #[test]
    fn a_grid_walk_reads_the_same_bits_as_the_all_bodies_loop() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let scanner = Scanner::new(&LidarConfig::default());
        for (n, half) in [(30, 2.5), (120, 3.5), (200, 8.0), (60, 1.2)] {
            let walls = Walls { hw: half, hh: half };
            for _ in 0..20 {
                let bodies: Vec<Body> = (0..n)
                    .map(|k| {
                        let pose = Pose::new(
                            rng.random_range(-half + 0.1..half - 0.1),
                            rng.random_range(-half + 0.1..half - 0.1),
                            rng.random_range(-3.0..3.0),
                        );
                        let mut b = if k % 9 == 4 {
                            let h = rng.random_range(0.05..0.6);
                            Body::new(
                                pose,
                                Shape::Square(h),
                                1.0,
                                0.01,
                                h * std::f64::consts::SQRT_2,
                            )
                        } else {
                            Body::new(pose, Shape::Disc(0.1), 0.65, 0.003, 0.1)
                        };
                        (b.s, b.c) = sin_cos(b.th);
                        b.enabled = k % 13 != 7;
                        b
                    })
                    .collect();
                let mut grid = Grid::default();
                grid.build(&bodies, walls);
                for own in (0..n).step_by(7) {
                    if !matches!(bodies[own].shape, Shape::Disc(_)) {
                        continue;
                    }
                    let (mut all, mut walked) = ([0.0; 13], [0.0; 13]);
                    scanner.scan(&bodies, own, walls, 4.0, None, &mut all);
                    scanner.scan(&bodies, own, walls, 4.0, Some(&grid), &mut walked);
                    assert_eq!(
                        all.map(f64::to_bits),
                        walked.map(f64::to_bits),
                        "n = {n}, own {own}"
                    );
                }
            }
        }
    }
}
