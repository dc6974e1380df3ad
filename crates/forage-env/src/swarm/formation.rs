//! The U formation (paper §2.2, Figure 2): slots on a circle of radius C around a
//! virtual pose, leaving an opening α centred on the heading, β = (2π − α)/n apart.
//!
//! A large swarm stands in several such U's, one inside the other
//! (`[swarm.formation] rows`): row j at radius C + j·spacing with slots in
//! proportion to its length, so 100 robots hold a box in a U 1.7 m across instead
//! of one ring 4 m across, and the rows behind push the row at the box.
//!
//! The policy never drives a robot; it moves, turns and scales this formation, and
//! each robot's fuzzy controller chases its slot.
use serde::{Deserialize, Serialize};

use crate::error::EnvError;
use crate::sim::Pose;

/// Formation limits and shape (the `[swarm.formation]` config table). SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FormationConfig {
    /// Opening of the U, centred on the heading (rad). The box sits in this gap.
    pub alpha: f64,
    /// Initial radius C (m).
    pub radius: f64,
    /// Smallest radius C (m); below ~2 robot radii the robots would overlap.
    pub radius_min: f64,
    /// Largest radius C (m).
    pub radius_max: f64,
    /// Largest translational speed of the formation, v_tras (m/s).
    pub max_speed: f64,
    /// Largest rotational speed of the formation, v_rot (rad/s).
    pub max_turn_rate: f64,
    /// Largest scaling rate of the radius, v_sca (m/s).
    pub max_scale_rate: f64,
    /// Leash (m): when the robots' mean distance to their slots reaches this, the
    /// formation stops advancing, so it cannot run away from robots blocked behind
    /// the box.
    pub leash: f64,
    /// Fit the U to the swarm and the box where the configured `alpha` and
    /// `radius_min` cannot hold it (see [`FormationConfig::fitted`]); `false`
    /// keeps the configured values for every swarm and box.
    pub fit: bool,
    /// Rows of the U, one inside the other (1: the paper's U); 0 = the number
    /// of rows whose fitted U is smallest for the swarm and the box (see
    /// [`FormationConfig::fitted`]).
    pub rows: usize,
    /// Distance between neighbouring rows (m): a robot's diameter and
    /// [`NEIGHBOUR_GAP`].
    pub row_spacing: f64,
}

impl Default for FormationConfig {
    fn default() -> Self {
        FormationConfig {
            alpha: std::f64::consts::FRAC_PI_2,
            radius: 0.35,
            radius_min: 0.2,
            radius_max: 1.0,
            max_speed: 0.15,
            max_turn_rate: 0.6,
            max_scale_rate: 0.1,
            leash: 0.3,
            fit: true,
            rows: 1,
            row_spacing: 0.25,
        }
    }
}

impl FormationConfig {
    /// Check ranges; errors name the field under `swarm.formation`.
    pub fn validate(&self) -> Result<(), EnvError> {
        let f = |name: &str, v: f64, ok: bool, what: &str| -> Result<(), EnvError> {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(EnvError::Invalid(format!(
                    "swarm.formation.{name} = {v}: expected {what}"
                )))
            }
        };
        let tau = std::f64::consts::TAU;
        f(
            "alpha",
            self.alpha,
            (0.0..tau).contains(&self.alpha),
            "an opening in [0, 2π) rad",
        )?;
        f(
            "radius_min",
            self.radius_min,
            self.radius_min > 0.0,
            "a radius > 0 m",
        )?;
        f(
            "radius_max",
            self.radius_max,
            self.radius_max >= self.radius_min,
            "a radius ≥ radius_min",
        )?;
        f(
            "radius",
            self.radius,
            (self.radius_min..=self.radius_max).contains(&self.radius),
            "a radius within [radius_min, radius_max]",
        )?;
        f(
            "max_speed",
            self.max_speed,
            self.max_speed >= 0.0,
            "a speed ≥ 0 m/s",
        )?;
        f(
            "max_turn_rate",
            self.max_turn_rate,
            self.max_turn_rate >= 0.0,
            "a rate ≥ 0 rad/s",
        )?;
        f(
            "max_scale_rate",
            self.max_scale_rate,
            self.max_scale_rate >= 0.0,
            "a rate ≥ 0 m/s",
        )?;
        f("leash", self.leash, self.leash > 0.0, "a distance > 0 m")?;
        f(
            "row_spacing",
            self.row_spacing,
            self.row_spacing > 0.0,
            "a distance > 0 m",
        )?;
        if self.rows > MAX_ROWS {
            return Err(EnvError::Invalid(format!(
                "swarm.formation.rows = {}: expected 0 (fit) to {MAX_ROWS} rows",
                self.rows
            )));
        }
        Ok(())
    }
}

