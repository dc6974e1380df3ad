//! A uniform grid of the enabled bodies, walked cell by cell along each LiDAR
//! beam, so a scan in a crowd tests the few bodies near each beam instead of
//! every body on every beam.
//!
//! Built only for scans of worlds with more than [`GRID_MIN_BODIES`] bodies
//! (below, the all-bodies loop is fewer instructions than walking cells), and
//! again after every step or pose change. A beam's walk stops at the first
//! cell that starts beyond its nearest hit so far (or the range); every body
//! test is the one the all-bodies loop makes, so the readings are bit for bit
//! the same (tested against it).
use super::body::{Body, Shape, Walls};

/// Side of a cell (m): a few robots' diameters.
const CELL: f64 = 0.5;
/// Bodies above which scans walk the grid.
pub(super) const GRID_MIN_BODIES: usize = 24;
/// Slack (m) on every bound that rounding could move: a body is filed in
/// every cell within this of its bounding box, and a walk goes this far past
/// its limit.
const SLACK: f64 = 1e-6;

/// The grid: for each cell, the enabled bodies whose bounding box (with
/// [`SLACK`]) touches it, in compressed rows.
#[derive(Clone, Debug, Default)]
pub(super) struct Grid {
    nx: usize,
    ny: usize,
    /// Lower-left corner of the grid (m).
    x0: f64,
    y0: f64,
    /// `start[c]..start[c + 1]` indexes `items` for cell c.
    start: Vec<u32>,
    items: Vec<u32>,
    /// Scratch: where the next body of each cell goes (kept, so a rebuild
    /// allocates nothing once the grid has its size).
    fill: Vec<u32>,
    /// Whether it describes the bodies as they are now.
    pub(super) fresh: bool,
}

impl Grid {
    /// File every enabled body of `bodies` in the cells over the arena.
    pub(super) fn build(&mut self, bodies: &[Body], walls: Walls) {
        self.x0 = -walls.hw;
        self.y0 = -walls.hh;
        self.nx = ((2.0 * walls.hw / CELL).ceil() as usize).max(1);
        self.ny = ((2.0 * walls.hh / CELL).ceil() as usize).max(1);
        let cells = self.nx * self.ny;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        // Two passes (count, then place): compressed rows, no per-cell vectors.
        for pass in 0..2 {
            if pass == 1 {
                let mut sum = 0;
                for s in self.start.iter_mut() {
                    let count = *s;
                    *s = sum;
                    sum += count;
                }
                self.items.clear();
                self.items.resize(sum as usize, 0);
            }
            self.fill.clear();
            self.fill.extend_from_slice(&self.start);
            for (j, b) in bodies.iter().enumerate() {
                if !b.enabled {
                    continue;
                }
                let (cx0, cx1) = self.span(b.x, b.bound, self.x0, self.nx);
                let (cy0, cy1) = self.span(b.y, b.bound, self.y0, self.ny);
                for cy in cy0..=cy1 {
                    for cx in cx0..=cx1 {
                        let c = cy * self.nx + cx;
                        if pass == 0 {
                            self.start[c] += 1;
                        } else {
                            self.items[self.fill[c] as usize] = j as u32;
                            self.fill[c] += 1;
                        }
                    }
                }
            }
        }
        self.fresh = true;
    }

    /// The cells a body at `x` with bounding radius `r` touches on one axis.
    fn span(&self, x: f64, r: f64, origin: f64, n: usize) -> (usize, usize) {
        let cell = |v: f64| (((v - origin) / CELL).floor().max(0.0) as usize).min(n - 1);
        (cell(x - r - SLACK), cell(x + r + SLACK))
    }

    /// Lower `t` (the beam's reading so far, from the walls) by every body but
    /// `own` filed in the cells the beam `(dx, dy)` from `(ox, oy)` crosses,
    /// cell by cell, until the next cell starts past `t` or `range`: no body
    /// in it or beyond can be hit nearer.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn walk(
        &self,
        bodies: &[Body],
        own: usize,
        (ox, oy): (f64, f64),
        (dx, dy): (f64, f64),
        range: f64,
        t: &mut f64,
    ) {
        let cell = |v: f64, origin: f64, n: usize| {
            (((v - origin) / CELL).floor().max(0.0) as i64).min(n as i64 - 1)
        };
        let (mut cx, mut cy) = (cell(ox, self.x0, self.nx), cell(oy, self.y0, self.ny));
        // Distance along the beam to the next vertical and horizontal cell
        // boundary, and between boundaries (Amanatides & Woo's traversal).
        let axis = |o: f64, d: f64, c: i64, origin: f64| -> (i64, f64, f64) {
            if d > 0.0 {
                let edge = origin + (c + 1) as f64 * CELL;
                (1, (edge - o) / d, CELL / d)
            } else if d < 0.0 {
                let edge = origin + c as f64 * CELL;
                (-1, (edge - o) / d, -CELL / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (sx, mut tx, ddx) = axis(ox, dx, cx, self.x0);
        let (sy, mut ty, ddy) = axis(oy, dy, cy, self.y0);
        loop {
            let c = cy as usize * self.nx + cx as usize;
            for &j in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                if j as usize != own {
                    *t = body_lane(&bodies[j as usize], ox, oy, dx, dy, *t);
                }
            }
            if tx.min(ty) > t.min(range) + SLACK {
                return;
            }
            if tx <= ty {
                cx += sx;
                tx += ddx;
            } else {
                cy += sy;
                ty += ddy;
            }
            if cx < 0 || cy < 0 || cx >= self.nx as i64 || cy >= self.ny as i64 {
                return;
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
            t.min(super::lidar::aabb((0.0, 0.0), (h, h), (lx, ly), (ldx, ldy)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::lidar::Scanner;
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
