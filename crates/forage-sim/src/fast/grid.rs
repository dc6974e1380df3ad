//! A uniform grid of the enabled bodies, walked cell by cell along each LiDAR
//! beam, so a scan in a crowd tests the few bodies near each beam instead of
//! every body on every beam.
//!
//! Built only for scans of worlds with more than [`GRID_MIN_BODIES`] bodies
//! (below, the all-bodies loop is fewer instructions than walking cells), and
//! again after every step or pose change. A beam's walk stops at the first
//! cell that starts beyond its nearest hit so far (or the range); the body
//! tests are the scan's own (`lidar.rs`), so the readings are bit for bit the
//! same as the all-bodies loop's (tested there).
use super::body::{Body, Walls};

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

    /// Lower `t` (the beam's reading so far, from the walls) by `test(j, t)`
    /// for every body j filed in the cells the beam `(dx, dy)` from `(ox, oy)`
    /// crosses, cell by cell, until the next cell starts past `t` or `range`:
    /// no body in it or beyond can be hit nearer.
    pub(super) fn walk(
        &self,
        (ox, oy): (f64, f64),
        (dx, dy): (f64, f64),
        range: f64,
        t: &mut f64,
        mut test: impl FnMut(usize, f64) -> f64,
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
                *t = test(j as usize, *t);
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
