//! Charts with plotters (bitmap backend, embedded font): line charts for training curves and
//! return-vs-steps comparisons (optional shaded bands and vertical markers — the paper's
//! Figure 6) and grouped bar charts for sweeps (ours vs the paper — Tables 2–4 as pictures).
//! Every `save`/chart function writes its PNG, and an SVG of the same name beside it, atomically.
use super::io::{check_size, PngImage, RgbImage};
use anyhow::{anyhow, bail, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, KeyPointWeight, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// Series colours (matplotlib's tab10 order).
pub const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("chart: {e}")
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// One named line, optionally with a shaded band (e.g. min–max or mean ± std).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// (x, y) points, in x order.
    pub points: Vec<(f64, f64)>,
    /// (x, low, high) of the shaded band; empty for none.
    pub band: Vec<(f64, f64, f64)>,
    /// Colour; `None` takes the next one of [`PALETTE`].
    pub colour: Option<[u8; 3]>,
}

impl Series {
    /// A plain line from (x, y) points.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
            ..Series::default()
        }
    }
}

/// What a shaded band around a mean shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BandKind {
    /// From the smallest to the largest run.
    MinMax,
    /// Mean ± one (population) standard deviation.
    Std,
}

/// The mean of several runs sampled at the same x, with a band; runs shorter than `xs` simply
/// stop contributing. Points where no run has a finite value are left out.
pub fn mean_with_band(
    name: impl Into<String>,
    xs: &[f64],
    runs: &[Vec<f64>],
    kind: BandKind,
) -> Series {
    centre_with_band(name, xs, runs, |v| {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let (lo, hi) = match kind {
            BandKind::MinMax => (v[0], v[v.len() - 1]),
            BandKind::Std => {
                let sd = (v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n).sqrt();
                (mean - sd, mean + sd)
            }
        };
        (mean, lo, hi)
    })
}

/// The median of several runs sampled at the same x, with a min–max band (for a
/// few runs of skewed outcomes, where a mean would hide a failed seed); like
/// [`mean_with_band`] otherwise.
pub fn median_with_band(name: impl Into<String>, xs: &[f64], runs: &[Vec<f64>]) -> Series {
    centre_with_band(name, xs, runs, |v| {
        let n = v.len();
        let m = if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        };
        (m, v[0], v[n - 1])
    })
}

/// One point per x with a finite value in some run: `f` of the runs' finite
/// values there, sorted ascending, gives (centre, band low, band high).
fn centre_with_band(
    name: impl Into<String>,
    xs: &[f64],
    runs: &[Vec<f64>],
    f: impl Fn(&[f64]) -> (f64, f64, f64),
) -> Series {
    let mut s = Series::new(name, Vec::new());
    for (i, &x) in xs.iter().enumerate() {
        let mut v: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.get(i).copied())
            .filter(|v| v.is_finite())
            .collect();
        if v.is_empty() || !x.is_finite() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let (c, lo, hi) = f(&v);
        s.points.push((x, c));
        s.band.push((x, lo, hi));
    }
    s
}

/// A vertical dashed line with a label (e.g. "learned to push" on a training curve).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Where (x units).
    pub x: f64,
    /// Text beside the line.
    pub label: String,
}

/// A line chart: several named series, optional bands and vertical markers.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Caption on top.
    pub title: String,
    /// X axis description.
    pub x_label: String,
    /// Y axis description.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Vertical markers.
    pub markers: Vec<Marker>,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Picture width (px).
    pub width: u32,
    /// Picture height (px).
    pub height: u32,
}

impl Default for LineChart {
    fn default() -> Self {
        LineChart {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            markers: Vec::new(),
            y_range: None,
            width: 800,
            height: 500,
        }
    }
}

/// [min, max] of finite values, widened when degenerate.
fn extent(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-12 {
            0.05 * lo.abs()
        } else {
            1.0
        };
        return Some((lo - d, hi + d));
    }
    Some((lo, hi))
}

