//! The charts a training run reports through its [`Observer`]: `curve.png`
//! (the paper's Figure 6) and `sessions.png`, drawn here so that `train/`
//! draws nothing itself.
use super::charts::{line_chart, training_curve, LineChart, Marker, Series, TrainingFigure};
use crate::train::{Curve, LogRow, Observer, SessionsChart};

/// An observer that draws every chart the run reports and passes its
/// iterations (session, row, iteration) on to the closure (a progress bar).
pub struct Charts<F>(pub F);

impl<F: FnMut(usize, &LogRow, usize)> Observer for Charts<F> {
    fn iteration(&mut self, session: usize, row: &LogRow, it: usize) {
        (self.0)(session, row, it)
    }

    fn curve(&mut self, c: &Curve) -> anyhow::Result<()> {
        let marker = c.marker.clone().map(|(x, label)| Marker { x, label });
        training_curve(
            &c.path,
            &TrainingFigure {
                title: c.title.clone(),
                points: c.points.clone(),
                validation: c.validation.clone(),
                marker,
                ..TrainingFigure::default()
            },
        )
    }

    fn sessions(&mut self, c: &SessionsChart) -> anyhow::Result<()> {
        let series = c
            .series
            .iter()
            .map(|(name, pts)| Series::new(name.clone(), pts.clone()))
            .collect();
        line_chart(
            &c.path,
            &LineChart {
                title: c.title.clone(),
                x_label: "iteration".into(),
                y_label: "reward".into(),
                series,
                ..LineChart::default()
            },
        )
    }
}
