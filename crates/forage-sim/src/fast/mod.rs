//! The fast engine: rigid-body physics and ray casts specialised for this scene
//! (discs, oriented squares, four static walls), with the same model as the
//! rapier engine.
//!
//! *Why hand-written:* rapier2d is general (broad phase, islands, sleeping, handles,
//! a query pipeline) and pays for it on a scene of four bodies: 4.8 µs per physics
//! step for 3 robots + 1 box + 4 walls and ~280 ns per LiDAR ray, 89 % of an
//! episode (docs/PERFORMANCE.md, 2026-12-13). Here a step is a few hundred ns and a
//! ray a few ns: every pair is tested directly and every shape is analytic.
//!
//! The solver follows rapier 0.36's (itself Box2D v3's "soft step"): per step,
//! contacts are found once at the start ([`contact`]) and warm-started from the
//! previous step's impulses by feature id; then `physics.solver_iterations`
//! substeps each integrate the velocities (the explicit forces set by
//! [`crate::World`]), apply the warm start, solve the contacts with a soft
//! (spring–damper) bias, integrate the positions and relax without bias; after the
//! substeps a restitution pass. Bodies that no contact touches in a step take the
//! substeps' motion in closed form instead (the same symplectic Euler, summed). The softness, the largest corrective speed and the
//! speculative margin are rapier's defaults at `length_unit = 0.1` (what the rapier
//! engine runs with): contacts 30 Hz (60 Hz against walls), damping ratio 10, at
//! most 0.3 m/s of push-out, contacts from 2 mm apart. Friction is Coulomb, solved
//! in the relax pass only (rapier's `friction_in_bias_pass = false`),
//! `physics.contact_friction` for every pair (rapier averages two equal
//! coefficients); restitution `physics.restitution`, for new contacts only (as
//! rapier does). Everything is f64 (rapier: f32); no allocation once the contact
//! lists have grown to the scene; one thread, a fixed order: deterministic.
pub(crate) mod contact;
pub(crate) mod lidar;
mod trig;

pub(crate) use trig::sin_cos;

use crate::config::WorldConfig;
use crate::world::Pose;
use contact::{Manifold, Walls};

/// Contact softness (rapier's defaults): natural frequency (Hz), damping ratio.
const CONTACT_HZ: f64 = 30.0;
const STATIC_CONTACT_HZ: f64 = 60.0;
const CONTACT_DAMPING: f64 = 10.0;
/// rapier's `normalized_max_corrective_velocity` × `length_unit` (m/s).
const MAX_CORRECTIVE_VELOCITY: f64 = 0.3;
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
/// Beams a scan handles: the 13 that `WorldConfig::validate` requires, so the
/// scan's loops have a fixed length the compiler unrolls (measured: fewer
/// instructions than 16 padded lanes); a longer `out` keeps its tail.
const MAX_BEAMS: usize = crate::config::N_BEAMS;
/// Wall ids follow the body ids in contact keys.
const WALL: u32 = 1 << 15;
/// Feature bit of a disc–square manifold generated square first (the solver's
/// `a` is then the pair's second body).
const FLIPPED: u32 = 1 << 16;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Shape {
    /// Radius (m).
    Disc(f64),
    /// Half side (m).
    Square(f64),
}

/// One rigid body, its forces for this step and the solver's scratch.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Body {
    pub x: f64,
    pub y: f64,
    /// Heading (rad), kept in (−π, π].
    pub th: f64,
    /// cos θ, sin θ at the start of the step; kept for squares only (discs need
    /// no orientation in contacts, and a scan computes its own).
    pub c: f64,
    pub s: f64,
    pub vx: f64,
    pub vy: f64,
    pub w: f64,
    inv_m: f64,
    inv_i: f64,
    pub shape: Shape,
    /// Radius of the bounding circle (m).
    pub bound: f64,
    pub enabled: bool,
    /// In at least one contact this step (solved by substeps; else integrated in
    /// closed form).
    touched: bool,
    fx: f64,
    fy: f64,
    torque: f64,
    /// Pose at the start of the step, and the rotation since (cos, sin), for the
    /// separations inside the substeps.
    x0: f64,
    y0: f64,
    th0: f64,
    qc: f64,
    qs: f64,
}