fn finite2(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// Draw with `draw` into a white `w` × `h` RGB image.
fn bitmap_of(
    (w, h): (u32, u32),
    what: &str,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<RgbImage> {
    check_size(w, h, what)?;
    let mut img = RgbImage::new(w, h, [255, 255, 255]);
    draw(&BitMapBackend::with_buffer(&mut img.data, (w, h)).into_drawing_area())?;
    Ok(img)
}

/// Draw with `draw` on a white `w` × `h` SVG; returns its text.
fn svg_of(
    (w, h): (u32, u32),
    what: &str,
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
) -> Result<String> {
    check_size(w, h, what)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        draw(&root)?;
    }
    Ok(svg)
}

/// Draw a line chart into an RGB image.
pub fn render_line_chart(c: &LineChart) -> Result<RgbImage> {
    bitmap_of((c.width, c.height), "line chart", |r| draw_line_chart(r, c))
}

/// Draw a line chart as SVG text (vector: for papers and slides).
pub fn render_line_chart_svg(c: &LineChart) -> Result<String> {
    svg_of((c.width, c.height), "line chart", |r| draw_line_chart(r, c))
}

/// The series a line chart's legend names (those with a name), with their index.
fn named_series(c: &LineChart) -> impl Iterator<Item = (usize, &Series)> {
    c.series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
}

/// Series `i`'s colour: its own, or the palette's `i`-th.
fn series_colour(i: usize, s: &Series) -> RGBColor {
    rgb(s.colour.unwrap_or(PALETTE[i % PALETTE.len()]))
}

/// Where a line chart's title and legend go: a strip above the plot, as for
/// the bar charts, so the legend never covers a line or a band.
pub fn line_layout(c: &LineChart) -> BarLayout {
    let names: Vec<&str> = named_series(c).map(|(_, s)| s.name.as_str()).collect();
    header_layout(c.width, c.height, false, &names)
}

/// Draw a line chart on any plotters backend.
fn draw_line_chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &LineChart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let xs = c.series.iter().flat_map(|s| {
        s.points
            .iter()
            .map(|p| p.0)
            .chain(s.band.iter().map(|b| b.0))
    });
    let (x0, x1) =
        extent(xs).ok_or_else(|| anyhow!("line chart '{}': no finite data points", c.title))?;
    let (y0, y1) = match c.y_range {
        Some((a, b)) if a.is_finite() && b.is_finite() && a < b => (a, b),
        Some((a, b)) => bail!(
            "line chart '{}': y_range ({a}, {b}) must be finite with low < high",
            c.title
        ),
        None => {
            let ys = c.series.iter().flat_map(|s| {
                s.points
                    .iter()
                    .map(|p| p.1)
                    .chain(s.band.iter().flat_map(|b| [b.1, b.2]))
            });
            let (a, b) =
                extent(ys).ok_or_else(|| anyhow!("line chart '{}': no finite y", c.title))?;
            let pad = 0.05 * (b - a);
            (a - pad, b + pad)
        }
    };
    super::register_fonts();
    let lay = line_layout(c);
    let fs = lay.font;
    let (head, body) = root.split_vertically(lay.header[3]);
    let named: Vec<(usize, &Series)> = named_series(c).collect();
    let names: Vec<&str> = named.iter().map(|(_, s)| s.name.as_str()).collect();
    let colours: Vec<RGBColor> = named.iter().map(|&(i, s)| series_colour(i, s)).collect();
    draw_header(&head, &lay, &c.title, "", &names, &colours)?;
    {
        let mut chart = ChartBuilder::on(&body)
            .margin(fs * 0.8)
            .x_label_area_size(fs * 2.8)
            .y_label_area_size(fs * 4.5)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(pe)?;
        draw_mesh(&mut chart, &c.x_label, &c.y_label, fs)?;
        for (i, s) in c.series.iter().enumerate() {
            let col = series_colour(i, s);
            let band: Vec<_> = s
                .band
                .iter()
                .filter(|b| b.0.is_finite() && b.1.is_finite() && b.2.is_finite())
                .map(|&(x, lo, hi)| (x, lo.clamp(y0, y1), hi.clamp(y0, y1)))
                .collect();
            if band.len() >= 2 {
                let mut poly: Vec<(f64, f64)> = band.iter().map(|b| (b.0, b.2)).collect();
                poly.extend(band.iter().rev().map(|b| (b.0, b.1)));
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, col.mix(0.2).filled())))
                    .map_err(pe)?;
            }
            let pts: Vec<_> = s
                .points
                .iter()
                .filter(|p| finite2(p))
                .map(|&(x, y)| (x, y.clamp(y0, y1)))
                .collect();
            if pts.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(pts[0], 3, col.filled())))
            } else {
                chart.draw_series(std::iter::once(PathElement::new(pts, col.stroke_width(2))))
            }
            .map_err(pe)?;
        }
        draw_markers(&mut chart, &c.markers, (x0, x1), (y0, y1), fs)?;
        root.present().map_err(pe)?;
    }
    Ok(())
}

