//! The report a bench run produces: figures, sections, and their table and JSON forms.
use super::BenchOptions;
use serde::Serialize;

/// One measured figure.
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    /// What was measured, e.g. `physics steps/s`.
    pub metric: String,
    /// Median over the repeats.
    pub value: f64,
    /// Unit of `value`.
    pub unit: String,
    /// Smallest and largest repeat (same unit), to show the spread.
    pub min: f64,
    /// Largest repeat.
    pub max: f64,
}

/// The figures of one part of the system.
#[derive(Clone, Debug, Serialize)]
pub struct Section {
    /// Short name, e.g. `sim`.
    pub name: String,
    /// What the figures were measured on.
    pub setup: String,
    /// The figures, in display order.
    pub figures: Vec<Figure>,
}

/// A whole `forage bench` run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Logical CPUs of the machine (= threads of the "all cores" figures).
    pub cpus: usize,
    /// Whether `--quick` was used.
    pub quick: bool,
    /// 1-minute load average when the run started (Linux only): above 0 means
    /// other work shared the cores, which lowers every figure, most of all the
    /// all-cores ones.
    pub load_average: Option<f64>,
    /// One section per part.
    pub sections: Vec<Section>,
}

/// Median, min and max of `xs` (not empty).
pub(super) fn stats(mut xs: Vec<f64>) -> (f64, f64, f64) {
    xs.sort_by(|a, b| a.total_cmp(b));
    let n = xs.len();
    let med = if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    };
    (med, xs[0], xs[n - 1])
}

/// A figure from its repeats: median, min and max.
pub(super) fn figure(metric: &str, unit: &str, samples: Vec<f64>) -> Figure {
    let (value, min, max) = stats(samples);
    derived(metric, unit, value, min, max)
}

/// A figure derived from others, with its range given explicitly.
pub(super) fn derived(metric: &str, unit: &str, value: f64, min: f64, max: f64) -> Figure {
    Figure {
        metric: metric.to_string(),
        value,
        unit: unit.to_string(),
        min,
        max,
    }
}

impl BenchReport {
    /// The report as `forage bench --json` prints it: the sections and, under
    /// `inputs`, what produced them (the same keys as eval's and sweep's where
    /// they apply).
    pub fn to_json(&self, opts: &BenchOptions, wall_time_s: f64) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a bench report serialises");
        v["inputs"] = serde_json::json!({
            "command": "bench",
            "quick": opts.quick,
            "repeats": opts.repeats,
            "threads": self.cpus,
            "git_commit": crate::train::run::GIT_COMMIT,
            "wall_time_s": wall_time_s,
        });
        v
    }
}

/// A figure with thousands separators (≥ 1000) or 3 significant digits.
pub(super) fn fmt_value(v: f64) -> String {
    if v >= 1000.0 {
        let s = format!("{:.0}", v);
        let b = s.as_bytes();
        let mut out = String::new();
        for (i, c) in b.iter().enumerate() {
            if i > 0 && (b.len() - i) % 3 == 0 {
                out.push(',');
            }
            out.push(*c as char);
        }
        out
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

impl BenchReport {
    /// A plain-text table, one block per section.
    pub fn to_table(&self) -> String {
        let mut s = format!(
            "forage bench{} — medians over repeats, 1 thread unless stated ({} CPUs on this machine{})\n",
            if self.quick { " --quick" } else { "" },
            self.cpus,
            match self.load_average {
                Some(l) => format!(", load average {l:.2} at start"),
                None => String::new(),
            }
        );
        for sec in &self.sections {
            s.push_str(&format!("\n[{}] {}\n", sec.name, sec.setup));
            for f in &sec.figures {
                s.push_str(&format!(
                    "  {:<46} {:>12} {:<10} (range {} – {})\n",
                    f.metric,
                    fmt_value(f.value),
                    f.unit,
                    fmt_value(f.min),
                    fmt_value(f.max)
                ));
            }
        }
        s
    }
}