/// A contact point prepared for the solver.
#[derive(Clone, Copy, Debug, Default)]
struct Contact {
    key: u64,
    a: u32,
    /// `WALL` and above: a wall (static).
    b: u32,
    nx: f64,
    ny: f64,
    /// Anchors from each centre at the start of the step.
    rax: f64,
    ray: f64,
    rbx: f64,
    rby: f64,
    /// Separation minus the anchors' offset along the normal, so the current
    /// separation is `base + n·((dp_b + R rb) − (dp_a + R ra))`.
    base: f64,
    normal_mass: f64,
    tangent_mass: f64,
    normal_impulse: f64,
    tangent_impulse: f64,
    max_normal_impulse: f64,
    /// restitution × approach speed for a new bouncy contact (else 0).
    restitution_seed: f64,
    is_static: bool,
}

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

/// Spring–damper softness for a substep `h` (Box2D v3's `b2MakeSoft`; rapier's
/// `erp_inv_dt` and `cfm_factor` are the same numbers).
#[derive(Clone, Copy, Debug)]
struct Soft {
    bias_rate: f64,
    mass_scale: f64,
    impulse_scale: f64,
}

impl Soft {
    fn new(hz: f64, zeta: f64, h: f64) -> Soft {
        let omega = std::f64::consts::TAU * hz;
        let a1 = 2.0 * zeta + h * omega;
        let a2 = h * omega * a1;
        let a3 = 1.0 / (1.0 + a2);
        Soft {
            bias_rate: omega / a1,
            mass_scale: a2 * a3,
            impulse_scale: a3,
        }
    }
}

/// The specialised world: bodies in insertion order (robots and boxes mixed).
#[derive(Debug)]
pub(crate) struct FastWorld {
    bodies: Vec<Body>,
    robots: Vec<u32>,
    boxes: Vec<u32>,
    walls: Walls,
    contacts: Vec<Contact>,
    /// Last step's contacts, for warm starting.
    old: Vec<Contact>,
    /// Per pair (`i·N + j` for bodies, `N² + 4i + k` for walls, N = `PAIR_BODIES`):
    /// the state its contacts are recycled from.
    pairs: Vec<PairState>,
    /// The wall boxes' centres and the distance of their corners from them.
    wall_centre: [(f64, f64); 4],
    wall_extent: [f64; 4],
    /// Beam directions (cos, sin) relative to the heading.
    beams: Vec<(f64, f64)>,
    /// The same in [`MAX_BEAMS`] lanes (the last beam repeated past the end of a
    /// shorter, unvalidated list).
    beam_lanes: [(f64, f64); MAX_BEAMS],
    dt: f64,
    substeps: usize,
    friction: f64,
    restitution: f64,
    soft: Soft,
    soft_static: Soft,
}

impl Clone for FastWorld {
    fn clone(&self) -> FastWorld {
        // Keep the contact lists' capacity, so a reset episode does not allocate
        // while its contacts appear.
        let mut contacts = Vec::with_capacity(self.contacts.capacity());
        contacts.extend_from_slice(&self.contacts);
        let mut old = Vec::with_capacity(self.old.capacity());
        old.extend_from_slice(&self.old);
        FastWorld {
            bodies: self.bodies.clone(),
            robots: self.robots.clone(),
            boxes: self.boxes.clone(),
            walls: self.walls,
            contacts,
            old,
            pairs: self.pairs.clone(),
            wall_centre: self.wall_centre,
            wall_extent: self.wall_extent,
            beams: self.beams.clone(),
            beam_lanes: self.beam_lanes,
            dt: self.dt,
            substeps: self.substeps,
            friction: self.friction,
            restitution: self.restitution,
            soft: self.soft,
            soft_static: self.soft_static,
        }
    }
}

/// An angle in (−π, π], like rapier's `Rotation::angle`.
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > PI || a <= -PI {
        let w = a - TAU * (a / TAU).round();
        if w <= -PI {
            w + TAU
        } else {
            w
        }
    } else {
        a
    }
}

