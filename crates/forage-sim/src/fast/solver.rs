//! The contact solver: rapier 0.36's soft step (Box2D v3's) over the contacts
//! the broad phase prepared. Each substep integrates the touched bodies'
//! velocities under their forces, applies the warm start, solves the normal
//! impulses with a soft (spring–damper) bias, integrates the positions and
//! relaxes without bias, with Coulomb friction in the relax pass; after the
//! substeps, a restitution pass for new bouncy contacts.
use crate::config::WorldConfig;

use super::body::Body;

/// Contact softness (rapier's defaults): natural frequency (Hz), damping ratio.
const CONTACT_HZ: f64 = 30.0;
const STATIC_CONTACT_HZ: f64 = 60.0;
const CONTACT_DAMPING: f64 = 10.0;
/// rapier's `normalized_max_corrective_velocity` × `length_unit` (m/s).
const MAX_CORRECTIVE_VELOCITY: f64 = 0.3;

/// A contact point prepared for the solver.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Contact {
    pub(super) key: u64,
    pub(super) a: u32,
    /// `WALL` and above: a wall (static).
    pub(super) b: u32,
    pub(super) nx: f64,
    pub(super) ny: f64,
    /// Anchors from each centre at the start of the step.
    pub(super) rax: f64,
    pub(super) ray: f64,
    pub(super) rbx: f64,
    pub(super) rby: f64,
    /// Separation minus the anchors' offset along the normal, so the current
    /// separation is `base + n·((dp_b + R rb) − (dp_a + R ra))`.
    pub(super) base: f64,
    pub(super) normal_mass: f64,
    pub(super) tangent_mass: f64,
    pub(super) normal_impulse: f64,
    pub(super) tangent_impulse: f64,
    pub(super) max_normal_impulse: f64,
    /// restitution × approach speed for a new bouncy contact (else 0).
    pub(super) restitution_seed: f64,
    pub(super) is_static: bool,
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

/// The solver's settings for one world: the substeps, the contact friction and
/// restitution, and the softness of body–body and body–wall contacts.
#[derive(Clone, Copy, Debug)]
pub(super) struct Solver {
    /// Substeps per physics step (`physics.solver_iterations`).
    pub(super) substeps: usize,
    /// Coulomb coefficient of every contact.
    friction: f64,
    /// Restitution of new contacts (0: none, and no restitution pass).
    pub(super) restitution: f64,
    soft: Soft,
    soft_static: Soft,
}

impl Solver {
    /// The settings of `cfg.physics`, with the softness for its substep length.
    pub(super) fn new(cfg: &WorldConfig) -> Solver {
        let substeps = cfg.physics.solver_iterations.max(1);
        let h = cfg.physics.dt / substeps as f64;
        Solver {
            substeps,
            friction: cfg.physics.contact_friction,
            restitution: cfg.physics.restitution,
            soft: Soft::new(CONTACT_HZ, CONTACT_DAMPING, h),
            soft_static: Soft::new(STATIC_CONTACT_HZ, CONTACT_DAMPING, h),
        }
    }

    /// The substeps for the bodies in contact: integrate the velocities, warm
    /// start, solve with bias, integrate the positions, relax.
    pub(super) fn solve_contacts(&self, bodies: &mut [Body], contacts: &mut [Contact], h: f64) {
        for _ in 0..self.substeps {
            for b in bodies.iter_mut().filter(|b| b.enabled && b.touched) {
                b.vx += h * b.fx * b.inv_m;
                b.vy += h * b.fy * b.inv_m;
                b.w += h * b.torque * b.inv_i;
            }
            warm_start(bodies, contacts);
            self.solve(bodies, contacts, h, true);
            for b in bodies.iter_mut().filter(|b| b.enabled && b.touched) {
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
            self.solve(bodies, contacts, h, false);
        }
    }

    /// One pass over the contacts: the normal impulse (with the soft bias when
    /// `use_bias`, else only the speculative part), then, in the relax pass only
    /// (`!use_bias`), Coulomb friction.
    fn solve(&self, bodies: &mut [Body], contacts: &mut [Contact], h: f64, use_bias: bool) {
        let inv_h = 1.0 / h;
        let mu = self.friction;
        let (soft_dyn, soft_static) = (self.soft, self.soft_static);
        for c in contacts.iter_mut() {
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
    pub(super) fn apply_restitution(&self, bodies: &mut [Body], contacts: &mut [Contact]) {
        for slot in contacts.iter_mut() {
            let c = *slot;
            if c.restitution_seed >= 0.0 || c.max_normal_impulse <= 0.0 {
                continue;
            }
            let vn = approach(bodies, &c);
            let imp = -c.normal_mass * (vn + c.restitution_seed);
            let total = (c.normal_impulse + imp).max(0.0);
            let dn = total - c.normal_impulse;
            slot.normal_impulse = total;
            apply(bodies, &c, dn * c.nx, dn * c.ny);
        }
    }
}

/// Apply last step's impulses (matched by feature) before this substep's passes.
fn warm_start(bodies: &mut [Body], contacts: &[Contact]) {
    for c in contacts {
        let (px, py) = (
            c.normal_impulse * c.nx + c.tangent_impulse * c.ny,
            c.normal_impulse * c.ny - c.tangent_impulse * c.nx,
        );
        apply(bodies, c, px, py);
    }
}

/// Relative normal velocity of a contact's bodies (negative: approaching).
pub(super) fn approach(bodies: &[Body], c: &Contact) -> f64 {
    let a = &bodies[c.a as usize];
    let (mut vbx, mut vby) = (0.0, 0.0);
    if !c.is_static {
        let b = &bodies[c.b as usize];
        vbx = b.vx - b.w * c.rby;
        vby = b.vy + b.w * c.rbx;
    }
    let vax = a.vx - a.w * c.ray;
    let vay = a.vy + a.w * c.rax;
    (vbx - vax) * c.nx + (vby - vay) * c.ny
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