/// The most rows a U may have (and `rows = 0` tries).
pub const MAX_ROWS: usize = 8;

/// Free gap (m) the fitted U keeps between neighbouring robots at its smallest
/// radius: a quarter of the paper's robot diameter, so that robots chasing
/// neighbouring slots do not jostle (the paper's 3-robot U has 0.083 m).
pub const NEIGHBOUR_GAP: f64 = 0.05;

/// How much wider than the box side the U's mouth (the free gap between its two
/// edge robots) may be (m) before the box slips out sideways. A narrower mouth
/// is kept: a box too wide to enter the U is pushed by the robots behind it
/// (the paper's U with a 40 cm box: 78 % for the scripted baseline, 57 % with
/// the mouth widened to the box).
pub const MOUTH_TOLERANCE: f64 = 0.02;

/// How `n` slots share `rows` rows at inner radius `c`, `spacing` apart: in
/// proportion to each row's radius (largest remainders first, the inner rows
/// on a tie), every row at least one slot while there are robots for it.
pub fn row_counts(n: usize, rows: usize, c: f64, spacing: f64) -> Vec<usize> {
    let rows = rows.clamp(1, n.max(1));
    if rows == 1 {
        return vec![n];
    }
    let radius = |j: usize| c + j as f64 * spacing;
    let total: f64 = (0..rows).map(radius).sum();
    let share: Vec<f64> = (0..rows).map(|j| n as f64 * radius(j) / total).collect();
    let mut counts: Vec<usize> = share.iter().map(|&x| (x.floor() as usize).max(1)).collect();
    let mut order: Vec<usize> = (0..rows).collect();
    order.sort_by(|&a, &b| {
        (share[b] - share[b].floor())
            .total_cmp(&(share[a] - share[a].floor()))
            .then(a.cmp(&b))
    });
    let mut k = 0;
    while counts.iter().sum::<usize>() < n {
        counts[order[k % rows]] += 1;
        k += 1;
    }
    while counts.iter().sum::<usize>() > n {
        // Only from the `max(1)` floors of tiny rows: take from the outermost.
        let j = (0..rows).rev().find(|&j| counts[j] > 1).unwrap_or(rows - 1);
        counts[j] -= 1;
    }
    counts
}

/// Free gaps (m) of a U with opening `alpha` and radius `c` for `n` robots of
/// radius `r`: (between neighbouring robots, between the two edge robots).
pub fn u_gaps(alpha: f64, c: f64, n: usize, r: f64) -> (f64, f64) {
    let beta = (std::f64::consts::TAU - alpha) / n.max(1) as f64;
    let edge = alpha / 2.0 + beta / 2.0;
    let neighbour = 2.0 * c * (beta / 2.0).sin() - 2.0 * r;
    let mouth = 2.0 * c * edge.sin() - 2.0 * r;
    (neighbour, mouth)
}

