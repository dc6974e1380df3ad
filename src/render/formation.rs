//! The paper's Figure 2: the U formation — robots on a circle of radius C, an opening α centred on
//! the formation heading, and β = (2π − α)/n between neighbouring robots.
//!
//! The slot positions are an input (the swarm module owns the real slot layout and assignment);
//! [`u_slots`] gives the symmetric layout for a diagram when no swarm is at hand.
use super::io::{check_size, PngImage, RgbImage};
use anyhow::{anyhow, bail, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::f64::consts::{PI, TAU};
use std::path::Path;

/// A point (m).
pub type Point = (f64, f64);

/// What the diagram shows.
#[derive(Clone, Debug, PartialEq)]
pub struct FormationDiagram {
    /// Robot slots (m), in order around the circle.
    pub slots: Vec<Point>,
    /// Formation centre x (m).
    pub x: f64,
    /// Formation centre y (m).
    pub y: f64,
    /// Heading (rad); the opening is centred on it.
    pub theta: f64,
    /// Circle radius C (m).
    pub radius: f64,
    /// Opening α (rad).
    pub alpha: f64,
    /// Robot radius (m), for the discs.
    pub robot_radius: f64,
    /// Picture side (px; the diagram is square).
    pub size_px: u32,
}

/// Slots of `n` robots on the circle, leaving the opening α centred on θ: slot k at angle
/// θ + α/2 + β/2 + kβ, β = (2π − α)/n (the layout of `swarm::Formation`).
pub fn u_slots(x: f64, y: f64, theta: f64, radius: f64, alpha: f64, n: usize) -> Vec<Point> {
    let beta = (TAU - alpha) / n.max(1) as f64;
    (0..n)
        .map(|k| {
            let a = theta + alpha / 2.0 + beta / 2.0 + k as f64 * beta;
            (x + radius * a.cos(), y + radius * a.sin())
        })
        .collect()
}

fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("formation diagram: {e}")
}

