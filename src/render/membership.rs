//! Membership-function plots of a fuzzy engine (the paper's Figure 1): one picture per
//! input variable with every term drawn over the range and labelled, and one stem picture
//! per output variable with its Constant consequents.
use super::charts::{draw_grid, Grid, PALETTE};
use super::io::{check_size, PngImage, RgbImage};
use anyhow::{anyhow, bail, Result};
use forage_fuzzy::{Engine, TermKind};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Samples per curve: enough for smooth Gaussians at 1000 px.
const SAMPLES: usize = 800;

fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("membership plot: {e}")
}

fn colour(i: usize) -> RGBColor {
    let c = PALETTE[i % PALETTE.len()];
    RGBColor(c[0], c[1], c[2])
}

/// A membership plot's area.
type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// `text` in `col`, centred above `at`: a term's name over its plateau, a Constant's
/// value over its stem.
fn label(chart: &mut Chart, text: String, at: (f64, f64), size: f64, col: RGBColor) -> Result<()> {
    chart
        .draw_series(std::iter::once(Text::new(
            text,
            at,
            ("sans-serif", size)
                .into_font()
                .color(&col)
                .pos(Pos::new(HPos::Center, VPos::Bottom)),
        )))
        .map_err(pe)?;
    Ok(())
}

/// The plot area both kinds of picture share: caption, margins and a light grid with the
/// variable's axis label, over `x` × `y`.
fn axes<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: String,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: String,
    y_desc: &str,
    fs: f64,
) -> Result<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", fs))
        .margin(fs * 0.8)
        .x_label_area_size(fs * 2.6)
        .y_label_area_size(fs * 3.2)
        .build_cartesian_2d(x, y)
        .map_err(pe)?;
    let grid = Grid {
        light: RGBColor(238, 238, 238),
        ticks: None,
    };
    draw_grid(&mut chart, (&x_desc, y_desc), fs, grid).map_err(pe)?;
    Ok(chart)
}