impl FastWorld {
    /// Walls only.
    pub(crate) fn new(cfg: &WorldConfig) -> FastWorld {
        let beams: Vec<(f64, f64)> = crate::lidar::beam_offsets(&cfg.lidar)
            .iter()
            .map(|a| (a.cos(), a.sin()))
            .collect();
        let mut beam_lanes = [(1.0, 0.0); MAX_BEAMS];
        for (k, lane) in beam_lanes.iter_mut().enumerate() {
            if let Some(&d) = beams.get(k).or(beams.last()) {
                *lane = d;
            }
        }
        let substeps = cfg.physics.solver_iterations.max(1);
        let h = cfg.physics.dt / substeps as f64;
        FastWorld {
            bodies: Vec::new(),
            robots: Vec::new(),
            boxes: Vec::new(),
            walls: Walls {
                hw: cfg.arena.width / 2.0,
                hh: cfg.arena.height / 2.0,
            },
            contacts: Vec::new(),
            old: Vec::new(),
            pairs: Vec::new(),
            wall_centre: {
                let w = crate::world::wall_boxes(cfg);
                [0, 1, 2, 3].map(|k| (w[k].0, w[k].1))
            },
            wall_extent: crate::world::wall_boxes(cfg).map(|w| w.2.hypot(w.3)),
            beams,
            beam_lanes,
            dt: cfg.physics.dt,
            substeps,
            friction: cfg.physics.contact_friction,
            restitution: cfg.physics.restitution,
            soft: Soft::new(CONTACT_HZ, CONTACT_DAMPING, h),
            soft_static: Soft::new(STATIC_CONTACT_HZ, CONTACT_DAMPING, h),
        }
    }

    fn add(&mut self, pose: Pose, shape: Shape, mass: f64, inertia: f64, bound: f64) -> u32 {
        let th = wrap(pose.theta);
        let (s, c) = sin_cos(th);
        self.bodies.push(Body {
            x: pose.x,
            y: pose.y,
            th,
            c,
            s,
            vx: 0.0,
            vy: 0.0,
            w: 0.0,
            inv_m: 1.0 / mass,
            inv_i: 1.0 / inertia,
            shape,
            bound,
            enabled: true,
            touched: false,
            fx: 0.0,
            fy: 0.0,
            torque: 0.0,
            x0: pose.x,
            y0: pose.y,
            th0: th,
            qc: 1.0,
            qs: 0.0,
        });
        // Room for every pair's contacts: the step never allocates.
        let n = self.bodies.len();
        let cap = 4 * (n * (n - 1) / 2 + 2 * n) + 8;
        self.contacts
            .reserve(cap.saturating_sub(self.contacts.len()));
        self.old.reserve(cap.saturating_sub(self.old.len()));
        // Pair slots are laid out for this body count: start them all afresh.
        self.pairs.clear();
        self.pairs.resize(n * n + 4 * n, PairState::default());
        (n - 1) as u32
    }

    pub(crate) fn add_robot(&mut self, pose: Pose, radius: f64, mass: f64) {
        let i = self.add(
            pose,
            Shape::Disc(radius),
            mass,
            0.5 * mass * radius * radius,
            radius,
        );
        self.robots.push(i);
    }

    pub(crate) fn add_box(&mut self, pose: Pose, size: f64, mass: f64) {
        let h = size / 2.0;
        let i = self.add(
            pose,
            Shape::Square(h),
            mass,
            mass * size * size / 6.0,
            h * std::f64::consts::SQRT_2,
        );
        self.boxes.push(i);
    }

    fn teleport(&mut self, i: u32, pose: Pose) {
        let b = &mut self.bodies[i as usize];
        b.x = pose.x;
        b.y = pose.y;
        b.th = wrap(pose.theta);
        (b.s, b.c) = sin_cos(b.th);
        b.vx = 0.0;
        b.vy = 0.0;
        b.w = 0.0;
        // The contacts of the old place do not describe the new one.
        self.old.clear();
        self.pairs.iter_mut().for_each(|p| p.valid = false);
    }

    pub(crate) fn set_robot_pose(&mut self, i: usize, pose: Pose) {
        self.teleport(self.robots[i], pose);
    }

    pub(crate) fn set_box_pose(&mut self, k: usize, pose: Pose) {
        self.teleport(self.boxes[k], pose);
    }