/// The grid, ticks and axis names of a line chart (and of the training figure).
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_desc: &str,
    y_desc: &str,
    fs: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let grid = Grid {
        light: RGBColor(235, 235, 235),
        ticks: Some(fmt_tick),
    };
    draw_grid(chart, (x_desc, y_desc), fs, grid).map_err(pe)
}

/// How a chart's grid differs between the line charts and the membership plots.
pub(super) struct Grid {
    /// The minor lines' colour.
    pub light: RGBColor,
    /// The tick labels' format; None keeps plotters' own.
    pub ticks: Option<fn(f64) -> String>,
}

/// The grid, ticks and axis names of every chart forage plots (one style, so the
/// pictures match); the caller names the error.
pub(super) fn draw_grid<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    (x_desc, y_desc): (&str, &str),
    fs: f64,
    grid: Grid,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let format = grid.ticks.map(|t| move |v: &f64| t(*v));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", fs * 0.8))
        .axis_desc_style(("sans-serif", fs * 0.9))
        .light_line_style(grid.light)
        .bold_line_style(RGBColor(215, 215, 215));
    if let Some(f) = &format {
        mesh.x_label_formatter(f).y_label_formatter(f);
    }
    mesh.draw()
}

/// Vertical dashed markers with their labels, on a chart spanning
/// `x0..x1` × `y0..y1` (the line chart's and the training figure's).
fn draw_markers<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    markers: &[Marker],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    fs: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    for m in markers.iter().filter(|m| m.x.is_finite()) {
        let grey = RGBColor(80, 80, 80);
        // Label on the side with room, so a marker near the right edge stays readable.
        let right = m.x > x0 + 0.6 * (x1 - x0);
        let h = if right {
            plotters::style::text_anchor::HPos::Right
        } else {
            plotters::style::text_anchor::HPos::Left
        };
        // A little clear of the dashed line, so it does not cut the text.
        let gap = 0.008 * (x1 - x0);
        let tx = if right { m.x - gap } else { m.x + gap };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(m.x, y0), (m.x, y1)],
                6,
                4,
                grey.stroke_width(1),
            ))
            .map_err(pe)?;
        chart
            .draw_series(std::iter::once(Text::new(
                m.label.clone(),
                (tx, y1),
                ("sans-serif", fs * 0.8).into_font().color(&grey).pos(
                    plotters::style::text_anchor::Pos::new(
                        h,
                        plotters::style::text_anchor::VPos::Top,
                    ),
                ),
            )))
            .map_err(pe)?;
    }
    Ok(())
}

/// Tick labels: integers without decimals, large numbers in k/M, others with 3 significant digits.
fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if a >= 1e4 {
        format!("{:.0}k", v / 1e3)
    } else if (v - v.round()).abs() < 1e-9 {
        format!("{:.0}", v)
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Draw a line chart and write it as a PNG and, beside it, an SVG of the same
/// name (`curve.png`, `curve.svg`), each atomically.
pub fn line_chart(path: &Path, c: &LineChart) -> Result<()> {
    render_line_chart(c)?.save_png(path)?;
    save_svg(path, &render_line_chart_svg(c)?)
}

/// Write `svg` atomically beside the PNG `png_path` (same stem, `.svg`).
fn save_svg(png_path: &Path, svg: &str) -> Result<()> {
    let p = png_path.with_extension("svg");
    super::io::write_atomic(&p, svg.as_bytes())
}

/// One group of bars across the categories (e.g. "ours" or "paper"); `None` = no value.
#[derive(Clone, Debug, PartialEq)]
pub struct BarGroup {
    /// Legend name.
    pub name: String,
    /// One value per category.
    pub values: Vec<Option<f64>>,
    /// One (low, high) interval per category, drawn as a whisker on its bar
    /// (e.g. a 95 % Wilson interval); empty for none.
    pub intervals: Vec<Option<(f64, f64)>>,
}

/// A grouped bar chart: for every category one bar per group, side by side.
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    /// Caption on top.
    pub title: String,
    /// A smaller line under the caption (e.g. the episodes a bar stands for); empty for none.
    pub subtitle: String,
    /// X axis description (the swept parameter).
    pub x_label: String,
    /// Y axis description.
    pub y_label: String,
    /// Category names (e.g. "0.5 kg").
    pub categories: Vec<String>,
    /// The groups (e.g. ours, paper).
    pub groups: Vec<BarGroup>,
    /// Fixed y range (e.g. 0..100 for success %); `None` = 0..max·1.15.
    pub y_range: Option<(f64, f64)>,
    /// Print each value above its bar.
    pub value_labels: bool,
    /// Picture width (px).
    pub width: u32,
    /// Picture height (px).
    pub height: u32,
}