impl FormationConfig {
    /// Whether the configured U, at its smallest radius, holds a box of side `s`
    /// with `n` robots of radius `r`: neighbours at least [`NEIGHBOUR_GAP`]
    /// apart, and the mouth no wider than the box (within [`MOUTH_TOLERANCE`]);
    /// for two robots, a pair side by side behind the box.
    pub fn holds(&self, n: usize, r: f64, s: f64) -> bool {
        let (neighbour, mouth) = u_gaps(self.alpha, self.radius_min, n, r);
        if n == 2 {
            let beta = std::f64::consts::TAU - self.alpha;
            let behind = self.alpha / 2.0 + beta / 2.0 >= std::f64::consts::FRAC_PI_2;
            // Two robots push only as a pair: side by side, the gap between them
            // too narrow to matter (the paper's U has them 135° apart, a box
            // pushed by one of them at a time: the scripted baseline 0 %).
            return behind
                && (NEIGHBOUR_GAP - 1e-9..=NEIGHBOUR_GAP + MOUTH_TOLERANCE).contains(&mouth);
        }
        n < 2 || (neighbour >= NEIGHBOUR_GAP - 1e-9 && mouth <= s + MOUTH_TOLERANCE)
    }

    /// The U for `n` robots of radius `r` and a box of side `s`: the configured
    /// one where it [holds](FormationConfig::holds) the box (the paper's 3
    /// robots and 20 cm box are unchanged), otherwise the smallest radius and
    /// its opening at which it does. The mouth is then the box's width: the
    /// edge robots flank the box, the others spread evenly behind it; two
    /// robots stand side by side behind the box, [`NEIGHBOUR_GAP`] apart.
    /// `radius` and `radius_max` move with `radius_min`, so the policy's range
    /// of scales keeps its width.
    ///
    /// With several rows (`rows` ≥ 2, or `rows = 0` choosing the count whose U
    /// reaches least far from its centre, fewest on a tie) the inner row is
    /// fitted the same way, and every row keeps its neighbours' gap.
    pub fn fitted(&self, n: usize, r: f64, s: f64) -> FormationConfig {
        match self.rows {
            1 => self.fitted_one_row(n, r, s),
            0 => {
                let outer =
                    |c: &FormationConfig| c.radius_min + (c.rows.max(1) - 1) as f64 * c.row_spacing;
                (1..=MAX_ROWS.min(n.max(1)))
                    .map(|rows| {
                        FormationConfig {
                            rows,
                            ..self.clone()
                        }
                        .fitted(n, r, s)
                    })
                    .fold(None, |best: Option<FormationConfig>, c| match best {
                        Some(b) if outer(&b) <= outer(&c) + 1e-9 => Some(b),
                        _ => Some(c),
                    })
                    .unwrap_or_else(|| self.clone())
            }
            rows => self.fitted_rows(n.max(1), rows.min(n.max(1)), r, s),
        }
    }

    /// The formation this config starts: `n` slots at `pose`, at the initial
    /// radius, in its rows.
    pub fn start(&self, pose: Pose, n: usize) -> Formation {
        let f = Formation::new(pose, self.radius, self.alpha, n);
        if self.rows <= 1 {
            return f;
        }
        f.with_rows(self.row_counts(n), self.row_spacing)
    }

    /// How far the U's outer row reaches from its centre at radius `c` (m).
    pub fn outer_radius(&self, c: f64) -> f64 {
        c + self.rows.saturating_sub(1) as f64 * self.row_spacing
    }

    /// The rows' slot counts for `n` robots (see [`row_counts`]).
    pub fn row_counts(&self, n: usize) -> Vec<usize> {
        row_counts(n, self.rows.max(1), self.radius_min, self.row_spacing)
    }