    fn state(&self, i: u32) -> Option<(f64, f64, f64, f64)> {
        let b = &self.bodies[i as usize];
        Some((b.vx, b.vy, b.w, b.th))
    }

    pub(crate) fn robot_state(&self, i: usize) -> Option<(f64, f64, f64, f64)> {
        self.state(self.robots[i])
    }

    pub(crate) fn box_state(&self, k: usize) -> Option<(f64, f64, f64, f64)> {
        self.state(self.boxes[k])
    }

    fn set_force(&mut self, i: u32, fx: f64, fy: f64, torque: f64) {
        let b = &mut self.bodies[i as usize];
        b.fx = fx;
        b.fy = fy;
        b.torque = torque;
    }

    pub(crate) fn set_robot_force(&mut self, i: usize, fx: f64, fy: f64, torque: f64) {
        self.set_force(self.robots[i], fx, fy, torque);
    }

    pub(crate) fn set_box_force(&mut self, k: usize, fx: f64, fy: f64, torque: f64) {
        self.set_force(self.boxes[k], fx, fy, torque);
    }

    fn pose_of(&self, i: u32) -> Pose {
        let b = &self.bodies[i as usize];
        Pose::new(b.x, b.y, b.th)
    }

    pub(crate) fn robot_pose(&self, i: usize) -> Pose {
        self.pose_of(self.robots[i])
    }

    pub(crate) fn box_pose(&self, k: usize) -> Pose {
        self.pose_of(self.boxes[k])
    }

    fn velocity(&self, i: u32) -> (f64, f64, f64) {
        let b = &self.bodies[i as usize];
        (b.vx, b.vy, b.w)
    }

    pub(crate) fn robot_velocity(&self, i: usize) -> (f64, f64, f64) {
        self.velocity(self.robots[i])
    }

    pub(crate) fn box_velocity(&self, k: usize) -> (f64, f64, f64) {
        self.velocity(self.boxes[k])
    }

    pub(crate) fn remove_box(&mut self, k: usize) {
        let b = &mut self.bodies[self.boxes[k] as usize];
        b.enabled = false;
        b.vx = 0.0;
        b.vy = 0.0;
        b.w = 0.0;
    }

    /// Exact beam distances from robot `i`'s centre (see [`crate::World::scan_exact`]):
    /// the nearest other enabled body or wall along each beam, capped at `range`.
    /// `_beams` are the same offsets as `self.beams` (precomputed as unit vectors).
    /// Every test runs over all [`MAX_BEAMS`] lanes (fixed-length loops the
    /// compiler unrolls, no per-beam branches for the walls); only the first `n`
    /// are written out. Each lane does the same operations as the per-beam loop it
    /// replaced, so the readings are bit for bit the same.
    pub(crate) fn scan_exact(&mut self, i: usize, _beams: &[f64], range: f64, out: &mut [f64]) {
        let own = self.robots[i] as usize;
        let me = &self.bodies[own];
        let (ox, oy) = (me.x, me.y);
        let (s, c) = sin_cos(me.th);
        let Walls { hw, hh } = self.walls;
        let n = out.len().min(self.beams.len()).min(MAX_BEAMS);
        let (mut dx, mut dy) = ([0.0; MAX_BEAMS], [0.0; MAX_BEAMS]);
        for k in 0..MAX_BEAMS {
            let (bc, bs) = self.beam_lanes[k];
            dx[k] = c * bc - s * bs;
            dy[k] = s * bc + c * bs;
        }
        let mut t = [0.0; MAX_BEAMS];
        if ox.abs() < hw && oy.abs() < hh {
            lidar::walls_all(hw, hh, ox, oy, &dx, &dy, &mut t);
        } else {
            for k in 0..n {
                t[k] = self.wall_boxes_ray(ox, oy, dx[k], dy[k]);
            }
        }
        // Body by body over all beams: each shape's per-scan terms once.
        for (j, b) in self.bodies.iter().enumerate() {
            if j != own && b.enabled {
                lidar::body_all(b, ox, oy, &dx, &dy, &mut t);
            }
        }
        for (o, t) in out[..n].iter_mut().zip(t) {
            *o = t.min(range);
        }
    }

