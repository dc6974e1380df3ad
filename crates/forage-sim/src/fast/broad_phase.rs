//! The broad phase and the contact cache: each step, which pairs (body–body by
//! bounding circles, body–wall by reach) may touch, their manifolds made afresh
//! ([`super::contact`]) or recycled from the pair's last full update as rapier
//! does, prepared for the solver and warm-started from last step's impulses.
//!
//! Body pairs are found by sweep and prune along x (bodies kept sorted by the
//! low end of their bounding interval; an insertion sort, since they move little
//! between steps), and only the pairs found keep a state: O(n + pairs near) in
//! memory where the all-pairs loop kept n² slots of 400 B (4 MB a world at 100
//! robots, 400 MB at 1,000, each cleared every step); in instructions it is
//! within 2 % of that loop at 3 robots (callgrind, docs/PERFORMANCE.md). The
//! pairs are taken in the all-pairs loop's order, so the contacts, and every
//! result, are bit for bit what that loop gave.
use crate::config::WorldConfig;
use crate::geometry::wall_boxes;

use super::body::{wrap, Body, Shape, Walls};
use super::contact::{self, Manifold};
use super::solver::{approach, Contact};

/// rapier's `normalized_prediction_distance` × `length_unit` (m): contacts are
/// made this far apart (speculative), so approach within a step is limited.
const MARGIN: f64 = 0.002;
/// Contact recycling (rapier's default `contact_recycling = true`): a pair whose
/// relative pose moved less than this since its last full contact update
/// (`normalized_contact_recycle_distance` 0.05 × `length_unit` 0.1, in m) keeps
/// its contact points, normals and lever arms (frozen in world space), and only
/// its separations follow the bodies; a pair without contacts is kept empty while
/// it moved less than `MARGIN`.
const RECYCLE_DISTANCE: f64 = 0.005;
/// ... and while neither body turned more than acos(0.98) since (rapier's bound on
/// the world-frozen arms), in rad.
const RECYCLE_TURN: f64 = 0.200_334_842_323_119_7;
/// Candidates above which a counting sort orders them.
const COUNTING_SORT_FROM: usize = 64;
/// Wall ids follow the body ids in contact keys.
const WALL: u32 = 1 << 15;
/// Feature bit of a disc–square manifold generated square first (the solver's
/// `a` is then the pair's second body).
const FLIPPED: u32 = 1 << 16;

/// A contact point as its pair's last full update froze it (world frame unless
/// said otherwise).
#[derive(Clone, Copy, Debug, Default)]
struct Frozen {
    nx: f64,
    ny: f64,
    /// Lever arms from each body's centre at the freeze.
    rax: f64,
    ray: f64,
    rbx: f64,
    rby: f64,
    /// Each body's surface point at the freeze, from its centre (a wall's: world).
    sax: f64,
    say: f64,
    sbx: f64,
    sby: f64,
    feature: u32,
}

/// A pair's state at its last full contact update, for recycling.
#[derive(Clone, Copy, Debug, Default)]
struct PairState {
    valid: bool,
    n: usize,
    /// b's centre minus a's at the freeze, and both headings.
    dx: f64,
    dy: f64,
    tha: f64,
    thb: f64,
    /// Largest distance of a point of either shape's bounding box from its centre.
    extent: f64,
    pts: [Frozen; 4],
}

/// cos and sin of a small angle (|d| ≤ 0.2 rad) to ~1e-7: only for recycling.
#[inline]
fn small_rot(d: f64) -> (f64, f64) {
    let d2 = d * d;
    (
        1.0 - 0.5 * d2 * (1.0 - d2 / 12.0),
        d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0)),
    )
}