    /// [`FormationConfig::fitted`] for `rows` ≥ 2 rows: the smallest inner
    /// radius (1 mm steps from the narrowest that spans the box) at which the
    /// inner row's mouth is the box's width and every row keeps its
    /// neighbours [`NEIGHBOUR_GAP`] apart.
    fn fitted_rows(&self, n: usize, rows: usize, r: f64, s: f64) -> FormationConfig {
        if !self.fit {
            return FormationConfig {
                rows,
                ..self.clone()
            };
        }
        if rows <= 1 {
            return FormationConfig {
                rows: 1,
                ..self.fitted_one_row(n, r, s)
            };
        }
        let pi = std::f64::consts::PI;
        let w = s + 2.0 * r;
        let mut c = (w / 2.0).max(self.radius_min.min(w / 2.0));
        let alpha = loop {
            let counts = row_counts(n, rows, c, self.row_spacing);
            let inner = counts[0].max(2);
            let edge = (w / (2.0 * c)).min(1.0).asin();
            let beta = (2.0 * pi - 2.0 * edge) / (inner - 1) as f64;
            let alpha = 2.0 * edge - beta;
            let ok = counts.iter().enumerate().all(|(j, &m)| {
                let (neighbour, _) = u_gaps(alpha, c + j as f64 * self.row_spacing, m, r);
                m < 2 || neighbour >= NEIGHBOUR_GAP
            });
            if ok || c > 10.0 {
                break alpha;
            }
            c += 0.001;
        };
        let shift = c - self.radius_min;
        FormationConfig {
            alpha,
            radius_min: c,
            radius_max: self.radius_max + shift,
            radius: self.radius + shift,
            rows,
            ..self.clone()
        }
    }

    /// [`FormationConfig::fitted`] for the paper's one row.
    fn fitted_one_row(&self, n: usize, r: f64, s: f64) -> FormationConfig {
        if !self.fit || n < 2 || self.holds(n, r, s) {
            return self.clone();
        }
        let pi = std::f64::consts::PI;
        // Centre distance of the edge robots: the box fits between them.
        let w = s + 2.0 * r;
        let (c, alpha) = if n == 2 {
            let c = (w / 2.0).max((2.0 * r + NEIGHBOUR_GAP) / 2.0);
            let edge = pi - ((2.0 * r + NEIGHBOUR_GAP) / (2.0 * c)).min(1.0).asin();
            let beta = 2.0 * pi - 2.0 * edge;
            (c, 2.0 * edge - beta)
        } else {
            // Grow the radius from the narrowest U whose mouth spans the box
            // (edge robots beside its centre) in 1 mm steps until neighbours
            // have their gap; the edge angle keeps the mouth at the box width.
            let mut c = w / 2.0;
            loop {
                let edge = (w / (2.0 * c)).min(1.0).asin();
                let beta = (2.0 * pi - 2.0 * edge) / (n - 1) as f64;
                let alpha = 2.0 * edge - beta;
                let (neighbour, _) = u_gaps(alpha, c, n, r);
                if neighbour >= NEIGHBOUR_GAP || c > 10.0 {
                    break (c, alpha);
                }
                c += 0.001;
            }
        };
        let shift = c - self.radius_min;
        FormationConfig {
            alpha,
            radius_min: c,
            radius_max: self.radius_max + shift,
            radius: self.radius + shift,
            ..self.clone()
        }
    }
}

/// The virtual formation: pose, radius, and which robot holds which slot.
#[derive(Clone, Debug, PartialEq)]
pub struct Formation {
    /// Pose of the circle's centre; `theta` is the heading the opening faces.
    pub pose: Pose,
    /// Radius C (m).
    pub radius: f64,
    /// Opening α (rad).
    pub alpha: f64,
    /// `slot_of[i]` is the slot robot i chases.
    pub slot_of: Vec<usize>,
    /// Half extents (x, y) of the region a robot's centre can reach: a slot
    /// beyond it (past a wall) is chased at its nearest reachable point, so a
    /// robot pressed on a wall does not count as lagging and the leash cannot
    /// freeze the formation there. Unbounded by default.
    pub reach: (f64, f64),
    /// Slots per row, inner row first (one row: the paper's U); they sum to
    /// the slot count.
    pub rows: Vec<usize>,
    /// Distance between neighbouring rows (m).
    pub row_spacing: f64,
}

