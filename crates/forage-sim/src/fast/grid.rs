//! A uniform grid of the enabled bodies, walked cell by cell along each LiDAR
//! beam, so a scan in a crowd tests the few bodies near each beam instead of
//! every body on every beam.
//!
//! Built only for scans of worlds with more than [`GRID_MIN_BODIES`] bodies
//! (below, the all-bodies loop is fewer instructions than walking cells), and
//! again after every step or pose change. A beam's walk stops at the first
//! cell that starts beyond its nearest hit so far (or the range); the body
//! tests are the scan's (`lidar.rs`; a disc's reads the cell's copy of its
//! centre and r², the same operations on the same values), so the readings
//! are bit for bit the same as the all-bodies loop's (tested there).
use super::body::{Body, Shape, Walls};

/// Side of a cell (m): a few robots' diameters.
const CELL: f64 = 0.5;
/// Bodies above which scans walk the grid.
pub(super) const GRID_MIN_BODIES: usize = 24;
/// Slack (m) on every bound that rounding could move: a body is filed in
/// every cell within this of its bounding box, and a walk goes this far past
/// its limit.
const SLACK: f64 = 1e-6;

/// A body as a cell files it: what the beam test reads, in one place.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Item {
    pub(super) x: f64,
    pub(super) y: f64,
    /// A disc's radius squared (the test's `r * r`, the same bits); a square: −1.
    pub(super) rr: f64,
    /// Index of the body.
    pub(super) id: u32,
}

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
    items: Vec<Item>,
    /// Scratch: each filed body's cells (x from, x to, y from, y to) and item,
    /// then where the next body of each cell goes (kept, so a rebuild
    /// allocates nothing once the grid has its size).
    spans: Vec<([u32; 4], Item)>,
    fill: Vec<u32>,
    /// Whether it describes the bodies as they are now.
    pub(super) fresh: bool,
}

/// Where the walks of one scan start: the origin's cell and its edges.
#[derive(Clone, Copy, Debug)]
pub(super) struct Origin {
    x: f64,
    y: f64,
    cx: i64,
    cy: i64,
    /// The cell's edges (m): x low, x high, y low, y high.
    edges: [f64; 4],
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
        // Count (each body's cells found once), sum, place: compressed rows,
        // no per-cell vectors.
        self.spans.clear();
        for (j, b) in bodies.iter().enumerate() {
            if !b.enabled {
                continue;
            }
            let (cx0, cx1) = self.span(b.x, b.bound, self.x0, self.nx);
            let (cy0, cy1) = self.span(b.y, b.bound, self.y0, self.ny);
            for cy in cy0..=cy1 {
                for cx in cx0..=cx1 {
                    self.start[cy * self.nx + cx + 1] += 1;
                }
            }
            let rr = match b.shape {
                Shape::Disc(r) => r * r,
                Shape::Square(_) => -1.0,
            };
            let item = Item {
                x: b.x,
                y: b.y,
                rr,
                id: j as u32,
            };
            let span = [cx0, cx1, cy0, cy1].map(|c| c as u32);
            self.spans.push((span, item));
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items
            .resize(self.start[cells] as usize, Item::default());
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..cells]);
        for &([cx0, cx1, cy0, cy1], item) in &self.spans {
            for cy in cy0 as usize..=cy1 as usize {
                for cx in cx0 as usize..=cx1 as usize {
                    let at = &mut self.fill[cy * self.nx + cx];
                    self.items[*at as usize] = item;
                    *at += 1;
                }
            }
        }
        self.fresh = true;
    }

    /// The cells a body at `x` with bounding radius `r` touches on one axis.
    fn span(&self, x: f64, r: f64, origin: f64, n: usize) -> (usize, usize) {
        (
            cell(x - r - SLACK, origin, n) as usize,
            cell(x + r + SLACK, origin, n) as usize,
        )
    }

    /// The start of every walk from `(ox, oy)`: found once a scan.
    pub(super) fn origin(&self, (ox, oy): (f64, f64)) -> Origin {
        let (cx, cy) = (cell(ox, self.x0, self.nx), cell(oy, self.y0, self.ny));
        let edge = |origin: f64, c: i64| origin + c as f64 * CELL;
        Origin {
            x: ox,
            y: oy,
            cx,
            cy,
            edges: [
                edge(self.x0, cx),
                edge(self.x0, cx + 1),
                edge(self.y0, cy),
                edge(self.y0, cy + 1),
            ],
        }
    }

    /// Lower `t` (the beam's reading so far, from the walls) by `test(item, t)`
    /// for every body filed in the cells the beam `(dx, dy)` from `from`
    /// crosses, cell by cell, until the next cell starts past `t` or `range`:
    /// no body in it or beyond can be hit nearer.
    pub(super) fn walk(
        &self,
        from: &Origin,
        (dx, dy): (f64, f64),
        range: f64,
        t: &mut f64,
        mut test: impl FnMut(&Item, f64) -> f64,
    ) {
        // Distance along the beam to the next vertical and horizontal cell
        // boundary, and between boundaries (Amanatides & Woo's traversal); the
        // cell index steps by ±1 and ±nx with them.
        let nx = self.nx as i64;
        let axis = |o: f64, d: f64, lo: f64, hi: f64| -> (i64, f64, f64) {
            if d > 0.0 {
                (1, (hi - o) / d, CELL / d)
            } else if d < 0.0 {
                (-1, (lo - o) / d, -CELL / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let [xlo, xhi, ylo, yhi] = from.edges;
        let (sx, mut tx, ddx) = axis(from.x, dx, xlo, xhi);
        let (sy, mut ty, ddy) = axis(from.y, dy, ylo, yhi);
        let (mut cx, mut cy) = (from.cx, from.cy);
        let mut c = (cy * nx + cx) as usize;
        loop {
            for item in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                *t = test(item, *t);
            }
            let limit = t.min(range) + SLACK;
            // Step across the nearer boundary, unless it lies past the limit or
            // the grid's edge. (A negative index wraps to a huge one.)
            if tx <= ty {
                cx += sx;
                if tx > limit || cx as u64 >= self.nx as u64 {
                    return;
                }
                tx += ddx;
                c = (c as i64 + sx) as usize;
            } else {
                cy += sy;
                if ty > limit || cy as u64 >= self.ny as u64 {
                    return;
                }
                ty += ddy;
                c = (c as i64 + sy * nx) as usize;
            }
        }
    }
}

/// The cell of coordinate `v` on an axis from `origin` with `n` cells,
/// clamped into the grid. (`max` before the cast is `floor`'s result for every
/// v: the cast truncates, which only differs from `floor` below 0.)
fn cell(v: f64, origin: f64, n: usize) -> i64 {
    (((v - origin) / CELL).max(0.0) as i64).min(n as i64 - 1)
}