/// This step's contacts, last step's (for warm starting) and each pair's frozen
/// state, with the walls they are found against.
#[derive(Debug)]
pub(super) struct BroadPhase {
    walls: Walls,
    /// This step's contacts, in ascending key order.
    pub(super) contacts: Vec<Contact>,
    /// Last step's contacts, for warm starting.
    old: Vec<Contact>,
    /// This step's pairs (bodies or a body and a wall the broad phase found), by
    /// ascending [`gen_key`], with the state their contacts are recycled from.
    pairs: Vec<(u64, PairState)>,
    /// Last step's: a pair the broad phase did not find last step starts afresh.
    prev: Vec<(u64, PairState)>,
    /// Body indices sorted by the low end of their bounding interval on x.
    order: Vec<u32>,
    /// Each body's low end of its bounding interval on x this step, widened by the margin.
    low: Vec<f64>,
    /// The enabled bodies in `order`, as the sweep reads them (one contiguous
    /// array, not a body lookup per candidate).
    swept: Vec<Swept>,
    /// This step's body pairs (i < j) whose bounding circles overlap, sorted.
    candidates: Vec<(u32, u32)>,
    /// Scratch of the counting sort that orders many candidates (O(n + pairs),
    /// where a comparison sort was an eighth of a 100-robot step): where each
    /// body's pairs start, and the pairs in that order.
    first: Vec<u32>,
    sorted: Vec<(u32, u32)>,
    /// The wall boxes' centres and the distance of their corners from them.
    wall_centre: [(f64, f64); 4],
    wall_extent: [f64; 4],
    /// Restitution of new contacts (`physics.restitution`), which seeds them.
    restitution: f64,
}

impl Clone for BroadPhase {
    fn clone(&self) -> BroadPhase {
        BroadPhase {
            walls: self.walls,
            contacts: with_room(&self.contacts, self.contacts.capacity()),
            old: with_room(&self.old, self.old.capacity()),
            pairs: with_room(&self.pairs, self.pairs.capacity()),
            prev: with_room(&self.prev, self.prev.capacity()),
            order: self.order.clone(),
            low: self.low.clone(),
            swept: with_room(&self.swept, self.swept.capacity()),
            candidates: with_room(&self.candidates, self.candidates.capacity()),
            first: self.first.clone(),
            sorted: with_room(&self.sorted, self.sorted.capacity()),
            wall_centre: self.wall_centre,
            wall_extent: self.wall_extent,
            restitution: self.restitution,
        }
    }
}

impl BroadPhase {
    /// No bodies yet, the walls of `cfg.arena`.
    pub(super) fn new(cfg: &WorldConfig, walls: Walls) -> BroadPhase {
        BroadPhase {
            walls,
            contacts: Vec::new(),
            old: Vec::new(),
            pairs: Vec::new(),
            prev: Vec::new(),
            order: Vec::new(),
            low: Vec::new(),
            swept: Vec::new(),
            candidates: Vec::new(),
            first: Vec::new(),
            sorted: Vec::new(),
            wall_centre: {
                let w = wall_boxes(&cfg.arena);
                [0, 1, 2, 3].map(|k| (w[k].0, w[k].1))
            },
            wall_extent: wall_boxes(&cfg.arena).map(|w| w.2.hypot(w.3)),
            restitution: cfg.physics.restitution,
        }
    }

    /// Make room for `n` bodies, and forget every pair (their keys depend on
    /// the body count). Up to 16 bodies every pair fits, so the step never
    /// allocates; beyond, room for the pairs a crowd can have (non-overlapping
    /// bodies touch in a planar graph: < 3n pairs, plus ≤ 2 walls each), which
    /// a step grows only if bodies pile up past it.
    pub(super) fn resize(&mut self, n: usize) {
        let body_pairs = (n * n.saturating_sub(1) / 2).min(3 * n.max(40));
        let cap = 4 * (body_pairs + 2 * n) + 8;
        self.contacts
            .reserve(cap.saturating_sub(self.contacts.len()));
        self.old.reserve(cap.saturating_sub(self.old.len()));
        let pairs = body_pairs + 4 * n;
        for list in [&mut self.pairs, &mut self.prev] {
            list.clear();
            list.reserve(pairs);
        }
        self.candidates.clear();
        let room = (n * n.saturating_sub(1) / 2).min(8 * n.max(16));
        self.candidates.reserve(room);
        self.sorted.clear();
        self.sorted.reserve(room);
        self.first.clear();
        self.first.resize(n + 1, 0);
        self.order.clear();
        self.order.extend(0..n as u32);
        self.low.clear();
        self.low.resize(n, 0.0);
        self.swept.clear();
        self.swept.reserve(n);
    }

    /// Forget every pair's history: a teleported body's old contacts do not
    /// describe its new place.
    pub(super) fn forget(&mut self) {
        self.old.clear();
        self.pairs.clear();
    }

