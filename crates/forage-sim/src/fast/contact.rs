//! Contact generation (the narrow phase): manifolds for disc–disc, disc–square, square–square and
//! disc/square–wall, at the bodies' poses at the start of a step.
//!
//! Each point carries the normal (from body `a` to body `b`), the world contact
//! point (midway between the two surfaces), the separation (negative when the
//! bodies overlap) and a feature id that names the same geometric contact from one
//! step to the next, so its impulses can warm-start the solver.
use super::body::{Body, Shape, Walls};

/// One contact point before the solver prepares it.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Point {
    pub nx: f64,
    pub ny: f64,
    pub px: f64,
    pub py: f64,
    pub sep: f64,
    pub feature: u32,
}

impl Point {
    /// The point `d` along the normal `(nx, ny)` from `(x, y)`: the contacts whose
    /// point is offset from a centre or a corner along the normal alone.
    fn along((x, y): (f64, f64), (nx, ny): (f64, f64), d: f64, sep: f64, feature: u32) -> Point {
        Point {
            nx,
            ny,
            px: x + d * nx,
            py: y + d * ny,
            sep,
            feature,
        }
    }
}

/// Up to four points of one pair (a square on a wall corner has two).
#[derive(Default)]
pub(super) struct Manifold {
    pub n: usize,
    pub pts: [Point; 4],
    /// The manifold's normal points from the second body to the first: the caller
    /// swaps `a` and `b`.
    pub flipped: bool,
}

impl Manifold {
    fn push(&mut self, p: Point) {
        // Features in ascending order, so warm starting can merge old and new lists.
        let mut i = self.n;
        while i > 0 && self.pts[i - 1].feature > p.feature {
            self.pts[i] = self.pts[i - 1];
            i -= 1;
        }
        self.pts[i] = p;
        self.n += 1;
    }
}

/// Outward normal (from the body towards the wall) and face offset of wall `k`.
fn wall_plane(w: &Walls, k: usize) -> (f64, f64, f64) {
    match k {
        0 => (0.0, 1.0, w.hh),
        1 => (0.0, -1.0, w.hh),
        2 => (1.0, 0.0, w.hw),
        _ => (-1.0, 0.0, w.hw),
    }
}

/// Contacts of body `a` with wall `k` (normal from the body into the wall).
pub(super) fn body_wall(a: &Body, w: &Walls, k: usize, margin: f64, m: &mut Manifold) {
    let (nx, ny, off) = wall_plane(w, k);
    let centre = a.x * nx + a.y * ny;
    match a.shape {
        Shape::Disc(r) => {
            let sep = off - centre - r;
            if sep < margin {
                // Midway between the disc's surface and the wall face.
                let d = r + 0.5 * sep;
                m.push(Point::along((a.x, a.y), (nx, ny), d, sep, 0));
            }
        }
        Shape::Square(h) => {
            if off - centre - h * std::f64::consts::SQRT_2 >= margin {
                return;
            }
            for (i, (cx, cy)) in corners(a, h).into_iter().enumerate() {
                let sep = off - (cx * nx + cy * ny);
                if sep < margin {
                    m.push(Point::along((cx, cy), (nx, ny), 0.5 * sep, sep, i as u32));
                }
            }
        }
    }
}

/// A square's corners in the world frame, counter-clockwise from (+h, +h).
fn corners(a: &Body, h: f64) -> [(f64, f64); 4] {
    let (c, s) = (a.c, a.s);
    let mut out = [(0.0, 0.0); 4];
    for (i, (lx, ly)) in [(h, h), (-h, h), (-h, -h), (h, -h)].into_iter().enumerate() {
        out[i] = (a.x + c * lx - s * ly, a.y + s * lx + c * ly);
    }
    out
}

/// Contacts between two bodies; `m.flipped` says the normal runs from `b` to `a`.
pub(super) fn body_body(a: &Body, b: &Body, margin: f64, m: &mut Manifold) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let reach = a.bound + b.bound + margin;
    if dx * dx + dy * dy > reach * reach {
        return;
    }
    match (a.shape, b.shape) {
        (Shape::Disc(ra), Shape::Disc(rb)) => disc_disc(a, ra, b, rb, margin, m),
        (Shape::Square(h), Shape::Disc(r)) => square_disc(a, h, b, r, margin, m),
        (Shape::Disc(r), Shape::Square(h)) => {
            square_disc(b, h, a, r, margin, m);
            m.flipped = true;
        }
        (Shape::Square(ha), Shape::Square(hb)) => square_square(a, ha, b, hb, margin, m),
    }
}

fn disc_disc(a: &Body, ra: f64, b: &Body, rb: f64, margin: f64, m: &mut Manifold) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let d = (dx * dx + dy * dy).sqrt();
    let sep = d - ra - rb;
    if sep >= margin {
        return;
    }
    let (nx, ny) = if d > 1e-12 {
        (dx / d, dy / d)
    } else {
        (1.0, 0.0)
    };
    let k = ra + 0.5 * sep;
    m.push(Point::along((a.x, a.y), (nx, ny), k, sep, 0));
}