/// Wrap an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    // Below a turn in magnitude the remainder (an fmod call) is `a` itself, and
    // rem_euclid adds τ to a negative one: the same bits without the call.
    let mut r = if a.abs() < tau {
        if a < 0.0 {
            a + tau
        } else {
            a
        }
    } else {
        a.rem_euclid(tau)
    };
    if r > std::f64::consts::PI {
        r -= tau;
    }
    r
}

impl Formation {
    /// A formation of `n` robots at `pose`, robot i in slot i.
    pub fn new(pose: Pose, radius: f64, alpha: f64, n: usize) -> Formation {
        Formation {
            pose,
            radius,
            alpha,
            slot_of: (0..n).collect(),
            reach: (f64::INFINITY, f64::INFINITY),
            rows: vec![n],
            row_spacing: 0.0,
        }
    }

    /// The same formation in rows of `counts` slots (inner first; they must
    /// sum to the slot count), `spacing` apart.
    pub fn with_rows(mut self, counts: Vec<usize>, spacing: f64) -> Formation {
        assert_eq!(counts.iter().sum::<usize>(), self.len(), "row counts");
        self.rows = counts;
        self.row_spacing = spacing;
        self
    }

    /// Row of slot k and its place in the row.
    pub fn row_of(&self, k: usize) -> (usize, usize) {
        let mut i = k;
        for (j, &m) in self.rows.iter().enumerate() {
            if i < m {
                return (j, i);
            }
            i -= m;
        }
        (self.rows.len().saturating_sub(1), i)
    }

    /// Radius of row j (m).
    pub fn row_radius(&self, j: usize) -> f64 {
        self.radius + j as f64 * self.row_spacing
    }

    /// Number of slots (= robots).
    pub fn len(&self) -> usize {
        self.slot_of.len()
    }

    /// True when the formation has no slots.
    pub fn is_empty(&self) -> bool {
        self.slot_of.is_empty()
    }

    /// β = (2π − α)/n, the angle between neighbouring slots (of the inner row).
    pub fn beta(&self) -> f64 {
        self.beta_of(0)
    }

    /// The angle between neighbouring slots of row j.
    fn beta_of(&self, j: usize) -> f64 {
        let m = self.rows.get(j).copied().unwrap_or(self.len());
        (std::f64::consts::TAU - self.alpha) / m.max(1) as f64
    }

    /// Angle (world frame) of slot k: slots fill the circle outside the opening,
    /// symmetric about the back of the formation (heading + π); each row alike.
    pub fn slot_angle(&self, k: usize) -> f64 {
        let (j, i) = self.row_of(k);
        let b = self.beta_of(j);
        self.pose.theta + self.alpha / 2.0 + b / 2.0 + i as f64 * b
    }

    /// World position of slot k.
    pub fn slot(&self, k: usize) -> (f64, f64) {
        let a = self.slot_angle(k);
        let radius = self.row_radius(self.row_of(k).0);
        (
            self.pose.x + radius * a.cos(),
            self.pose.y + radius * a.sin(),
        )
    }

    /// World position robot i chases: its slot, clamped into [`Formation::reach`].
    pub fn target_of(&self, robot: usize) -> (f64, f64) {
        let (x, y) = self.slot(self.slot_of[robot]);
        (
            x.clamp(-self.reach.0, self.reach.0),
            y.clamp(-self.reach.1, self.reach.1),
        )
    }

    /// All slot positions in slot order.
    pub fn slots(&self) -> Vec<(f64, f64)> {
        (0..self.len()).map(|k| self.slot(k)).collect()
    }

    /// Sum of squared robot–slot distances under an assignment.
    fn cost(&self, robots: &[(f64, f64)], slot_of: &[usize]) -> f64 {
        robots
            .iter()
            .zip(slot_of)
            .map(|(&(x, y), &k)| {
                let (sx, sy) = self.slot(k);
                (sx - x).powi(2) + (sy - y).powi(2)
            })
            .sum()
    }