    /// The general wall test for an origin outside the arena's interior.
    fn wall_boxes_ray(&self, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let Walls { hw, hh } = self.walls;
        // Any thickness ≥ the largest range is the same for the rays: 1e3 m.
        let t = 1e3;
        [
            (0.0, hh + t / 2.0, hw + t, t / 2.0),
            (0.0, -hh - t / 2.0, hw + t, t / 2.0),
            (hw + t / 2.0, 0.0, t / 2.0, hh + t),
            (-hw - t / 2.0, 0.0, t / 2.0, hh + t),
        ]
        .into_iter()
        .map(|(cx, cy, ex, ey)| lidar::aabb((cx, cy), (ex, ey), (ox, oy), (dx, dy)))
        .fold(f64::INFINITY, f64::min)
    }

    /// Find this step's contacts at the current poses; warm-start them from last
    /// step's by key. Keys ascend in generation order, so one merge pass matches.
    /// A pair that barely moved since its last full update reuses its frozen
    /// points ([`RECYCLE_DISTANCE`]), as the rapier engine does.
    fn collide(&mut self) {
        std::mem::swap(&mut self.contacts, &mut self.old);
        self.contacts.clear();
        let n = self.bodies.len();
        let mut cursor = 0;
        let mut manifold = Manifold::default();
        let Walls { hw, hh } = self.walls;
        for i in 0..n {
            let (xi, yi, reach_i, enabled) = {
                let b = &self.bodies[i];
                (b.x, b.y, b.bound + MARGIN, b.enabled)
            };
            if !enabled {
                continue;
            }
            // The broad phase: bodies whose bounding circles (plus the margin)
            // overlap, walls the body's circle reaches (in the walls' order: +y, −y,
            // +x, −x). A pair outside it starts afresh.
            for j in i + 1..n {
                let bj = &self.bodies[j];
                let (dx, dy) = (bj.x - xi, bj.y - yi);
                let reach = reach_i + bj.bound;
                let slot = i * n + j;
                if bj.enabled && dx * dx + dy * dy <= reach * reach {
                    self.pair_contacts(i, j, slot, &mut cursor, &mut manifold);
                } else {
                    self.pairs[slot].valid = false;
                }
            }
            let near = [
                yi + reach_i > hh,
                reach_i - yi > hh,
                xi + reach_i > hw,
                reach_i - xi > hw,
            ];
            for (k, near) in near.into_iter().enumerate() {
                let slot = n * n + 4 * i + k;
                if near {
                    self.pair_contacts(i, n + k, slot, &mut cursor, &mut manifold);
                } else {
                    self.pairs[slot].valid = false;
                }
            }
        }
    }

