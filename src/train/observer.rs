//! How a training run reports while it runs: an [`Observer`] hears of every
//! iteration and of every chart the run folder is due, with the data to draw
//! it from. Training draws nothing itself (nothing in `train/` imports
//! `render/`): the command that wants charts draws them (`forage train`'s
//! observer writes `curve.png` and `sessions.png`), and a comparison that
//! draws its own plot passes a closure that only moves its progress bar.
use std::path::PathBuf;

use super::run::LogRow;

/// A training curve due in a run folder (the paper's Figure 6 for the
/// evolution strategies): mean and max reward per iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The picture's path (`curve.png` in the run folder).
    pub path: PathBuf,
    /// (iteration, mean reward, max reward) per logged iteration.
    pub points: Vec<(f64, f64, f64)>,
    /// (iteration, validation success) where the run validated.
    pub validation: Vec<(f64, f64)>,
    /// Where `best.json` comes from: (iteration, label).
    pub marker: Option<(f64, String)>,
    /// The title.
    pub title: String,
}

/// The sessions of a multi-session run side by side (`sessions.png`).
#[derive(Clone, Debug, PartialEq)]
pub struct SessionsChart {
    /// The picture's path.
    pub path: PathBuf,
    /// One (legend, (iteration, smoothed mean reward) points) per session.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    /// The title.
    pub title: String,
}

/// What a training run reports to whoever runs it.
pub trait Observer {
    /// After every iteration of session `session` (1-based; 1 for a plain
    /// run) with its log row.
    fn iteration(&mut self, session: usize, row: &LogRow, it: usize);
    /// A training curve is due (every 10 iterations and at the end).
    fn curve(&mut self, _curve: &Curve) -> anyhow::Result<()> {
        Ok(())
    }
    /// A multi-session run has chosen its winner.
    fn sessions(&mut self, _chart: &SessionsChart) -> anyhow::Result<()> {
        Ok(())
    }
}

/// A closure hears of the iterations only (no charts).
impl<F: FnMut(&LogRow, usize)> Observer for F {
    fn iteration(&mut self, _session: usize, row: &LogRow, it: usize) {
        self(row, it)
    }
}

/// An observer seen from inside session `k`: every iteration it reports is
/// session `k`'s.
pub struct InSession<'a> {
    /// The session (1-based).
    pub k: usize,
    /// Who hears of it.
    pub inner: &'a mut dyn Observer,
}

impl Observer for InSession<'_> {
    fn iteration(&mut self, _session: usize, row: &LogRow, it: usize) {
        self.inner.iteration(self.k, row, it)
    }

    fn curve(&mut self, curve: &Curve) -> anyhow::Result<()> {
        self.inner.curve(curve)
    }

    fn sessions(&mut self, chart: &SessionsChart) -> anyhow::Result<()> {
        self.inner.sessions(chart)
    }
}