    /// Re-assign robots to slots without needless crossing: robots keep their
    /// angular order around the centre (the slots are on an arc, so an
    /// order-preserving assignment never crosses), and of the order-preserving
    /// assignments the cheapest is taken — only if it is clearly (20 %) cheaper
    /// than the current one, so that robots do not swap back and forth on noise.
    pub fn reassign(&mut self, robots: &[(f64, f64)]) {
        let n = self.len();
        if n < 2 || robots.len() != n {
            return;
        }
        // Order robots by angle measured from the middle of the opening, going the
        // same way the slots are numbered; slots are numbered from the opening's edge.
        let start = self.pose.theta + self.alpha / 2.0;
        let mut order: Vec<usize> = (0..n).collect();
        // Each robot's sort keys once (n atan2s, not two per comparison).
        let ang: Vec<f64> = robots
            .iter()
            .map(|&(x, y)| (y - self.pose.y).atan2(x - self.pose.x).sub_euclid(start))
            .collect();
        // Several rows: the robots nearest the centre take the inner row, and
        // so on outward; within a row, the angular order.
        if self.rows.len() > 1 {
            let dist: Vec<f64> = robots
                .iter()
                .map(|&(x, y)| (x - self.pose.x).hypot(y - self.pose.y))
                .collect();
            order.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]).then(a.cmp(&b)));
        }
        let mut first = 0;
        for &m in &self.rows {
            let row = &mut order[first..(first + m).min(n)];
            row.sort_by(|&a, &b| ang[a].total_cmp(&ang[b]).then(a.cmp(&b)));
            first += m;
        }
        let mut candidate = vec![0; n];
        for (k, &i) in order.iter().enumerate() {
            candidate[i] = k;
        }
        if self.cost(robots, &candidate) < 0.8 * self.cost(robots, &self.slot_of) {
            self.slot_of = candidate;
        }
    }
}

/// Every robot's [target](Formation::target_of), kept with the formation they
/// were computed from: the swarm needs them several times per control period
/// (the lag before and after the formation moves, then each robot's bearing),
/// and each costs a sine and a cosine. They are computed again whenever the
/// formation differs in any bit (its fields are public and change between
/// calls), so they are always what `target_of` would give.
#[derive(Clone, Debug, Default)]
pub struct Targets {
    from: Option<Formation>,
    xy: Vec<(f64, f64)>,
}

impl Targets {
    /// An empty cache.
    pub fn new() -> Targets {
        Targets::default()
    }

    /// `f.target_of(i)` for every robot `i`, in order.
    pub fn of(&mut self, f: &Formation) -> &[(f64, f64)] {
        if !self.from.as_ref().is_some_and(|g| g.same_bits(f)) {
            self.xy.clear();
            self.xy.extend((0..f.len()).map(|i| f.target_of(i)));
            match &mut self.from {
                // Field by field: reuses `slot_of`'s buffer (no allocation per update).
                Some(g) => {
                    g.pose = f.pose;
                    g.radius = f.radius;
                    g.alpha = f.alpha;
                    g.slot_of.clone_from(&f.slot_of);
                    g.reach = f.reach;
                    g.rows.clone_from(&f.rows);
                    g.row_spacing = f.row_spacing;
                }
                None => self.from = Some(f.clone()),
            }
        }
        &self.xy
    }
}

impl Formation {
    /// Whether every field has the same bits (`==` would take −0 for +0, and
    /// a NaN for nothing).
    fn same_bits(&self, o: &Formation) -> bool {
        let eq = |a: f64, b: f64| a.to_bits() == b.to_bits();
        eq(self.pose.x, o.pose.x)
            && eq(self.pose.y, o.pose.y)
            && eq(self.pose.theta, o.pose.theta)
            && eq(self.radius, o.radius)
            && eq(self.alpha, o.alpha)
            && eq(self.reach.0, o.reach.0)
            && eq(self.reach.1, o.reach.1)
            && self.slot_of == o.slot_of
            && self.rows == o.rows
            && eq(self.row_spacing, o.row_spacing)
    }

