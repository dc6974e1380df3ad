use super::*;
use crate::render::scene::tests::{decode_png, distinct_colours, look};

fn training_rows() -> Vec<(f64, f64, f64)> {
    (0..150)
        .map(|i| {
            let t = i as f64;
            let mean = -700.0 + 900.0 / (1.0 + (-(t - 60.0) / 10.0).exp());
            (t, mean, mean + 150.0 + 30.0 * (t * 0.7).sin())
        })
        .collect()
}

fn count_colour(img: &RgbImage, c: [u8; 3]) -> usize {
    img.data.chunks_exact(3).filter(|p| **p == c).count()
}

/// Pixels of colour `c` in `img` (width `w`): inside swatch `sw`, elsewhere in
/// the header strip (rows above `header_bottom`), and below it.
fn colour_where(
    img: &RgbImage,
    c: [u8; 3],
    sw: [i32; 4],
    header_bottom: i32,
) -> (usize, usize, usize) {
    let w = img.width as usize;
    let (mut inside, mut header, mut below) = (0, 0, 0);
    for (k, p) in img.data.chunks_exact(3).enumerate() {
        if *p != c {
            continue;
        }
        let (x, y) = ((k % w) as i32, (k / w) as i32);
        if x >= sw[0] && x <= sw[2] && y >= sw[1] && y <= sw[3] {
            inside += 1;
        } else if y < header_bottom {
            header += 1;
        } else {
            below += 1;
        }
    }
    (inside, header, below)
}