/// Square `a` (half side `h`) against disc `b` (radius `r`): normal from the square.
fn square_disc(a: &Body, h: f64, b: &Body, r: f64, margin: f64, m: &mut Manifold) {
    let (c, s) = (a.c, a.s);
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    // The disc's centre in the square's frame.
    let (qx, qy) = (c * dx + s * dy, -s * dx + c * dy);
    let (cx, cy) = (qx.clamp(-h, h), qy.clamp(-h, h));
    let (lnx, lny, sep, fx, fy);
    if cx != qx || cy != qy {
        let (ex, ey) = (qx - cx, qy - cy);
        let d = (ex * ex + ey * ey).sqrt();
        sep = d - r;
        if sep >= margin {
            return;
        }
        (lnx, lny) = (ex / d, ey / d);
        (fx, fy) = (cx, cy);
    } else {
        // Centre inside the square: push out through the nearest face.
        let (px, py) = (h - qx.abs(), h - qy.abs());
        if px < py {
            (lnx, lny) = (qx.signum(), 0.0);
            (fx, fy) = (h * qx.signum(), qy);
            sep = -px - r;
        } else {
            (lnx, lny) = (0.0, qy.signum());
            (fx, fy) = (qx, h * qy.signum());
            sep = -py - r;
        }
    }
    // Midway between the square's surface point and the disc's.
    let (mx, my) = (fx + 0.5 * sep * lnx, fy + 0.5 * sep * lny);
    m.push(Point {
        nx: c * lnx - s * lny,
        ny: s * lnx + c * lny,
        px: a.x + c * mx - s * my,
        py: a.y + s * mx + c * my,
        sep,
        feature: 0,
    });
}

/// Face `f` of a square (0: +x, 1: +y, 2: −x, 3: −y of its frame) as a world normal.
fn face_normal(b: &Body, f: usize) -> (f64, f64) {
    let (c, s) = (b.c, b.s);
    match f {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// Largest separation of square `q` (half `hq`) from square `p`'s faces (half `hp`):
/// (separation, face of `p`).
fn max_face_separation(p: &Body, hp: f64, q: &Body, hq: f64) -> (f64, usize) {
    let (dx, dy) = (q.x - p.x, q.y - p.y);
    let mut best = (f64::NEG_INFINITY, 0);
    for f in 0..4 {
        let (nx, ny) = face_normal(p, f);
        // q's support point against the normal, measured from p's face.
        let ext = hq * ((nx * q.c + ny * q.s).abs() + (-nx * q.s + ny * q.c).abs());
        let sep = dx * nx + dy * ny - ext - hp;
        if sep > best.0 {
            best = (sep, f);
        }
    }
    best
}

/// Two squares: the reference face is the one of largest separation (`a`'s unless
/// `b`'s is clearly larger), the incident face the other square's face most
/// opposed to it, clipped to the reference face's extent (Sutherland–Hodgman on
/// one edge, as in Box2D's polygon collider).
fn square_square(a: &Body, ha: f64, b: &Body, hb: f64, margin: f64, m: &mut Manifold) {
    let (sa, fa) = max_face_separation(a, ha, b, hb);
    if sa >= margin {
        return;
    }
    let (sb, fb) = max_face_separation(b, hb, a, ha);
    if sb >= margin {
        return;
    }
    let flip = sb > sa + 1e-6;
    let (rf, hr, inc, hi, face) = if flip {
        (b, hb, a, ha, fb)
    } else {
        (a, ha, b, hb, fa)
    };
    let (nx, ny) = face_normal(rf, face);
    let (tx, ty) = (-ny, nx);
    // The incident face: the most anti-parallel of the other square's four.
    let mut fi = 0;
    let mut most = f64::INFINITY;
    for f in 0..4 {
        let (ix, iy) = face_normal(inc, f);
        let d = ix * nx + iy * ny;
        if d < most {
            most = d;
            fi = f;
        }
    }
    let (inx, iny) = face_normal(inc, fi);
    let (itx, ity) = (-iny, inx);
    let (ox, oy) = (inc.x + hi * inx, inc.y + hi * iny);
    let v = [
        (ox - hi * itx, oy - hi * ity),
        (ox + hi * itx, oy + hi * ity),
    ];
    // Both vertices in the reference face's frame: u along the face, w off it.
    let (cx, cy) = (rf.x + hr * nx, rf.y + hr * ny);
    let mut pts = [(0.0, 0.0); 2];
    for (i, (x, y)) in v.into_iter().enumerate() {
        let (rx, ry) = (x - cx, y - cy);
        pts[i] = (rx * tx + ry * ty, rx * nx + ry * ny);
    }
    // Clip the segment to u ∈ [−hr, hr].
    let clip = |pts: &mut [(f64, f64); 2], lo: bool| -> bool {
        let side = |p: (f64, f64)| if lo { p.0 + hr } else { hr - p.0 };
        let (d0, d1) = (side(pts[0]), side(pts[1]));
        if d0 < 0.0 && d1 < 0.0 {
            return false;
        }
        if d0 < 0.0 || d1 < 0.0 {
            let t = d0 / (d0 - d1);
            let p = (
                pts[0].0 + t * (pts[1].0 - pts[0].0),
                pts[0].1 + t * (pts[1].1 - pts[0].1),
            );
            if d0 < 0.0 {
                pts[0] = p;
            } else {
                pts[1] = p;
            }
        }
        true
    };
    if !clip(&mut pts, true) || !clip(&mut pts, false) {
        return;
    }
    let (snx, sny) = if flip { (-nx, -ny) } else { (nx, ny) };
    for (i, (u, w)) in pts.into_iter().enumerate() {
        if w >= margin {
            continue;
        }
        // Midway between the incident point and its projection on the face.
        let (pu, pw) = (u, 0.5 * w);
        m.push(Point {
            nx: snx,
            ny: sny,
            px: cx + pu * tx + pw * nx,
            py: cy + pu * ty + pw * ny,
            sep: w,
            feature: ((flip as u32) << 8) | ((face as u32) << 4) | ((fi as u32) << 2) | i as u32,
        });
    }
}