    /// This step's candidate body pairs: enabled bodies whose bounding
    /// intervals on x (widened by twice the margin: a superset of the exact
    /// test's pairs, whatever the rounding) overlap and whose bounding circles
    /// (plus the margin) then pass the exact test, sorted (i < j).
    fn sweep(&mut self, bodies: &[Body]) {
        for (low, b) in self.low.iter_mut().zip(bodies) {
            *low = b.x - (b.bound + MARGIN);
        }
        // Insertion sort: the bodies barely move between steps.
        let low = &self.low;
        let order = &mut self.order;
        for k in 1..order.len() {
            let mut m = k;
            while m > 0 && low[order[m - 1] as usize] > low[order[m] as usize] {
                order.swap(m - 1, m);
                m -= 1;
            }
        }
        self.swept.clear();
        for &i in order.iter() {
            let b = &bodies[i as usize];
            if b.enabled {
                self.swept.push(Swept {
                    low: low[i as usize],
                    high: b.x + (b.bound + MARGIN),
                    x: b.x,
                    y: b.y,
                    bound: b.bound,
                    id: i,
                });
            }
        }
        self.candidates.clear();
        for (k, p) in self.swept.iter().enumerate() {
            for q in &self.swept[k + 1..] {
                if q.low > p.high {
                    break;
                }
                // The exact test here, not after the sort: in a crowd only ~2 % of
                // the overlaps on x are pairs, and only those are sorted. The same
                // operations in index order as the all-pairs loop's test.
                let (a, b) = if p.id < q.id { (p, q) } else { (q, p) };
                let (dx, dy) = (b.x - a.x, b.y - a.y);
                let reach = (a.bound + MARGIN) + b.bound;
                if dx * dx + dy * dy <= reach * reach {
                    self.candidates.push((a.id, b.id));
                }
            }
        }
        if self.candidates.len() > COUNTING_SORT_FROM {
            self.counting_sort(bodies.len());
        } else {
            self.candidates.sort_unstable();
        }
    }

    /// Sort the candidates by a counting sort on the first body, then each
    /// body's few by the second: the order `sort_unstable` gives.
    fn counting_sort(&mut self, n: usize) {
        // (Sized by `resize`; kept right here too, cheaply, for safety.)
        self.first.resize(n + 1, 0);
        let first = &mut self.first;
        first.iter_mut().for_each(|f| *f = 0);
        for &(i, _) in &self.candidates {
            first[i as usize + 1] += 1;
        }
        for i in 0..n {
            first[i + 1] += first[i];
        }
        self.sorted.clear();
        self.sorted.resize(self.candidates.len(), (0, 0));
        for &(i, j) in &self.candidates {
            let at = &mut first[i as usize];
            self.sorted[*at as usize] = (i, j);
            *at += 1;
        }
        // `first[i]` is now where body i's pairs end, i.e. where i + 1's start.
        let mut lo = 0;
        for &hi in &first[..n] {
            let mine = &mut self.sorted[lo..hi as usize];
            if mine.len() > 1 {
                mine.sort_unstable();
            }
            lo = hi as usize;
        }
        std::mem::swap(&mut self.candidates, &mut self.sorted);
    }

    /// Find this step's contacts at the current poses; warm-start them from last
    /// step's by key. Keys ascend in generation order, so one merge pass matches.
    /// A pair that barely moved since its last full update reuses its frozen
    /// points ([`RECYCLE_DISTANCE`]), as the rapier engine does.
    pub(super) fn collide(&mut self, bodies: &[Body]) {
        std::mem::swap(&mut self.contacts, &mut self.old);
        self.contacts.clear();
        std::mem::swap(&mut self.pairs, &mut self.prev);
        self.pairs.clear();
        if self.order.len() != bodies.len() {
            self.resize(bodies.len());
        }
        self.sweep(bodies);
        let n = bodies.len();
        let mut cursor = Cursors::default();
        let mut manifold = Manifold::default();
        let Walls { hw, hh } = self.walls;
        let mut next = 0;
        for i in 0..n {
            let (xi, yi, reach_i, enabled) = {
                let b = &bodies[i];
                (b.x, b.y, b.bound + MARGIN, b.enabled)
            };
            if !enabled {
                continue;
            }
            // The broad phase: bodies whose bounding circles (plus the margin)
            // overlap (the sweep's pairs), walls the body's circle reaches (in the
            // walls' order: +y, −y, +x, −x). A pair outside it starts afresh.
            while let Some(&(a, j)) = self.candidates.get(next) {
                if a as usize != i {
                    break;
                }
                next += 1;
                self.pair_contacts(bodies, i, j as usize, &mut cursor, &mut manifold);
            }
            let near = [
                yi + reach_i > hh,
                reach_i - yi > hh,
                xi + reach_i > hw,
                reach_i - xi > hw,
            ];
            for (k, near) in near.into_iter().enumerate() {
                if near {
                    self.pair_contacts(bodies, i, n + k, &mut cursor, &mut manifold);
                }
            }
        }
    }