#[test]
fn training_curve_png() {
    let dir = std::env::temp_dir().join(format!("forage-charts-{}", std::process::id()));
    let p = dir.join("curve.png");
    let m = Marker {
        x: 80.0,
        label: " box delivered".into(),
    };
    let validation: Vec<(f64, f64)> = (1..15)
        .map(|k| (10.0 * k as f64, (k as f64 / 15.0).min(0.97)))
        .collect();
    let fig = TrainingFigure {
        title: "CMA-ES training".into(),
        points: training_rows(),
        validation,
        marker: Some(m),
        ..TrainingFigure::default()
    };
    training_curve(&p, &fig).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    look("training_curve.png", &bytes);
    // The same figure as SVG beside it: a vector picture with the title and
    // the two series as paths.
    let svg = std::fs::read_to_string(dir.join("curve.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("CMA-ES training"));
    // Raw and rolling series of both rewards, and the validation line.
    for c in &PALETTE[..3] {
        let stroke = format!("stroke=\"#{:02X}{:02X}{:02X}\"", c[0], c[1], c[2]);
        assert!(
            svg.lines()
                .any(|l| l.starts_with("<polyline") && l.contains(&stroke)),
            "no series line in {stroke}"
        );
    }
    let (w, h, data, ch) = decode_png(&bytes);
    assert_eq!((w, h), (800, 500));
    assert!(distinct_colours(&data, ch) > 20);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bands_and_series_colours_are_drawn() {
    let xs: Vec<f64> = (0..50).map(|i| i as f64 * 1e5).collect();
    let runs = |k: f64| -> Vec<Vec<f64>> {
        (0..4)
            .map(|r| {
                xs.iter()
                    .map(|x| k * (x / 1e6).sqrt() + r as f64 * 20.0)
                    .collect()
            })
            .collect()
    };
    let ppo = mean_with_band("PPO", &xs, &runs(300.0), BandKind::Std);
    let cma = mean_with_band("CMA-ES", &xs, &runs(600.0), BandKind::MinMax);
    assert_eq!(cma.band[10].1, cma.points[10].1 - 30.0);
    let c = LineChart {
        title: "return vs simulated steps".into(),
        x_label: "simulated steps".into(),
        y_label: "episode return".into(),
        series: vec![ppo, cma],
        ..LineChart::default()
    };
    let img = render_line_chart(&c).unwrap();
    look("compare.png", &img.encode_png().unwrap());
    // Both series colours appear, as lines.
    assert!(count_colour(&img, PALETTE[0]) > 200);
    assert!(count_colour(&img, PALETTE[1]) > 200);
    // No data is an error, not a panic.
    let empty = LineChart {
        series: vec![Series::new("x", vec![(f64::NAN, 1.0)])],
        ..LineChart::default()
    };
    assert!(render_line_chart(&empty).is_err());
}

#[test]
fn grouped_bars_png() {
    let c = BarChart {
        title: "Success vs box mass".into(),
        x_label: "box mass (kg)".into(),
        y_label: "success (%)".into(),
        categories: vec!["0.5".into(), "1".into(), "1.5".into(), "2".into()],
        groups: vec![
            BarGroup {
                name: "ours".into(),
                values: vec![Some(90.0), Some(82.0), Some(60.0), Some(35.0)],
                intervals: vec![
                    Some((83.0, 95.0)),
                    Some((73.0, 88.0)),
                    None,
                    Some((26.0, 45.0)),
                ],
            },
            BarGroup {
                name: "paper".into(),
                values: vec![Some(84.0), Some(80.0), None, Some(47.0)],
                intervals: Vec::new(),
            },
        ],
        y_range: Some((0.0, 100.0)),
        ..BarChart::default()
    };
    let img = render_grouped_bar_chart(&c).unwrap();
    let bytes = img.encode_png().unwrap();
    look("bars.png", &bytes);
    let (w, h, data, ch) = decode_png(&bytes);
    assert_eq!((w, h), (800, 500));
    assert!(distinct_colours(&data, ch) > 10);
    // Taller bars cover more pixels: ours has 4 bars summing more than paper's 3.
    let ours = count_colour(&img, PALETTE[0]);
    let paper = count_colour(&img, PALETTE[1]);
    assert!(ours > paper && paper > 1000, "{ours} {paper}");
    let mut bad = c.clone();
    bad.groups[1].values.pop();
    assert!(render_grouped_bar_chart(&bad).is_err());
    let dir = std::env::temp_dir().join(format!("forage-bars-{}", std::process::id()));
    grouped_bar_chart(&dir.join("b.png"), &c).unwrap();
    // The SVG has one filled rectangle per bar in each group's colour (7 bars;
    // the legend adds one of each).
    let svg = std::fs::read_to_string(dir.join("b.svg")).unwrap();
    let bars = |c: [u8; 3]| {
        let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", c[0], c[1], c[2]);
        svg.lines()
            .filter(|l| l.starts_with("<rect") && l.contains(&fill))
            .count()
    };
    assert_eq!((bars(PALETTE[0]), bars(PALETTE[1])), (5, 4), "{svg}");
    // Three whiskers of three segments each (the third bar has no interval).
    let whiskers = svg
        .lines()
        .filter(|l| l.starts_with("<polyline") && l.contains("stroke=\"#282828\""))
        .count();
    assert_eq!(whiskers, 9, "{svg}");
    std::fs::remove_dir_all(&dir).unwrap();
    let mut short = c.clone();
    short.groups[0].intervals.pop();
    assert!(render_grouped_bar_chart(&short).is_err());
}

/// The legend sits in its own strip: a group's colour appears there only in
/// its swatch, whatever the bars' heights (here up to the top of the axis).
#[test]
fn bar_legend_never_covers_data() {
    let c = BarChart {
        title: "Table 4 — success rate".into(),
        subtitle: "100 episodes a cell; whiskers: 95 % Wilson interval".into(),
        categories: (2..=10).map(|n| n.to_string()).collect(),
        groups: vec![
            BarGroup {
                name: "ours (policies/robust.json)".into(),
                values: vec![Some(100.0); 9],
                intervals: vec![Some((96.0, 100.0)); 9],
            },
            BarGroup {
                name: "paper".into(),
                values: vec![Some(99.0); 9],
                intervals: Vec::new(),
            },
        ],
        y_range: Some((0.0, 100.0)),
        ..BarChart::default()
    };
    let img = render_grouped_bar_chart(&c).unwrap();
    look("bars_full.png", &img.encode_png().unwrap());
    let lay = bar_layout(&c);
    for (j, &sw) in lay.swatches.iter().enumerate() {
        let (inside, outside_in_header, below) = colour_where(&img, PALETTE[j], sw, lay.header[3]);
        assert!(inside > 50, "swatch {j}: {inside} px");
        assert_eq!(
            outside_in_header, 0,
            "group {j}'s colour leaks into the legend strip"
        );
        assert!(below > 10_000, "group {j}'s bars: {below} px");
    }
    // Swatches do not overlap and stay inside the picture.
    for p in lay.swatches.windows(2) {
        assert!(p[0][2] < p[1][0], "{:?}", lay.swatches);
    }
    assert!(lay
        .swatches
        .iter()
        .all(|s| s[0] >= 0 && s[2] <= c.width as i32));
}

#[test]
fn median_band_is_the_middle_run_and_ignores_runs_that_ended() {
    let xs = [1.0, 2.0, 3.0];
    let runs = vec![
        vec![0.0, 0.1, 0.2],
        vec![0.9, 0.9, f64::NAN],
        vec![0.5, 0.6, 0.7],
    ];
    let m = median_with_band("m", &xs, &runs);
    let want = [(1.0, 0.5), (2.0, 0.6), (3.0, 0.45)];
    assert_eq!(m.points.len(), want.len());
    for (p, w) in m.points.iter().zip(want) {
        assert!(p.0 == w.0 && (p.1 - w.1).abs() < 1e-12, "{:?}", m.points);
    }
    assert_eq!(
        m.band,
        vec![(1.0, 0.0, 0.9), (2.0, 0.1, 0.9), (3.0, 0.2, 0.7)]
    );
    // The mean of the same runs differs where one run is far off.
    let mean = mean_with_band("a", &xs, &runs, BandKind::MinMax);
    assert!((mean.points[0].1 - 1.4 / 3.0).abs() < 1e-12);
    assert_eq!(mean.band, m.band);
}

#[test]
fn rolling_mean_is_trailing_and_skips_nan() {
    let ys = [1.0, f64::NAN, 3.0, 5.0, 7.0];
    let r = training::rolling_mean(&ys, 2);
    assert_eq!(r[0], 1.0);
    assert_eq!(r[1], 1.0, "a NaN does not count");
    assert_eq!(&r[2..], &[3.0, 4.0, 6.0]);
    assert!(training::rolling_mean(&[f64::NAN], 3)[0].is_nan());
    assert_eq!(training::window_for(3), 3);
    assert_eq!(training::window_for(100), 5);
    assert_eq!(training::window_for(800), 40);
}

/// The training figure's legend sits in its strip: the mean reward's colour
/// appears there only in its swatch, whatever the curve does.
#[test]
fn training_legend_never_covers_data() {
    let fig = TrainingFigure {
        title: "sep-CMA-ES: reward per iteration".into(),
        points: training_rows(),
        validation: vec![(10.0, 0.2), (80.0, 0.9), (140.0, 1.0)],
        ..TrainingFigure::default()
    };
    let img = training::render_training(&fig).unwrap();
    look("training_full.png", &img.encode_png().unwrap());
    let (_, lay) = training::layout(&fig);
    for (j, &sw) in lay.swatches.iter().enumerate() {
        let (inside, leaks, _) = colour_where(&img, PALETTE[j], sw, lay.header[3]);
        assert!(inside > 50, "swatch {j}: {inside}");
        assert_eq!(
            leaks, 0,
            "colour {j} in the legend strip outside its swatch"
        );
    }
}

/// A line chart's legend sits in the strip above the plot, as the bar chart's:
/// a series' colour appears there only in its swatch, even where the lines run
/// along the plot's corners; names too long for one row wrap, inside the picture.
#[test]
fn line_legend_never_covers_data_and_wraps() {
    let xs: Vec<f64> = (0..40).map(|i| i as f64).collect();
    let series: Vec<Series> = (0..5)
        .map(|k| {
            let pts = xs.iter().map(|&x| (x, if k % 2 == 0 { 1.0 } else { 0.0 }));
            Series::new(
                format!("a long series name, number {k}, (10 seeds)"),
                pts.collect(),
            )
        })
        .collect();
    let c = LineChart {
        title: "Success rate against simulated macro steps".into(),
        series,
        y_range: Some((0.0, 1.0)),
        ..LineChart::default()
    };
    let img = render_line_chart(&c).unwrap();
    look("lines_legend.png", &img.encode_png().unwrap());
    let lay = line_layout(&c);
    let rows: std::collections::BTreeSet<i32> = lay.swatches.iter().map(|s| s[1]).collect();
    assert!(
        rows.len() >= 2,
        "five long names in one row: {:?}",
        lay.swatches
    );
    for (a, sa) in lay.swatches.iter().enumerate() {
        assert!(
            sa[0] >= 0 && sa[2] <= c.width as i32,
            "swatch {a} outside: {sa:?}"
        );
        assert!(sa[3] < lay.header[3], "swatch {a} below the strip");
        for sb in &lay.swatches[a + 1..] {
            let apart = sa[2] < sb[0] || sb[2] < sa[0] || sa[3] < sb[1] || sb[3] < sa[1];
            assert!(apart, "swatches overlap: {sa:?} {sb:?}");
        }
    }
    for (j, &sw) in lay.swatches.iter().enumerate() {
        let (inside, leaks, _) = colour_where(&img, PALETTE[j], sw, lay.header[3]);
        assert!(inside > 50, "swatch {j}: {inside} px");
        assert_eq!(
            leaks, 0,
            "series {j}'s colour in the legend strip outside its swatch"
        );
    }
}