impl Default for BarChart {
    fn default() -> Self {
        BarChart {
            title: String::new(),
            subtitle: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            categories: Vec::new(),
            groups: Vec::new(),
            y_range: None,
            value_labels: true,
            width: 800,
            height: 500,
        }
    }
}

/// An x axis of `n` categories at 0, 1, …, n−1, spanning [−0.5, n − 0.5]; its key points are
/// exactly the category centres, so every category gets its own tick label.
struct CategoryAxis {
    n: usize,
}

impl Ranged for CategoryAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v + 0.5) / self.n as f64;
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        match hint.weight() {
            KeyPointWeight::Bold => (0..self.n).map(|i| i as f64).collect(),
            KeyPointWeight::Any => Vec::new(),
        }
    }
    fn range(&self) -> Range<f64> {
        -0.5..self.n as f64 - 0.5
    }
}

/// Draw a grouped bar chart into an RGB image.
pub fn render_grouped_bar_chart(c: &BarChart) -> Result<RgbImage> {
    bitmap_of((c.width, c.height), "bar chart", |r| {
        draw_grouped_bar_chart(r, c)
    })
}

/// Draw a grouped bar chart as SVG text.
pub fn render_grouped_bar_chart_svg(c: &BarChart) -> Result<String> {
    svg_of((c.width, c.height), "bar chart", |r| {
        draw_grouped_bar_chart(r, c)
    })
}

/// Where a bar chart's parts go, in pixels ([x0, y0, x1, y1), y down): the
/// title and the legend share a strip above the plot, so the legend can never
/// cover a bar, a whisker or a value label.
#[derive(Clone, Debug, PartialEq)]
pub struct BarLayout {
    /// Font size everything scales with (px).
    pub font: f64,
    /// The strip that holds the title and the legend.
    pub header: [i32; 4],
    /// One colour swatch per group, left to right.
    pub swatches: Vec<[i32; 4]>,
}

/// The layout [`render_grouped_bar_chart`] draws `c` with.
pub fn bar_layout(c: &BarChart) -> BarLayout {
    let names: Vec<&str> = c.groups.iter().map(|g| g.name.as_str()).collect();
    header_layout(c.width, c.height, !c.subtitle.is_empty(), &names)
}

/// A title strip (with an optional subtitle) and the legend of `names` above a
/// `width` × `height` picture's plot: as many rows as the names need, each
/// centred, so a long legend wraps instead of running off the picture.
pub(crate) fn header_layout(width: u32, height: u32, subtitle: bool, names: &[&str]) -> BarLayout {
    let fs = (height as f64 / 28.0).clamp(10.0, 30.0);
    let sub_h = if subtitle { fs * 1.1 } else { 0.0 };
    let title_h = (fs * 2.2 + sub_h).round() as i32;
    let row_h = (fs * 1.6).round() as i32;
    // Swatch, gap, name, wide gap. Text width is estimated at 0.45 em a
    // character (the embedded sans font averages about that).
    let sw = (fs * 1.2).round() as i32;
    let item_w = |name: &str| {
        sw + (fs * 0.4) as i32 + (name.chars().count() as f64 * fs * 0.8 * 0.45) as i32
    };
    let gap = (fs * 1.5) as i32;
    let room = width as i32 - 2 * (fs as i32);
    // Rows of (index, width), filled greedily left to right.
    let mut rows: Vec<Vec<(usize, i32)>> = Vec::new();
    let mut used = 0;
    for (i, n) in names.iter().enumerate() {
        let w = item_w(n);
        match rows.last_mut() {
            Some(row) if used + gap + w <= room => {
                row.push((i, w));
                used += gap + w;
            }
            _ => {
                rows.push(vec![(i, w)]);
                used = w;
            }
        }
    }
    let half = (fs * 0.4).round() as i32;
    let mut swatches = vec![[0; 4]; names.len()];
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|&(_, w)| w).sum::<i32>() + gap * (row.len() as i32 - 1);
        let mut x = ((width as i32 - total) / 2).max(0);
        let yc = title_h + r as i32 * row_h + row_h / 2;
        for &(i, w) in row {
            swatches[i] = [x, yc - half, x + sw, yc + half];
            x += w + gap;
        }
    }
    BarLayout {
        font: fs,
        header: [
            0,
            0,
            width as i32,
            title_h + rows.len().max(1) as i32 * row_h,
        ],
        swatches,
    }
}