    /// Pair (i, j)'s contacts (j ≥ body count: wall j − n) this step, recycled or
    /// made afresh, warm-started from `self.old` (merged from `cursor` on: keys
    /// ascend) and appended to `self.contacts`.
    fn pair_contacts(
        &mut self,
        bodies: &[Body],
        i: usize,
        j: usize,
        cursor: &mut Cursors,
        manifold: &mut Manifold,
    ) {
        let n = bodies.len();
        // Last step's state of the pair, if the broad phase found it then (keys
        // ascend in both lists, so one merge pass finds them all).
        let key = gen_key(i, j, n);
        let prev = &self.prev;
        while cursor.prev < prev.len() && prev[cursor.prev].0 < key {
            cursor.prev += 1;
        }
        let st = match prev.get(cursor.prev) {
            Some(&(k, st)) if k == key => st,
            _ => PairState::default(),
        };
        self.pairs.push((key, st));
        let slot = self.pairs.len() - 1;
        let (a, b, _) = self.pair_ids(i, j, n, slot);
        if !self.recyclable(bodies, a, b, slot) {
            self.full_update(bodies, i, j, n, slot, manifold);
        }
        let (a, b, pair) = self.pair_ids(i, j, n, slot);
        let cursor = &mut cursor.old;
        for k in 0..self.pairs[slot].1.n {
            let st = &self.pairs[slot].1;
            let f = &st.pts[k];
            let key = pair | f.feature as u64;
            let mut c = prepare_frozen(bodies, a, b, f, st);
            c.key = key;
            let old = &self.old;
            while *cursor < old.len() && old[*cursor].key < key {
                *cursor += 1;
            }
            if *cursor < old.len() && old[*cursor].key == key {
                c.normal_impulse = old[*cursor].normal_impulse;
                c.tangent_impulse = old[*cursor].tangent_impulse;
            } else if self.restitution > 0.0 {
                c.restitution_seed = self.restitution * approach(bodies, &c).min(0.0);
            }
            self.contacts.push(c);
        }
    }

    /// The solver's body order of pair (i, j) (the manifold's, kept while
    /// recycled) and the pair's key prefix.
    fn pair_ids(&self, i: usize, j: usize, n: usize, slot: usize) -> (u32, u32, u64) {
        let hi = if j < n {
            j as u64
        } else {
            (WALL as usize + j - n) as u64
        };
        let pair = ((i as u64) << 48) | (hi << 32);
        let b = if j < n {
            j as u32
        } else {
            WALL + (j - n) as u32
        };
        // A flipped disc–square manifold has the square first.
        let st = &self.pairs[slot].1;
        if st.valid && st.n > 0 && st.pts[0].feature & FLIPPED != 0 {
            (b, i as u32, pair)
        } else {
            (i as u32, b, pair)
        }
    }

    /// Pose of body `k` (a wall: its box's centre, heading 0).
    fn centre(&self, bodies: &[Body], k: u32) -> (f64, f64, f64) {
        if k >= WALL {
            let (x, y) = self.wall_centre[(k - WALL) as usize];
            (x, y, 0.0)
        } else {
            let b = &bodies[k as usize];
            (b.x, b.y, b.th)
        }
    }

    /// Whether the pair moved little enough since its freeze to reuse it
    /// (rapier's `relative_pose_drift` and rotation bound).
    fn recyclable(&self, bodies: &[Body], a: u32, b: u32, slot: usize) -> bool {
        let st = &self.pairs[slot].1;
        if !st.valid {
            return false;
        }
        let (xa, ya, tha) = self.centre(bodies, a);
        let (xb, yb, thb) = self.centre(bodies, b);
        let (da, db) = (wrap(tha - st.tha), wrap(thb - st.thb));
        if da.abs() >= RECYCLE_TURN || db.abs() >= RECYCLE_TURN {
            return false;
        }
        // b's centre in a's frame now against at the freeze: |R(−Δa)·d − d₀|.
        let (c, s) = small_rot(da);
        let (dx, dy) = (xb - xa, yb - ya);
        let (ex, ey) = (c * dx + s * dy - st.dx, -s * dx + c * dy - st.dy);
        let turn = db - da;
        let chord = (turn - turn * turn * turn / 24.0).abs() * st.extent;
        let limit = if st.n > 0 { RECYCLE_DISTANCE } else { MARGIN };
        (ex * ex + ey * ey).sqrt() + chord <= limit
    }

