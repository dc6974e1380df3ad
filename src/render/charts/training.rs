//! The training curve (the paper's Figure 6): reward per iteration, every
//! iteration faint and a rolling mean over it solid, the validation success on
//! a second axis where the run validated, and the iteration the shipped policy
//! comes from marked. Title and legend sit in a strip above the plot.
use super::{bitmap_of, save_svg, svg_of, Marker};
use super::{draw_header, draw_markers, draw_mesh, fmt_tick, header_layout, pe, rgb};
use super::{BarLayout, PALETTE};
use crate::render::io::{PngImage, RgbImage};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// What a training curve shows.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingFigure {
    /// Caption (names the strategy, from the run's own record).
    pub title: String,
    /// (iteration, mean reward, max reward) per logged iteration.
    pub points: Vec<(f64, f64, f64)>,
    /// (iteration, validation success in [0, 1] of the policy kept as best
    /// so far) where the run validated.
    pub validation: Vec<(f64, f64)>,
    /// The iteration the shipped policy comes from.
    pub marker: Option<Marker>,
    /// Picture width (px).
    pub width: u32,
    /// Picture height (px).
    pub height: u32,
}

impl Default for TrainingFigure {
    fn default() -> Self {
        TrainingFigure {
            title: String::new(),
            points: Vec::new(),
            validation: Vec::new(),
            marker: None,
            width: 800,
            height: 500,
        }
    }
}

/// The rolling mean's window for `n` iterations: a twentieth of the run, at
/// least 5 (so a short run is smoothed too) and never more than the run.
pub fn window_for(n: usize) -> usize {
    (n / 20).max(5).min(n.max(1))
}

/// The trailing mean over the last `window` finite values at each index (NaN
/// where none of them is finite yet).
pub fn rolling_mean(ys: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    (0..ys.len())
        .map(|i| {
            let lo = (i + 1).saturating_sub(w);
            let (sum, k) = ys[lo..=i]
                .iter()
                .filter(|y| y.is_finite())
                .fold((0.0, 0usize), |(s, k), y| (s + y, k + 1));
            if k == 0 {
                f64::NAN
            } else {
                sum / k as f64
            }
        })
        .collect()
}

const MEAN: usize = 0;
const MAX: usize = 1;
const VALIDATION: usize = 2;

/// The legend's entries and the picture's layout.
pub(crate) fn layout(f: &TrainingFigure) -> (Vec<String>, BarLayout) {
    let mut names = vec!["mean reward".to_string(), "best candidate".to_string()];
    if !f.validation.is_empty() {
        names.push("validation success, best policy so far (right axis)".into());
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let lay = header_layout(f.width, f.height, true, &refs);
    (names, lay)
}

/// Draw the training figure on any plotters backend.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &TrainingFigure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let finite = |v: &f64| v.is_finite();
    let xs = f.points.iter().map(|p| p.0).filter(finite);
    let (x0, x1) = super::extent(xs)
        .ok_or_else(|| anyhow!("training curve '{}': no finite iterations", f.title))?;
    let ys = f.points.iter().flat_map(|p| [p.1, p.2]);
    let (a, b) = super::extent(ys)
        .ok_or_else(|| anyhow!("training curve '{}': no finite rewards", f.title))?;
    let pad = 0.05 * (b - a);
    let (y0, y1) = (a - pad, b + pad);
    super::super::register_fonts();
    let (names, lay) = layout(f);
    let fs = lay.font;
    let (head, body) = root.split_vertically(lay.header[3]);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let colours: Vec<RGBColor> = (0..names.len()).map(|j| rgb(PALETTE[j])).collect();
    let w = window_for(f.points.len());
    let subtitle = format!("faint: every iteration; solid: the mean of the last {w}");
    draw_header(&head, &lay, &f.title, &subtitle, &refs, &colours)?;
    let mut chart = ChartBuilder::on(&body)
        .margin(fs * 0.8)
        .x_label_area_size(fs * 2.8)
        .y_label_area_size(fs * 4.5)
        .right_y_label_area_size(if f.validation.is_empty() {
            0.0
        } else {
            fs * 4.0
        })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(pe)?
        // Up to 110 %, so that a run at 100 % leaves the marker's label clear.
        .set_secondary_coord(x0..x1, 0.0..110.0);
    draw_mesh(&mut chart, "iteration", "reward", fs)?;
    for (k, pick) in [(MEAN, 1usize), (MAX, 2)] {
        let col = rgb(PALETTE[k]);
        let raw: Vec<f64> = f
            .points
            .iter()
            .map(|p| if pick == 1 { p.1 } else { p.2 })
            .collect();
        let pts = |ys: &[f64]| -> Vec<(f64, f64)> {
            f.points
                .iter()
                .zip(ys)
                .filter(|(p, y)| p.0.is_finite() && y.is_finite())
                .map(|(p, y)| (p.0, y.clamp(y0, y1)))
                .collect()
        };
        chart
            .draw_series(LineSeries::new(pts(&raw), col.mix(0.3).stroke_width(1)))
            .map_err(pe)?;
        chart
            .draw_series(LineSeries::new(
                pts(&rolling_mean(&raw, w)),
                col.stroke_width(2),
            ))
            .map_err(pe)?;
    }
    if !f.validation.is_empty() {
        let col = rgb(PALETTE[VALIDATION]);
        chart
            .configure_secondary_axes()
            .y_desc("validation success (%)")
            .label_style(("sans-serif", fs * 0.8))
            .axis_desc_style(("sans-serif", fs * 0.9))
            .y_label_formatter(&|v| {
                if *v <= 100.0 {
                    fmt_tick(*v)
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(pe)?;
        let pts: Vec<(f64, f64)> = f
            .validation
            .iter()
            .filter(|(x, v)| x.is_finite() && v.is_finite())
            .map(|&(x, v)| (x, (100.0 * v).clamp(0.0, 100.0)))
            .collect();
        chart
            .draw_secondary_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
            .map_err(pe)?;
        // Dots where they can be told apart; a long run's are a line already.
        if pts.len() <= 60 {
            chart
                .draw_secondary_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, (fs * 0.2) as i32, col.filled())),
                )
                .map_err(pe)?;
        }
    }
    draw_markers(&mut chart, f.marker.as_slice(), (x0, x1), (y0, y1), fs)?;
    root.present().map_err(pe)?;
    Ok(())
}

/// The training figure as an RGB image.
pub fn render_training(f: &TrainingFigure) -> Result<RgbImage> {
    bitmap_of((f.width, f.height), "training curve", |r| draw(r, f))
}

/// Write the training figure as a PNG and an SVG beside it, atomically.
pub fn training_curve(path: &Path, f: &TrainingFigure) -> Result<()> {
    render_training(f)?.save_png(path)?;
    save_svg(
        path,
        &svg_of((f.width, f.height), "training curve", |r| draw(r, f))?,
    )
}