/// Draw the title, the subtitle and the legend row of `lay` into `head`:
/// swatch `j` in `colours[j]`, named `names[j]`.
pub(crate) fn draw_header<DB: DrawingBackend>(
    head: &DrawingArea<DB, Shift>,
    lay: &BarLayout,
    title: &str,
    subtitle: &str,
    names: &[&str],
    colours: &[RGBColor],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let fs = lay.font;
    let width = lay.header[2];
    let centred = |size: f64| {
        ("sans-serif", size)
            .into_font()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ))
    };
    head.draw(&Text::new(
        title.to_string(),
        (width / 2, (fs * 1.3) as i32),
        centred(fs * 1.2),
    ))
    .map_err(pe)?;
    if !subtitle.is_empty() {
        head.draw(&Text::new(
            subtitle.to_string(),
            (width / 2, (fs * 2.6) as i32),
            centred(fs * 0.75),
        ))
        .map_err(pe)?;
    }
    let left = ("sans-serif", fs * 0.8).into_font().color(&BLACK).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        ),
    );
    for ((name, r), col) in names.iter().zip(&lay.swatches).zip(colours) {
        head.draw(&Rectangle::new([(r[0], r[1]), (r[2], r[3])], col.filled()))
            .map_err(pe)?;
        let yc = (r[1] + r[3]) / 2;
        head.draw(&Text::new(
            name.to_string(),
            (r[2] + (fs * 0.4) as i32, yc),
            left.clone(),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

/// Draw a grouped bar chart on any plotters backend.
fn draw_grouped_bar_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &BarChart,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let n = c.categories.len();
    if n == 0 || c.groups.is_empty() {
        bail!(
            "bar chart '{}': needs at least one category and one group",
            c.title
        );
    }
    for g in &c.groups {
        if g.values.len() != n {
            bail!(
                "bar chart '{}': group '{}' has {} values for {n} categories",
                c.title,
                g.name,
                g.values.len()
            );
        }
        if !g.intervals.is_empty() && g.intervals.len() != n {
            bail!(
                "bar chart '{}': group '{}' has {} intervals for {n} categories",
                c.title,
                g.name,
                g.intervals.len()
            );
        }
    }
    let interval = |g: &BarGroup, i: usize| g.intervals.get(i).copied().flatten();
    let finite_vals = || {
        c.groups
            .iter()
            .flat_map(|g| {
                let ends = (0..n)
                    .filter_map(move |i| interval(g, i))
                    .flat_map(|(a, b)| [a, b]);
                g.values.iter().flatten().copied().chain(ends)
            })
            .filter(|v| v.is_finite())
    };
    let (y0, y1) = match c.y_range {
        Some((a, b)) if a.is_finite() && b.is_finite() && a < b => (a, b),
        Some((a, b)) => bail!(
            "bar chart '{}': y_range ({a}, {b}) must be finite with low < high",
            c.title
        ),
        None => {
            let hi = finite_vals().fold(0.0f64, f64::max);
            let lo = finite_vals().fold(0.0f64, f64::min);
            let hi = if hi - lo < 1e-12 { lo + 1.0 } else { hi };
            (lo, hi + 0.15 * (hi - lo))
        }
    };
    super::register_fonts();
    let lay = bar_layout(c);
    let fs = lay.font;
    let (head, body) = root.split_vertically(lay.header[3]);
    let names: Vec<&str> = c.groups.iter().map(|g| g.name.as_str()).collect();
    let colours: Vec<RGBColor> = (0..names.len())
        .map(|j| rgb(PALETTE[j % PALETTE.len()]))
        .collect();
    draw_header(&head, &lay, &c.title, &c.subtitle, &names, &colours)?;
    {
        let mut chart = ChartBuilder::on(&body)
            .margin(fs * 0.8)
            .x_label_area_size(fs * 2.8)
            .y_label_area_size(fs * 4.0)
            .build_cartesian_2d(CategoryAxis { n }, y0..y1)
            .map_err(pe)?;
        let cats = c.categories.clone();
        let fmt = move |v: &f64| {
            let i = v.round();
            if i >= 0.0 && (i as usize) < cats.len() && (v - i).abs() < 1e-6 {
                cats[i as usize].clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc(&c.x_label)
            .y_desc(&c.y_label)
            .x_labels(n)
            .label_style(("sans-serif", fs * 0.8))
            .axis_desc_style(("sans-serif", fs * 0.9))
            // Only the labelled grid lines: a bar chart needs no fine grid.
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_label_formatter(&fmt)
            .y_label_formatter(&|v| fmt_tick(*v))
            .draw()
            .map_err(pe)?;
        let g = c.groups.len();
        let w = 0.8 / g as f64;
        let base = 0.0f64.clamp(y0, y1);
        let whisker = RGBColor(40, 40, 40).stroke_width(((fs / 8.0).round() as u32).max(1));
        for (j, grp) in c.groups.iter().enumerate() {
            let col = rgb(PALETTE[j % PALETTE.len()]);
            let bars: Vec<_> = grp
                .values
                .iter()
                .enumerate()
                .filter_map(|(i, v)| v.filter(|v| v.is_finite()).map(|v| (i, v)))
                .collect();
            let rects = bars.iter().map(|&(i, v)| {
                let xl = i as f64 - 0.4 + j as f64 * w + 0.04 * w;
                let xr = xl + 0.92 * w;
                Rectangle::new([(xl, base), (xr, v.clamp(y0, y1))], col.filled())
            });
            chart.draw_series(rects).map_err(pe)?;
            let xc = |i: usize| i as f64 - 0.4 + (j as f64 + 0.5) * w;
            // Whiskers: the interval's span and a cap at each end.
            let spans: Vec<_> = (0..n)
                .filter_map(|i| interval(grp, i).map(|iv| (i, iv)))
                .filter(|(_, (a, b))| a.is_finite() && b.is_finite())
                .collect();
            for &(i, (a, b)) in &spans {
                let (a, b) = (a.clamp(y0, y1), b.clamp(y0, y1));
                let cap = 0.2 * w;
                for seg in [
                    vec![(xc(i), a), (xc(i), b)],
                    vec![(xc(i) - cap, a), (xc(i) + cap, a)],
                    vec![(xc(i) - cap, b), (xc(i) + cap, b)],
                ] {
                    chart
                        .draw_series(std::iter::once(PathElement::new(seg, whisker)))
                        .map_err(pe)?;
                }
            }
            if c.value_labels {
                let style = ("sans-serif", fs * 0.7).into_font().color(&BLACK).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Bottom,
                    ),
                );
                // Above the whisker's top where there is one, so they do not overlap.
                let top = |i: usize, v: f64| interval(grp, i).map_or(v, |(_, b)| b.max(v));
                chart
                    .draw_series(bars.iter().map(|&(i, v)| {
                        Text::new(fmt_tick(v), (xc(i), top(i, v).clamp(y0, y1)), style.clone())
                    }))
                    .map_err(pe)?;
            }
        }
        root.present().map_err(pe)?;
    }
    Ok(())
}

/// Draw a grouped bar chart and write it as a PNG and an SVG beside it, atomically.
pub fn grouped_bar_chart(path: &Path, c: &BarChart) -> Result<()> {
    render_grouped_bar_chart(c)?.save_png(path)?;
    save_svg(path, &render_grouped_bar_chart_svg(c)?)
}

pub mod training;
pub use training::{training_curve, TrainingFigure};

#[cfg(test)]
mod tests;