    /// Mean distance of the robots from their slots (m).
    pub fn lag(&self, robots: &[(f64, f64)]) -> f64 {
        lag_by(robots, |i| self.target_of(i))
    }
}

/// Mean distance of `robots` from `target(i)` (m): [`Formation::lag`] when
/// `target` gives the formation's targets, however they were obtained.
fn lag_by(robots: &[(f64, f64)], target: impl Fn(usize) -> (f64, f64)) -> f64 {
    if robots.is_empty() {
        return 0.0;
    }
    let sum: f64 = robots
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            let (sx, sy) = target(i);
            ((sx - x).powi(2) + (sy - y).powi(2)).sqrt()
        })
        .sum();
    sum / robots.len() as f64
}

impl Formation {
    /// Apply the policy's rates (v_tras, v_rot, v_sca) for `dt` seconds, each
    /// clipped to the config limits, and keep the formation honest:
    /// the advance is slowed in proportion to how far the robots lag behind their
    /// slots and stops at the leash; beyond the leash the formation is pulled back
    /// toward the robots. The centre stays `margin` inside the arena half-extents.
    ///
    /// The robots' targets are read through `targets`, which computes the slots'
    /// positions once per state of the formation: a caller that keeps `targets`
    /// from one call to the next also skips the first, and a fresh
    /// `Targets::new()` gives the same result.
    pub fn advance_with(
        &mut self,
        rates: [f64; 3],
        dt: f64,
        cfg: &FormationConfig,
        robots: &[(f64, f64)],
        half_extent: (f64, f64),
        targets: &mut Targets,
    ) {
        let clip = |v: f64, m: f64| if v.is_finite() { v.clamp(-m, m) } else { 0.0 };
        let v = clip(rates[0], cfg.max_speed);
        let w = clip(rates[1], cfg.max_turn_rate);
        let s = clip(rates[2], cfg.max_scale_rate);
        let t = targets.of(self);
        let lag = lag_by(robots, |i| t[i]);
        let factor = (1.0 - lag / cfg.leash).clamp(0.0, 1.0);
        let th = self.pose.theta;
        self.pose.x += factor * v * dt * th.cos();
        self.pose.y += factor * v * dt * th.sin();
        self.pose.theta = wrap_angle(th + factor * w * dt);
        self.radius = (self.radius + s * dt).clamp(cfg.radius_min, cfg.radius_max);
        // Shift by the mean slot→robot offset, enough to bring the lag back to
        // the leash; the lag is a mean of distances, so repeat a few times.
        for _ in 0..4 {
            let t = targets.of(self);
            let lag = lag_by(robots, |i| t[i]);
            if lag <= cfg.leash || robots.is_empty() {
                break;
            }
            let n = robots.len() as f64;
            let (mut dx, mut dy) = (0.0, 0.0);
            for (i, &(x, y)) in robots.iter().enumerate() {
                let (sx, sy) = t[i];
                dx += (x - sx) / n;
                dy += (y - sy) / n;
            }
            let k = 1.0 - cfg.leash / lag;
            self.pose.x += k * dx;
            self.pose.y += k * dy;
        }
        let mx = (half_extent.0 - 0.1).max(0.0);
        let my = (half_extent.1 - 0.1).max(0.0);
        self.pose.x = self.pose.x.clamp(-mx, mx);
        self.pose.y = self.pose.y.clamp(-my, my);
    }
}

/// Angle helper: (a − b) wrapped into [0, 2π).
trait SubEuclid {
    fn sub_euclid(self, b: f64) -> f64;
}

impl SubEuclid for f64 {
    fn sub_euclid(self, b: f64) -> f64 {
        (self - b).rem_euclid(std::f64::consts::TAU)
    }
}

#[cfg(test)]
mod tests;