fn arc(c: Point, r: f64, a0: f64, a1: f64) -> Vec<Point> {
    let n = ((a1 - a0).abs() / TAU * 120.0).ceil().max(2.0) as usize;
    (0..=n)
        .map(|i| {
            let a = a0 + (a1 - a0) * i as f64 / n as f64;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

/// The diagram's plot area.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draw the diagram into an RGB image.
pub fn render_formation(d: &FormationDiagram) -> Result<RgbImage> {
    let fin = |v: f64| v.is_finite();
    if !(fin(d.x) && fin(d.y) && fin(d.theta) && fin(d.radius) && d.radius > 0.0) {
        bail!(
            "formation diagram: pose must be finite and radius > 0 (radius = {})",
            d.radius
        );
    }
    if !(fin(d.alpha) && (0.0..TAU).contains(&d.alpha)) {
        bail!("formation diagram: alpha = {} must be in [0, 2π)", d.alpha);
    }
    if d.slots.iter().any(|p| !(fin(p.0) && fin(p.1))) {
        bail!("formation diagram: slot positions must be finite");
    }
    let s = d.size_px;
    check_size(s, s, "formation diagram")?;
    super::register_fonts();
    let mut img = RgbImage::new(s, s, [255, 255, 255]);
    let c = (d.x, d.y);
    let span = 1.45 * d.radius;
    let fs = (s as f64 / 30.0).max(10.0);
    {
        let root = BitMapBackend::with_buffer(&mut img.data, (s, s)).into_drawing_area();
        let n = d.slots.len();
        let beta = (TAU - d.alpha) / n.max(1) as f64;
        let title = format!(
            "U formation: n = {n}, α = {:.0}°, β = (2π − α)/n = {:.1}°",
            d.alpha.to_degrees(),
            beta.to_degrees()
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", fs))
            .margin(fs * 0.5)
            .build_cartesian_2d(d.x - span..d.x + span, d.y - span..d.y + span)
            .map_err(pe)?;
        let (pw, _) = chart.plotting_area().dim_in_pixel();
        let px_per_m = pw as f64 / (2.0 * span);
        let grey = RGBColor(130, 130, 130);
        let ink = RGBColor(40, 40, 40);
        let text = |t: &str, p: Point, h: HPos, v: VPos, size: f64, col: RGBColor| {
            Text::new(
                t.to_string(),
                p,
                ("sans-serif", size)
                    .into_font()
                    .color(&col)
                    .pos(Pos::new(h, v)),
            )
        };

        // The circle (dashed) and its centre.
        chart
            .draw_series(DashedLineSeries::new(
                arc(c, d.radius, 0.0, TAU),
                8,
                5,
                grey.stroke_width(1),
            ))
            .map_err(pe)?;
        chart
            .draw_series(std::iter::once(Circle::new(c, 3, ink.filled())))
            .map_err(pe)?;

        // Heading arrow through the opening.
        let (ht, hn) = (
            (d.theta.cos(), d.theta.sin()),
            (-d.theta.sin(), d.theta.cos()),
        );
        let tip = (c.0 + 1.3 * d.radius * ht.0, c.1 + 1.3 * d.radius * ht.1);
        let head = 0.08 * d.radius;
        let arrow = vec![
            vec![c, tip],
            vec![
                tip,
                (
                    tip.0 - head * (ht.0 + 0.5 * hn.0),
                    tip.1 - head * (ht.1 + 0.5 * hn.1),
                ),
            ],
            vec![
                tip,
                (
                    tip.0 - head * (ht.0 - 0.5 * hn.0),
                    tip.1 - head * (ht.1 - 0.5 * hn.1),
                ),
            ],
        ];
        chart
            .draw_series(
                arrow
                    .into_iter()
                    .map(|p| PathElement::new(p, ink.stroke_width(2))),
            )
            .map_err(pe)?;
        chart
            .draw_series(std::iter::once(text(
                "heading",
                (
                    tip.0 + 0.04 * d.radius * hn.0,
                    tip.1 + 0.04 * d.radius * hn.1,
                ),
                HPos::Center,
                VPos::Bottom,
                fs * 0.8,
                ink,
            )))
            .map_err(pe)?;

        // α and β are marked alike: an arc about the centre and the symbol beside it,
        // at radii given as fractions of C.
        let mark = |chart: &mut Chart,
                    (arc_r, a0, a1): (f64, f64, f64),
                    symbol: &str,
                    (label_r, at): (f64, f64),
                    colour: RGBColor|
         -> Result<()> {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    arc(c, arc_r * d.radius, a0, a1),
                    colour.stroke_width(2),
                )))
                .map_err(pe)?;
            chart
                .draw_series(std::iter::once(text(
                    symbol,
                    (
                        c.0 + label_r * d.radius * at.cos(),
                        c.1 + label_r * d.radius * at.sin(),
                    ),
                    HPos::Center,
                    VPos::Center,
                    fs * 1.2,
                    colour,
                )))
                .map_err(pe)?;
            Ok(())
        };

        // The opening α: two radial lines and an arc, centred on the heading.
        let blue = RGBColor(31, 100, 220);
        let (a0, a1) = (d.theta - d.alpha / 2.0, d.theta + d.alpha / 2.0);
        for a in [a0, a1] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![c, (c.0 + d.radius * a.cos(), c.1 + d.radius * a.sin())],
                    blue.stroke_width(1),
                )))
                .map_err(pe)?;
        }
        if d.alpha > 0.0 {
            // Off the heading arrow, inside the wedge.
            let la = d.theta + 0.33 * d.alpha;
            mark(&mut chart, (0.3, a0, a1), "α", (0.4, la), blue)?;
        }

        // β between the first two robots, measured at the centre.
        let green = RGBColor(20, 130, 60);
        if n >= 2 {
            let ang = |p: Point| (p.1 - c.1).atan2(p.0 - c.0);
            let b0 = ang(d.slots[0]);
            let mut b1 = ang(d.slots[1]);
            // Go the short way round from slot 0 to slot 1.
            while b1 - b0 > PI {
                b1 -= TAU;
            }
            while b1 - b0 < -PI {
                b1 += TAU;
            }
            for p in [d.slots[0], d.slots[1]] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![c, p],
                        green.stroke_width(1),
                    )))
                    .map_err(pe)?;
            }
            let lb = 0.5 * (b0 + b1);
            mark(&mut chart, (0.55, b0, b1), "β", (0.68, lb), green)?;
        }

        // The radius C, to the robot farthest from slot 0 (so it does not overlap β).
        if let Some(&far) = d.slots.last().filter(|_| n >= 3) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![c, far],
                    ink.stroke_width(1),
                )))
                .map_err(pe)?;
            let mid = (0.5 * (c.0 + far.0), 0.5 * (c.1 + far.1));
            chart
                .draw_series(std::iter::once(text(
                    "C",
                    mid,
                    HPos::Left,
                    VPos::Bottom,
                    fs,
                    ink,
                )))
                .map_err(pe)?;
        }

        // Robots R1..Rn, red discs with labels outside the circle.
        let r_px = ((d.robot_radius * px_per_m).round() as i32).max(3);
        let red = RGBColor(214, 39, 40);
        chart
            .draw_series(d.slots.iter().map(|&p| Circle::new(p, r_px, red.filled())))
            .map_err(pe)?;
        chart
            .draw_series(
                d.slots
                    .iter()
                    .map(|&p| Circle::new(p, r_px, RGBColor(90, 10, 10).stroke_width(1))),
            )
            .map_err(pe)?;
        for (k, &p) in d.slots.iter().enumerate() {
            let (dx, dy) = (p.0 - c.0, p.1 - c.1);
            let l = dx.hypot(dy).max(1e-9);
            let off = d.robot_radius + 0.12 * d.radius;
            let q = (p.0 + off * dx / l, p.1 + off * dy / l);
            chart
                .draw_series(std::iter::once(text(
                    &format!("R{}", k + 1),
                    q,
                    HPos::Center,
                    VPos::Center,
                    fs * 0.8,
                    ink,
                )))
                .map_err(pe)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(img)
}

/// Draw the diagram and write it as a PNG, atomically.
pub fn save_formation_png(path: &Path, d: &FormationDiagram) -> Result<()> {
    render_formation(d)?.save_png(path)
}

#[cfg(test)]
mod tests;