    /// Compute pair (i, j)'s manifold afresh and freeze it into its slot.
    fn full_update(
        &mut self,
        bodies: &[Body],
        i: usize,
        j: usize,
        n: usize,
        slot: usize,
        m: &mut Manifold,
    ) {
        m.n = 0;
        m.flipped = false;
        let (a, b) = if j < n {
            contact::body_body(&bodies[i], &bodies[j], MARGIN, m);
            if m.flipped {
                (j as u32, i as u32)
            } else {
                (i as u32, j as u32)
            }
        } else {
            contact::body_wall(&bodies[i], &self.walls, j - n, MARGIN, m);
            (i as u32, WALL + (j - n) as u32)
        };
        let extent = |k: u32| match k {
            k if k >= WALL => self.wall_extent[(k - WALL) as usize],
            k => match bodies[k as usize].shape {
                Shape::Disc(r) | Shape::Square(r) => r * std::f64::consts::SQRT_2,
            },
        };
        let (xa, ya, tha) = self.centre(bodies, a);
        let (xb, yb, thb) = self.centre(bodies, b);
        let mut st = PairState {
            valid: true,
            n: m.n,
            dx: xb - xa,
            dy: yb - ya,
            tha,
            thb,
            extent: extent(a).max(extent(b)),
            pts: [Frozen::default(); 4],
        };
        let static_b = b >= WALL;
        for (f, p) in st.pts.iter_mut().zip(&m.pts[..m.n]) {
            let h = 0.5 * p.sep;
            *f = Frozen {
                nx: p.nx,
                ny: p.ny,
                rax: p.px - xa,
                ray: p.py - ya,
                rbx: if static_b { 0.0 } else { p.px - xb },
                rby: if static_b { 0.0 } else { p.py - yb },
                sax: p.px - h * p.nx - xa,
                say: p.py - h * p.ny - ya,
                sbx: p.px + h * p.nx - if static_b { 0.0 } else { xb },
                sby: p.py + h * p.ny - if static_b { 0.0 } else { yb },
                feature: p.feature | if m.flipped { FLIPPED } else { 0 },
            };
        }
        self.pairs[slot].1 = st;
    }
}

/// A body as the sweep reads it: its bounding interval on x (widened by the
/// margin) and its bounding circle.
#[derive(Clone, Copy, Debug, Default)]
struct Swept {
    low: f64,
    high: f64,
    x: f64,
    y: f64,
    bound: f64,
    id: u32,
}

/// Where the merge passes of one step stand: in last step's contacts (warm
/// starting) and in last step's pairs (recycling).
#[derive(Default)]
struct Cursors {
    old: usize,
    prev: usize,
}

/// Pair (i, j)'s place in the all-pairs loop's order (j ≥ the body count `n`:
/// wall j − n, taken after body i's body pairs): the order the pairs' states
/// are kept in.
fn gen_key(i: usize, j: usize, n: usize) -> u64 {
    (i * (n + 4) + j) as u64
}

/// A copy of `v` with room for `capacity` items, so a reset world (a clone)
/// does not allocate while its contacts and pairs appear again.
fn with_room<T: Clone>(v: &[T], capacity: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(capacity.max(v.len()));
    out.extend_from_slice(v);
    out
}