    /// Pair (i, j)'s contacts (j ≥ body count: wall j − n) this step, recycled or
    /// made afresh, warm-started from `self.old` (merged from `cursor` on: keys
    /// ascend) and appended to `self.contacts`.
    fn pair_contacts(
        &mut self,
        i: usize,
        j: usize,
        slot: usize,
        cursor: &mut usize,
        manifold: &mut Manifold,
    ) {
        let n = self.bodies.len();
        let (a, b, _) = self.pair_ids(i, j, n, slot);
        if !self.recyclable(a, b, slot) {
            self.full_update(i, j, n, slot, manifold);
        }
        let (a, b, pair) = self.pair_ids(i, j, n, slot);
        for k in 0..self.pairs[slot].n {
            let st = &self.pairs[slot];
            let f = &st.pts[k];
            let key = pair | f.feature as u64;
            let mut c = self.prepare_frozen(a, b, f, st);
            c.key = key;
            let old = &self.old;
            while *cursor < old.len() && old[*cursor].key < key {
                *cursor += 1;
            }
            if *cursor < old.len() && old[*cursor].key == key {
                c.normal_impulse = old[*cursor].normal_impulse;
                c.tangent_impulse = old[*cursor].tangent_impulse;
            } else if self.restitution > 0.0 {
                c.restitution_seed = self.restitution * self.approach(&c).min(0.0);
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
        let st = &self.pairs[slot];
        if st.valid && st.n > 0 && st.pts[0].feature & FLIPPED != 0 {
            (b, i as u32, pair)
        } else {
            (i as u32, b, pair)
        }
    }

    /// Pose of body `k` (a wall: its box's centre, heading 0).
    fn centre(&self, k: u32) -> (f64, f64, f64) {
        if k >= WALL {
            let (x, y) = self.wall_centre[(k - WALL) as usize];
            (x, y, 0.0)
        } else {
            let b = &self.bodies[k as usize];
            (b.x, b.y, b.th)
        }
    }

    /// Whether the pair moved little enough since its freeze to reuse it
    /// (rapier's `relative_pose_drift` and rotation bound).
    fn recyclable(&self, a: u32, b: u32, slot: usize) -> bool {
        let st = &self.pairs[slot];
        if !st.valid {
            return false;
        }
        let (xa, ya, tha) = self.centre(a);
        let (xb, yb, thb) = self.centre(b);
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
    fn full_update(&mut self, i: usize, j: usize, n: usize, slot: usize, m: &mut Manifold) {
        m.n = 0;
        m.flipped = false;
        let (a, b) = if j < n {
            contact::body_body(&self.bodies[i], &self.bodies[j], MARGIN, m);
            if m.flipped {
                (j as u32, i as u32)
            } else {
                (i as u32, j as u32)
            }
        } else {
            contact::body_wall(&self.bodies[i], &self.walls, j - n, MARGIN, m);
            (i as u32, WALL + (j - n) as u32)
        };
        let extent = |k: u32| match k {
            k if k >= WALL => self.wall_extent[(k - WALL) as usize],
            k => match self.bodies[k as usize].shape {
                Shape::Disc(r) | Shape::Square(r) => r * std::f64::consts::SQRT_2,
            },
        };
        let (xa, ya, tha) = self.centre(a);
        let (xb, yb, thb) = self.centre(b);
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
        self.pairs[slot] = st;
    }

    /// A frozen point prepared for the solver at the current poses: the frozen
    /// normal and arms, the separation of the two frozen surface points now.
    fn prepare_frozen(&self, a: u32, b: u32, f: &Frozen, st: &PairState) -> Contact {
        let ba = &self.bodies[a as usize];
        // The surface points ride their bodies (turned by the heading change since
        // the freeze); the normal and the arms stay as frozen.
        let (c, s) = small_rot(wrap(ba.th - st.tha));
        let pa = (ba.x + c * f.sax - s * f.say, ba.y + s * f.sax + c * f.say);
        let pb = if b >= WALL {
            (f.sbx, f.sby)
        } else {
            let bb = &self.bodies[b as usize];
            let (c, s) = small_rot(wrap(bb.th - st.thb));
            (bb.x + c * f.sbx - s * f.sby, bb.y + s * f.sbx + c * f.sby)
        };
        let sep = (pb.0 - pa.0) * f.nx + (pb.1 - pa.1) * f.ny;
        let (nx, ny) = (f.nx, f.ny);
        let (mut mb, mut ib) = (0.0, 0.0);
        let is_static = b >= WALL;
        if !is_static {
            let bb = &self.bodies[b as usize];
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

    /// Relative normal velocity of a contact's bodies (negative: approaching).
    fn approach(&self, c: &Contact) -> f64 {
        let a = &self.bodies[c.a as usize];
        let (mut vbx, mut vby) = (0.0, 0.0);
        if !c.is_static {
            let b = &self.bodies[c.b as usize];
            vbx = b.vx - b.w * c.rby;
            vby = b.vy + b.w * c.rbx;
        }
        let vax = a.vx - a.w * c.ray;
        let vay = a.vy + a.w * c.rax;
        (vbx - vax) * c.nx + (vby - vay) * c.ny
    }

    /// Advance one step of `dt`.
    pub(crate) fn step(&mut self) {
        for b in &mut self.bodies {
            (b.x0, b.y0, b.th0, b.qc, b.qs) = (b.x, b.y, b.th, 1.0, 0.0);
            b.touched = false;
        }
        self.collide();
        for k in 0..self.contacts.len() {
            let c = &self.contacts[k];
            let (a, b, is_static) = (c.a as usize, c.b as usize, c.is_static);
            self.bodies[a].touched = true;
            if !is_static {
                self.bodies[b].touched = true;
            }
        }
        let n = self.substeps as f64;
        let h = self.dt / n;
        // A body no contact touches moves under its constant forces alone: the
        // substeps' symplectic Euler in closed form (v_k = v₀ + k·h·a,
        // x_n = x₀ + n·h·v₀ + h²·a·n(n+1)/2), the same motion in a few operations.
        let (t, q) = (self.dt, h * h * n * (n + 1.0) / 2.0);
        for b in self.bodies.iter_mut().filter(|b| b.enabled && !b.touched) {
            let (ax, ay, al) = (b.fx * b.inv_m, b.fy * b.inv_m, b.torque * b.inv_i);
            b.x += t * b.vx + q * ax;
            b.y += t * b.vy + q * ay;
            b.th += t * b.w + q * al;
            b.vx += t * ax;
            b.vy += t * ay;
            b.w += t * al;
        }
        if !self.contacts.is_empty() {
            self.solve_contacts(h);
        }
        if self.restitution > 0.0 {
            self.apply_restitution();
        }
        for b in &mut self.bodies {
            b.th = wrap(b.th);
            // Discs need no orientation in contacts; a scan takes its own sin_cos.
            if let Shape::Square(_) = b.shape {
                (b.s, b.c) = sin_cos(b.th);
            }
        }
    }

    /// The substeps for the bodies in contact: integrate the velocities, warm
    /// start, solve with bias, integrate the positions, relax.
    fn solve_contacts(&mut self, h: f64) {
        for _ in 0..self.substeps {
            for b in self.bodies.iter_mut().filter(|b| b.enabled && b.touched) {
                b.vx += h * b.fx * b.inv_m;
                b.vy += h * b.fy * b.inv_m;
                b.w += h * b.torque * b.inv_i;
            }
            self.warm_start();
            self.solve(h, true);
            for b in self.bodies.iter_mut().filter(|b| b.enabled && b.touched) {
                b.x += h * b.vx;
                b.y += h * b.vy;
                b.th += h * b.w;
                // The small rotation since the step start: cos/sin to O(dθ⁴), far
                // below the solver's tolerance, for the separation updates only.
                let d = b.th - b.th0;
                let d2 = d * d;
                b.qc = 1.0 - 0.5 * d2 * (1.0 - d2 / 12.0);
                b.qs = d * (1.0 - d2 / 6.0);
            }
            self.solve(h, false);
        }
    }

    fn warm_start(&mut self) {
        for c in &self.contacts {
            let (px, py) = (
                c.normal_impulse * c.nx + c.tangent_impulse * c.ny,
                c.normal_impulse * c.ny - c.tangent_impulse * c.nx,
            );
            apply(&mut self.bodies, c, px, py);
        }
    }

    /// One pass over the contacts: the normal impulse (with the soft bias when
    /// `use_bias`, else only the speculative part), then, in the relax pass only
    /// (`!use_bias`), Coulomb friction.
    fn solve(&mut self, h: f64, use_bias: bool) {
        let inv_h = 1.0 / h;
        let mu = self.friction;
        let (soft_dyn, soft_static) = (self.soft, self.soft_static);
        let bodies = &mut self.bodies;
        for c in self.contacts.iter_mut() {
            let a = &bodies[c.a as usize];
            let (mut ax, mut ay, mut aw) = (a.vx, a.vy, a.w);
            let (am, ai) = (a.inv_m, a.inv_i);
            // The anchors rotated by each body's turn since the step start.
            let (pax, pay) = (a.qc * c.rax - a.qs * c.ray, a.qs * c.rax + a.qc * c.ray);
            let (mut dx, mut dy) = (-(a.x - a.x0) - pax, -(a.y - a.y0) - pay);
            let (mut bx, mut by, mut bw, mut bm, mut bi) = (0.0, 0.0, 0.0, 0.0, 0.0);
            if c.is_static {
                dx += c.rbx;
                dy += c.rby;
            } else {
                let b = &bodies[c.b as usize];
                (bx, by, bw, bm, bi) = (b.vx, b.vy, b.w, b.inv_m, b.inv_i);
                dx += (b.x - b.x0) + b.qc * c.rbx - b.qs * c.rby;
                dy += (b.y - b.y0) + b.qs * c.rbx + b.qc * c.rby;
            }
            // Current separation from the bodies' motion since the step start.
            let sep = c.base + dx * c.nx + dy * c.ny;
            let (mut bias, mut mass_scale, mut impulse_scale) = (0.0, 1.0, 0.0);
            if sep > 0.0 {
                bias = sep * inv_h;
            } else if use_bias {
                let soft = if c.is_static { soft_static } else { soft_dyn };
                bias = (soft.bias_rate * sep).max(-MAX_CORRECTIVE_VELOCITY);
                mass_scale = soft.mass_scale;
                impulse_scale = soft.impulse_scale;
            }
            let vn = ((bx - bw * c.rby) - (ax - aw * c.ray)) * c.nx
                + ((by + bw * c.rbx) - (ay + aw * c.rax)) * c.ny;
            let imp = -c.normal_mass * mass_scale * (vn + bias) - impulse_scale * c.normal_impulse;
            let total = (c.normal_impulse + imp).max(0.0);
            let dn = total - c.normal_impulse;
            c.normal_impulse = total;
            c.max_normal_impulse = c.max_normal_impulse.max(dn);
            let (px, py) = (dn * c.nx, dn * c.ny);
            ax -= am * px;
            ay -= am * py;
            aw -= ai * (c.rax * py - c.ray * px);
            bx += bm * px;
            by += bm * py;
            bw += bi * (c.rbx * py - c.rby * px);
            if use_bias {
                // rapier's default `friction_in_bias_pass = false`: friction only in the
                // relax pass, so it never reacts to the push-out velocities.
                let a = &mut bodies[c.a as usize];
                (a.vx, a.vy, a.w) = (ax, ay, aw);
                if !c.is_static {
                    let b = &mut bodies[c.b as usize];
                    (b.vx, b.vy, b.w) = (bx, by, bw);
                }
                continue;
            }
            // Friction, bounded by this pass's normal impulse.
            let (tx, ty) = (c.ny, -c.nx);
            let vt = ((bx - bw * c.rby) - (ax - aw * c.ray)) * tx
                + ((by + bw * c.rbx) - (ay + aw * c.rax)) * ty;
            let lim = mu * c.normal_impulse;
            let t_total = (c.tangent_impulse - c.tangent_mass * vt).clamp(-lim, lim);
            let dt_imp = t_total - c.tangent_impulse;
            c.tangent_impulse = t_total;
            let (px, py) = (dt_imp * tx, dt_imp * ty);
            let a = &mut bodies[c.a as usize];
            a.vx = ax - am * px;
            a.vy = ay - am * py;
            a.w = aw - ai * (c.rax * py - c.ray * px);
            if !c.is_static {
                let b = &mut bodies[c.b as usize];
                b.vx = bx + bm * px;
                b.vy = by + bm * py;
                b.w = bw + bi * (c.rbx * py - c.rby * px);
            }
        }
    }

    /// After the substeps: new bouncy contacts leave at `restitution` × their
    /// approach speed (only where the solver pushed).
    fn apply_restitution(&mut self) {
        for ci in 0..self.contacts.len() {
            let c = self.contacts[ci];
            if c.restitution_seed >= 0.0 || c.max_normal_impulse <= 0.0 {
                continue;
            }
            let vn = self.approach(&c);
            let imp = -c.normal_mass * (vn + c.restitution_seed);
            let total = (c.normal_impulse + imp).max(0.0);
            let dn = total - c.normal_impulse;
            self.contacts[ci].normal_impulse = total;
            apply(&mut self.bodies, &c, dn * c.nx, dn * c.ny);
        }
    }
}

/// Apply impulse (px, py) at the contact: −P on body a, +P on body b.
#[inline]
fn apply(bodies: &mut [Body], c: &Contact, px: f64, py: f64) {
    let a = &mut bodies[c.a as usize];
    a.vx -= a.inv_m * px;
    a.vy -= a.inv_m * py;
    a.w -= a.inv_i * (c.rax * py - c.ray * px);
    if !c.is_static {
        let b = &mut bodies[c.b as usize];
        b.vx += b.inv_m * px;
        b.vy += b.inv_m * py;
        b.w += b.inv_i * (c.rbx * py - c.rby * px);
    }
}
