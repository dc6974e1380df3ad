//! The paper's reward potential U (section 2.4, eq. 8, Figure 5) and its picture.
//!
//! Two charges sit by the box: a repulsive one, q = −1, at the box centre `b`, and an attractive
//! one, q = +1, at the point `a` on the box side opposite the goal,
//! `a = b + offset · unit(b − goal)` with `offset = box half-size + robot radius` (where a robot
//! touching the box's back face has its centre). Following eq. (8), each charge contributes a
//! *unit* vector, so
//!
//! ```text
//! U(x) = Σ qᵢ (x − xᵢ) / ‖x − xᵢ‖ = unit(x − a) − unit(x − b),
//! ```
//!
//! and ‖U‖ = 2·sin(φ/2), where φ is the angle under which x sees the segment a–b: 2 on the
//! segment between the charges, → 0 far away or on the line beyond either charge. The reward
//! uses the normalised magnitude raised to β, `(‖U‖/2)^β ∈ [0, 1]`. With β = 60 and ε = 0.2,
//! `(‖U‖/2)^β > ε` ⇔ φ > 2·asin(ε^(1/β)) ≈ 153.6°: a thin lens around the segment a–b, i.e. the
//! strip behind the box where a pushing robot belongs.
//!
//! The math lives in `task::potential` (the reward uses it); this module draws it.
use super::io::{check_size, PngImage, RgbImage};
use crate::task::potential;
use anyhow::{anyhow, bail, Result};
use std::path::Path;

/// A point or vector (m).
pub type Vec2 = (f64, f64);

/// `v / ‖v‖`, or (0, 0) for a zero (or non-finite-length) vector, so a charge adds nothing at its
/// own position instead of producing NaN.
fn unit((x, y): Vec2) -> Vec2 {
    let n = x.hypot(y);
    if n > 0.0 && n.is_finite() {
        (x / n, y / n)
    } else {
        (0.0, 0.0)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct PotentialFigure {
    /// Box centre (m).
    pub box_xy: Vec2,
    /// Box side (m) and rotation (rad), for the outline.
    pub box_size: f64,
    /// Box rotation (rad).
    pub box_theta: f64,
    /// Goal (nest centre, m).
    pub goal: Vec2,
    /// Robot radius (m); the attractive charge sits at half-size + radius from the box centre.
    pub robot_radius: f64,
    /// Exponent β (paper: 60).
    pub beta: f64,
    /// Threshold ε for panel (d) (paper: 0.2).
    pub epsilon: f64,
    /// Half-width of the square view around the box (m).
    pub half_view: f64,
    /// Where the attractive charge sits (the task's `attractor`).
    pub attractor: potential::Attractor,
}

impl Default for PotentialFigure {
    fn default() -> Self {
        PotentialFigure {
            box_xy: (1.0, 0.8),
            box_size: 0.2,
            box_theta: 0.0,
            goal: (-1.8, -1.8),
            robot_radius: 0.1,
            beta: 60.0,
            epsilon: 0.2,
            half_view: 0.5,
            attractor: potential::Attractor::Behind,
        }
    }
}

impl PotentialFigure {
    /// The charge offset: box half-size + robot radius.
    pub fn offset(&self) -> f64 {
        0.5 * self.box_size + self.robot_radius
    }

    fn validate(&self) -> Result<()> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let fin = |p: Vec2| p.0.is_finite() && p.1.is_finite();
        if !fin(self.box_xy) || !fin(self.goal) || !self.box_theta.is_finite() {
            bail!("potential figure: box and goal positions must be finite");
        }
        if !(pos(self.box_size) && self.robot_radius.is_finite() && self.robot_radius >= 0.0) {
            bail!(
                "potential figure: box_size = {} must be > 0 and robot_radius = {} ≥ 0",
                self.box_size,
                self.robot_radius
            );
        }
        if !(pos(self.beta) && pos(self.half_view) && self.epsilon > 0.0 && self.epsilon < 1.0) {
            bail!(
                "potential figure: need beta > 0 (got {}), half_view > 0 (got {}), 0 < epsilon < 1 (got {})",
                self.beta,
                self.half_view,
                self.epsilon
            );
        }
        Ok(())
    }
}

/// Matplotlib's viridis at nine stops, linearly interpolated: t ∈ [0, 1] → RGB.
pub fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 82.0, 139.0],
        [44.0, 114.0, 142.0],
        [33.0, 145.0, 140.0],
        [40.0, 174.0, 128.0],
        [94.0, 201.0, 98.0],
        [173.0, 220.0, 48.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * 8.0;
    let i = (f.floor() as usize).min(7);
    let u = f - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (STOPS[i][k] + u * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    }
    c
}

fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("potential figure: {e}")
}

/// Clip the ray from `p` along `d` to the square view; returns the exit point.
fn ray_exit(p: Vec2, d: Vec2, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> Vec2 {
    let mut t = f64::INFINITY;
    if d.0 > 0.0 {
        t = t.min((x1 - p.0) / d.0);
    } else if d.0 < 0.0 {
        t = t.min((x0 - p.0) / d.0);
    }
    if d.1 > 0.0 {
        t = t.min((y1 - p.1) / d.1);
    } else if d.1 < 0.0 {
        t = t.min((y0 - p.1) / d.1);
    }
    if !t.is_finite() {
        t = 0.0;
    }
    (p.0 + t * d.0, p.1 + t * d.1)
}

/// Draw panels (b) field arrows, (c) heat map of (‖U‖/2)^β and (d) the region above ε, side by
/// side; each panel is `panel_px` square (plus titles).
pub fn render_potential(fig: &PotentialFigure, panel_px: u32) -> Result<RgbImage> {
    use plotters::prelude::*;
    fig.validate()?;
    let (w, h) = (panel_px * 3, panel_px + panel_px / 8);
    check_size(w, h, "potential figure")?;
    super::register_fonts();
    let mut img = RgbImage::new(w, h, [255, 255, 255]);
    let off = fig.offset();
    let (bx, by) = fig.box_xy;
    let a = potential::attractor_at(fig.attractor, fig.box_xy, fig.goal, off);
    let hv = fig.half_view;
    let view = (bx - hv, bx + hv, by - hv, by + hv);
    let font = (panel_px as f64 / 22.0).max(9.0);
    {
        let root = BitMapBackend::with_buffer(&mut img.data, (w, h)).into_drawing_area();
        let panels = root.split_evenly((1, 3));
        let titles = [
            "(b) field U (arrows ∝ |U|)".to_string(),
            format!("(c) (|U|/2)^β, β = {}", fig.beta),
            format!("(d) (|U|/2)^β > ε, ε = {}", fig.epsilon),
        ];
        for (k, panel) in panels.iter().enumerate() {
            let mut chart = ChartBuilder::on(panel)
                .caption(&titles[k], ("sans-serif", font * 1.1))
                .margin(6)
                .x_label_area_size(font * 2.0)
                .y_label_area_size(font * 2.8)
                .build_cartesian_2d(view.0..view.1, view.2..view.3)
                .map_err(pe)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_desc("x (m)")
                .y_desc("y (m)")
                .label_style(("sans-serif", font * 0.8))
                .axis_desc_style(("sans-serif", font * 0.85))
                .x_label_formatter(&|v| format!("{v:.1}"))
                .y_label_formatter(&|v| format!("{v:.1}"))
                .draw()
                .map_err(pe)?;
            let (pw, ph) = chart.plotting_area().dim_in_pixel();
            if k > 0 {
                // Evaluate the field at every pixel centre of the plotting area.
                let mut buf = Vec::with_capacity((pw * ph * 3) as usize);
                for py in 0..ph {
                    let y = view.3 - (py as f64 + 0.5) / ph as f64 * (2.0 * hv);
                    for px in 0..pw {
                        let x = view.0 + (px as f64 + 0.5) / pw as f64 * (2.0 * hv);
                        let m = potential::magnitude_beta_between((x, y), fig.box_xy, a, fig.beta);
                        let t = if k == 1 {
                            m
                        } else if m > fig.epsilon {
                            1.0
                        } else {
                            0.0
                        };
                        buf.extend_from_slice(&viridis(t));
                    }
                }
                let bm = BitMapElement::with_owned_buffer((view.0, view.3), (pw, ph), buf)
                    .ok_or_else(|| anyhow!("potential figure: heat map buffer size"))?;
                chart.draw_series(std::iter::once(bm)).map_err(pe)?;
            } else {
                // Arrows on a grid; length proportional to |U| (max 2 → one grid cell).
                let n = 15;
                let cell = 2.0 * hv / n as f64;
                let mut lines = Vec::new();
                for i in 0..n {
                    for j in 0..n {
                        let x = view.0 + (i as f64 + 0.5) * cell;
                        let y = view.2 + (j as f64 + 0.5) * cell;
                        let (ux, uy) = potential::field_between((x, y), fig.box_xy, a);
                        let m = ux.hypot(uy);
                        if m < 1e-9 {
                            continue;
                        }
                        let s = 0.45 * cell * m;
                        let (dx, dy) = (ux / m, uy / m);
                        let (tx, ty) = (x + s * dx, y + s * dy);
                        let (bx0, by0) = (x - s * dx, y - s * dy);
                        let head = 0.35 * s.max(0.25 * cell);
                        let c = viridis(0.15 + 0.7 * (m / 2.0));
                        let col = RGBColor(c[0], c[1], c[2]);
                        lines.push((vec![(bx0, by0), (tx, ty)], col));
                        for sgn in [-1.0, 1.0] {
                            let (hx, hy) =
                                (-dx * 0.866 - sgn * dy * 0.5, -dy * 0.866 + sgn * dx * 0.5);
                            lines.push((vec![(tx, ty), (tx + head * hx, ty + head * hy)], col));
                        }
                    }
                }
                chart
                    .draw_series(
                        lines
                            .into_iter()
                            .map(|(p, c)| PathElement::new(p, c.stroke_width(1))),
                    )
                    .map_err(pe)?;
            }
            // Box outline, box–goal line, charges and goal on every panel.
            let (c, s) = (fig.box_theta.cos(), fig.box_theta.sin());
            let hs = 0.5 * fig.box_size;
            let corners: Vec<Vec2> = [(-hs, -hs), (hs, -hs), (hs, hs), (-hs, hs), (-hs, -hs)]
                .iter()
                .map(|&(dx, dy)| (bx + c * dx - s * dy, by + s * dx + c * dy))
                .collect();
            let outline = if k == 0 { RGBColor(20, 120, 20) } else { WHITE };
            chart
                .draw_series(std::iter::once(PathElement::new(
                    corners,
                    outline.stroke_width(2),
                )))
                .map_err(pe)?;
            let to_goal = unit((fig.goal.0 - bx, fig.goal.1 - by));
            let inside = |p: Vec2| p.0 >= view.0 && p.0 <= view.1 && p.1 >= view.2 && p.1 <= view.3;
            let end = if inside(fig.goal) {
                fig.goal
            } else {
                ray_exit(fig.box_xy, to_goal, view)
            };
            let grey = if k == 0 {
                RGBColor(120, 120, 120)
            } else {
                RGBColor(200, 200, 200)
            };
            chart
                .draw_series(DashedLineSeries::new(
                    vec![fig.box_xy, end],
                    6,
                    4,
                    grey.stroke_width(1),
                ))
                .map_err(pe)?;
            let goal_label = if inside(fig.goal) { "goal" } else { "to goal" };
            let lab = (
                end.0 - 0.12 * hv * to_goal.0.signum().max(0.0),
                end.1 + 0.06 * hv,
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    goal_label,
                    lab,
                    ("sans-serif", font * 0.8).into_font().color(&grey),
                )))
                .map_err(pe)?;
            if inside(fig.goal) {
                chart
                    .draw_series(std::iter::once(Circle::new(fig.goal, 5, RED.filled())))
                    .map_err(pe)?;
            }
            // Repulsive (yellow) and attractive (blue) charges, as in the paper's Figure 5(b).
            // On the heat maps only rings, so the region between the charges stays visible.
            if k == 0 {
                chart
                    .draw_series([
                        Circle::new(fig.box_xy, 5, RGBColor(250, 200, 0).filled()),
                        Circle::new(a, 5, RGBColor(30, 90, 230).filled()),
                    ])
                    .map_err(pe)?;
            }
            chart
                .draw_series([
                    Circle::new(fig.box_xy, 5, RGBColor(250, 200, 0).stroke_width(2)),
                    Circle::new(a, 5, RGBColor(30, 90, 230).stroke_width(2)),
                ])
                .map_err(pe)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(img)
}

/// Write Figure 5 (three panels) as a PNG, atomically.
pub fn save_potential_png(path: &Path, fig: &PotentialFigure, panel_px: u32) -> Result<()> {
    render_potential(fig, panel_px)?.save_png(path)
}

#[cfg(test)]
mod tests;