/// A frozen point prepared for the solver at the current poses: the frozen
/// normal and arms, the separation of the two frozen surface points now.
fn prepare_frozen(bodies: &[Body], a: u32, b: u32, f: &Frozen, st: &PairState) -> Contact {
    let ba = &bodies[a as usize];
    // The surface points ride their bodies (turned by the heading change since
    // the freeze); the normal and the arms stay as frozen.
    let (c, s) = small_rot(wrap(ba.th - st.tha));
    let pa = (ba.x + c * f.sax - s * f.say, ba.y + s * f.sax + c * f.say);
    let pb = if b >= WALL {
        (f.sbx, f.sby)
    } else {
        let bb = &bodies[b as usize];
        let (c, s) = small_rot(wrap(bb.th - st.thb));
        (bb.x + c * f.sbx - s * f.sby, bb.y + s * f.sbx + c * f.sby)
    };
    let sep = (pb.0 - pa.0) * f.nx + (pb.1 - pa.1) * f.ny;
    let (nx, ny) = (f.nx, f.ny);
    let (mut mb, mut ib) = (0.0, 0.0);
    let is_static = b >= WALL;
    if !is_static {
        let bb = &bodies[b as usize];
        (mb, ib) = (bb.inv_m, bb.inv_i);
    }
    let (rax, ray, rbx, rby) = (f.rax, f.ray, f.rbx, f.rby);
    let rna = rax * ny - ray * nx;
    let rnb = rbx * ny - rby * nx;
    let kn = ba.inv_m + mb + ba.inv_i * rna * rna + ib * rnb * rnb;
    let (tx, ty) = (ny, -nx);
    let rta = rax * ty - ray * tx;
    let rtb = rbx * ty - rby * tx;
    let kt = ba.inv_m + mb + ba.inv_i * rta * rta + ib * rtb * rtb;
    Contact {
        key: 0,
        a,
        b,
        nx,
        ny,
        rax,
        ray,
        rbx,
        rby,
        base: sep - ((rbx - rax) * nx + (rby - ray) * ny),
        normal_mass: if kn > 0.0 { 1.0 / kn } else { 0.0 },
        tangent_mass: if kt > 0.0 { 1.0 / kt } else { 0.0 },
        normal_impulse: 0.0,
        tangent_impulse: 0.0,
        max_normal_impulse: 0.0,
        restitution_seed: 0.0,
        is_static,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose;
    use rand::{RngExt, SeedableRng};

    /// The sweep finds every pair the all-pairs bounding-circle test does (and
    /// the contacts' pairs are exactly those), at every swarm size, with
    /// disabled bodies and bodies moved between steps.
    #[test]
    fn the_sweep_finds_every_pair_the_all_pairs_test_does() {
        let cfg = WorldConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for n in [1, 2, 3, 10, 40, 150] {
            let walls = Walls { hw: 2.5, hh: 2.5 };
            let mut bp = BroadPhase::new(&cfg, walls);
            bp.resize(n);
            let mut bodies: Vec<Body> = (0..n)
                .map(|k| {
                    let pose = Pose::new(
                        rng.random_range(-2.4..2.4),
                        rng.random_range(-2.4..2.4),
                        0.3,
                    );
                    if k % 7 == 3 {
                        Body::new(
                            pose,
                            Shape::Square(0.1),
                            1.0,
                            0.01,
                            0.1 * std::f64::consts::SQRT_2,
                        )
                    } else {
                        Body::new(pose, Shape::Disc(0.1), 0.65, 0.003, 0.1)
                    }
                })
                .collect();
            for step in 0..6 {
                for (k, b) in bodies.iter_mut().enumerate() {
                    b.enabled = (k + step) % 11 != 0;
                    b.x = (b.x + rng.random_range(-0.15..0.15)).clamp(-2.4, 2.4);
                    b.y = (b.y + rng.random_range(-0.15..0.15)).clamp(-2.4, 2.4);
                }
                bp.sweep(&bodies);
                let mut expected = Vec::new();
                for i in 0..n {
                    for j in i + 1..n {
                        let (a, b) = (&bodies[i], &bodies[j]);
                        let reach = a.bound + MARGIN + b.bound;
                        let (dx, dy) = (b.x - a.x, b.y - a.y);
                        if a.enabled && b.enabled && dx * dx + dy * dy <= reach * reach {
                            expected.push((i as u32, j as u32));
                        }
                    }
                }
                assert!(bp.candidates.windows(2).all(|w| w[0] < w[1]), "sorted");
                for p in &expected {
                    assert!(
                        bp.candidates.binary_search(p).is_ok(),
                        "n = {n}: {p:?} missed"
                    );
                }
                bp.collide(&bodies);
                let mut found: Vec<(u32, u32)> = bp
                    .pairs
                    .iter()
                    .map(|&(key, _)| ((key / (n as u64 + 4)) as u32, (key % (n as u64 + 4)) as u32))
                    .filter(|&(_, j)| (j as usize) < n)
                    .collect();
                found.dedup();
                assert_eq!(found, expected, "n = {n}, step {step}");
            }
        }
    }
}