/// A finite x extent: the variable's range, or the finite term parameters padded when the
/// range is infinite.
fn extent(range: (f64, f64), params: impl Iterator<Item = f64>) -> (f64, f64) {
    if range.0.is_finite() && range.1.is_finite() && range.0 < range.1 {
        return range;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in params.filter(|p| p.is_finite()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if range.0.is_finite() {
        lo = range.0;
    }
    if range.1.is_finite() {
        hi = range.1;
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    if hi <= lo {
        return (lo - 1.0, lo + 1.0);
    }
    let pad = 0.1 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The x-axis label: the description (it carries the unit) or the name, cut to fit.
fn axis_label(name: &str, description: &str, width: u32, fs: f64) -> String {
    let text = if description.is_empty() {
        name
    } else {
        description
    };
    // About half a font size per character in DejaVu Sans.
    let max = ((width as f64 * 0.9) / (fs * 0.9 * 0.5)) as usize;
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let cut: String = text.chars().take(max.saturating_sub(1)).collect();
        format!("{cut}…")
    }
}

/// Draw input variable `i`: every term as a curve over the range, its name at its peak.
pub fn render_input(engine: &Engine, i: usize, width: u32, height: u32) -> Result<RgbImage> {
    check_size(width, height, "membership plot")?;
    let v = engine
        .inputs()
        .get(i)
        .ok_or_else(|| anyhow!("no input variable #{i}"))?;
    let (x0, x1) = extent(
        v.range(),
        v.terms().iter().flat_map(|t| t.params().iter().copied()),
    );
    let curves: Vec<Vec<(f64, f64)>> = v
        .terms()
        .iter()
        .map(|t| {
            (0..=SAMPLES)
                .map(|k| {
                    let x = x0 + (x1 - x0) * k as f64 / SAMPLES as f64;
                    (x, t.membership(x))
                })
                .collect()
        })
        .collect();
    let top = curves
        .iter()
        .flatten()
        .map(|p| p.1)
        .filter(|y| y.is_finite())
        .fold(1.0f64, f64::max);
    super::register_fonts();
    let mut img = RgbImage::new(width, height, [255, 255, 255]);
    let fs = (height as f64 / 22.0).clamp(10.0, 30.0);
    {
        let root = BitMapBackend::with_buffer(&mut img.data, (width, height)).into_drawing_area();
        let mut chart = axes(
            &root,
            format!("input {}", v.name()),
            x0..x1,
            0.0..top * 1.18,
            axis_label(v.name(), v.description(), width, fs),
            "membership",
            fs,
        )?;
        let mut last_label: Option<(f64, usize)> = None;
        for (k, (t, pts)) in v.terms().iter().zip(&curves).enumerate() {
            let col = colour(k);
            let finite: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1.is_finite()).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    finite.clone(),
                    col.stroke_width(3),
                )))
                .map_err(pe)?;
            // Label at the middle of the plateau (where the curve is within 0.1% of its top).
            let peak = finite.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let plateau: Vec<f64> = finite
                .iter()
                .filter(|p| p.1 >= peak - 1e-3 * peak.abs().max(1e-12))
                .map(|p| p.0)
                .collect();
            if plateau.is_empty() {
                continue;
            }
            // Keep labels off the frame: a plateau at the edge would clip its name.
            let lx = (0.5 * (plateau[0] + plateau[plateau.len() - 1]))
                .clamp(x0 + 0.04 * (x1 - x0), x1 - 0.04 * (x1 - x0));
            // Raise a label that would collide with its neighbour.
            let level = match last_label {
                Some((px, lvl)) if (lx - px).abs() < 0.09 * (x1 - x0) => (lvl + 1) % 2,
                _ => 0,
            };
            last_label = Some((lx, level));
            let ly = peak + top * (0.02 + 0.07 * level as f64);
            label(&mut chart, t.name().to_string(), (lx, ly), fs * 0.9, col)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(img)
}

/// Draw output variable `o`: a stem of height 1 at each Constant, labelled; Linear terms
/// (input-dependent) are listed in the caption instead.
pub fn render_output(engine: &Engine, o: usize, width: u32, height: u32) -> Result<RgbImage> {
    check_size(width, height, "membership plot")?;
    let v = engine
        .outputs()
        .get(o)
        .ok_or_else(|| anyhow!("no output variable #{o}"))?;
    let consts: Vec<(&str, f64)> = v
        .terms()
        .iter()
        .filter(|t| t.kind() == TermKind::Constant)
        .filter_map(|t| t.params().first().map(|&c| (t.name(), c)))
        .filter(|(_, c)| c.is_finite())
        .collect();
    let linear: Vec<&str> = v
        .terms()
        .iter()
        .filter(|t| t.kind() == TermKind::Linear)
        .map(|t| t.name())
        .collect();
    if consts.is_empty() && linear.is_empty() {
        bail!("output '{}' has no terms to draw", v.name());
    }
    let (x0, x1) = extent((f64::NAN, f64::NAN), consts.iter().map(|c| c.1));
    let (x0, x1) = {
        let (r0, r1) = v.range();
        let lo = if r0.is_finite() { r0.min(x0) } else { x0 };
        let hi = if r1.is_finite() { r1.max(x1) } else { x1 };
        let pad = 0.06 * (hi - lo);
        (lo - pad, hi + pad)
    };
    super::register_fonts();
    let mut img = RgbImage::new(width, height, [255, 255, 255]);
    let fs = (height as f64 / 22.0).clamp(10.0, 30.0);
    {
        let root = BitMapBackend::with_buffer(&mut img.data, (width, height)).into_drawing_area();
        let mut title = format!("output {}", v.name());
        if !linear.is_empty() {
            title.push_str(&format!(" (Linear: {})", linear.join(", ")));
        }
        let mut chart = axes(
            &root,
            title,
            x0..x1,
            0.0..1.3,
            axis_label(v.name(), v.description(), width, fs),
            "degree",
            fs,
        )?;
        let mut sorted = consts.clone();
        sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut prev: Option<(f64, usize)> = None;
        for (name, c) in &sorted {
            let k = consts.iter().position(|x| x.0 == *name).unwrap_or(0);
            let col = colour(k);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(*c, 0.0), (*c, 1.0)],
                    col.stroke_width(4),
                )))
                .map_err(pe)?;
            chart
                .draw_series(std::iter::once(Circle::new((*c, 1.0), 6, col.filled())))
                .map_err(pe)?;
            let level = match prev {
                Some((px, l)) if (c - px).abs() < 0.08 * (x1 - x0) => (l + 1) % 2,
                _ => 0,
            };
            prev = Some((*c, level));
            let at = (*c, 1.05 + 0.11 * level as f64);
            label(&mut chart, format!("{name} = {c}"), at, fs * 0.85, col)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(img)
}

/// Write one PNG per variable into `dir` (`input_<name>.png`, `output_<name>.png`);
/// returns the paths written.
pub fn plot_engine(engine: &Engine, dir: &Path, width: u32, height: u32) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow!("creating {}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for (i, v) in engine.inputs().iter().enumerate() {
        let p = dir.join(format!("input_{}.png", v.name()));
        render_input(engine, i, width, height)?.save_png(&p)?;
        out.push(p);
    }
    for (o, v) in engine.outputs().iter().enumerate() {
        let p = dir.join(format!("output_{}.png", v.name()));
        render_output(engine, o, width, height)?.save_png(&p)?;
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
