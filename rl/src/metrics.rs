//! Training logs: one CSV row per iteration (`metrics.csv`) and a PNG training curve (in the
//! embedded font of [`crate::font`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::error::{Result, RlError};
use crate::evaluate::EvalStats;
use crate::trainer::IterationStats;

use crate::font::{self, FAMILY};

/// Columns of `metrics.csv`, in order.
pub const CSV_HEADER: &str = "steps,iteration,episode_return,episode_distance,episode_length,\
episodes_finished,fps,policy_loss,value_loss,entropy,approx_kl,clip_frac,explained_variance,\
grad_norm,learning_rate,eval_return,eval_distance";

/// One logged iteration: training statistics plus an evaluation when one ran.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsRow {
    /// Training statistics.
    pub stats: IterationStats,
    /// Deterministic evaluation after this iteration, if any.
    pub eval: Option<(f64, f64)>,
}

impl MetricsRow {
    /// The CSV line (no newline). Missing numbers (no episode yet, no evaluation) are empty.
    pub fn csv(&self) -> String {
        let f = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                String::new()
            }
        };
        let s = &self.stats;
        let u = &s.update;
        let (er, ed) = self
            .eval
            .map_or((String::new(), String::new()), |(r, d)| (f(r), f(d)));
        format!(
            "{},{},{},{},{},{},{:.1},{},{},{},{},{},{},{},{},{er},{ed}",
            s.steps,
            s.iteration,
            f(s.episode_return),
            f(s.episode_distance),
            f(s.episode_length),
            s.episodes_finished,
            s.fps,
            f(u.policy_loss),
            f(u.value_loss),
            f(u.entropy),
            f(u.approx_kl),
            f(u.clip_frac),
            f(u.explained_variance),
            f(u.grad_norm),
            f(s.learning_rate),
        )
    }
}

/// Appends rows to `metrics.csv` as training goes (flushed after every row) and keeps them
/// for the curve.
#[derive(Debug)]
pub struct MetricsLog {
    path: PathBuf,
    file: std::fs::File,
    rows: Vec<MetricsRow>,
}

impl MetricsLog {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let io = |source| RlError::Io {
            path: path.clone(),
            source,
        };
        let mut file = std::fs::File::create(&path).map_err(io)?;
        writeln!(file, "{CSV_HEADER}").map_err(io)?;
        Ok(MetricsLog {
            path,
            file,
            rows: Vec::new(),
        })
    }

    /// Logs one iteration (with its evaluation, if one ran).
    pub fn push(&mut self, stats: &IterationStats, eval: Option<&EvalStats>) -> Result<()> {
        let row = MetricsRow {
            stats: stats.clone(),
            eval: eval.map(|e| (e.return_mean, e.distance_mean)),
        };
        writeln!(self.file, "{}", row.csv())
            .and_then(|_| self.file.flush())
            .map_err(|source| RlError::Io {
                path: self.path.clone(),
                source,
            })?;
        self.rows.push(row);
        Ok(())
    }

    /// Rows logged so far.
    pub fn rows(&self) -> &[MetricsRow] {
        &self.rows
    }
}

/// Draws the training curve (mean episode return of the last episodes, and the evaluation
/// returns) against environment steps into a `width × height` PNG.
pub fn plot_curve(rows: &[MetricsRow], title: &str, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    draw(rows, title, path).map_err(|message| RlError::Weights {
        path: path.to_path_buf(),
        message: format!("cannot draw the training curve: {message}"),
    })
}

fn draw(rows: &[MetricsRow], title: &str, path: &Path) -> std::result::Result<(), String> {
    font::register()?;
    let train: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.stats.episode_return.is_finite())
        .map(|r| (r.stats.steps as f64, r.stats.episode_return))
        .collect();
    let eval: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.eval.map(|(ret, _)| (r.stats.steps as f64, ret)))
        .filter(|p| p.1.is_finite())
        .collect();
    let x_max = rows.last().map_or(1.0, |r| r.stats.steps as f64).max(1.0);
    let ys = train.iter().chain(&eval).map(|p| p.1);
    let (mut lo, mut hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1.0);
    let root = BitMapBackend::new(path, (900, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("environment steps")
        .y_desc("episode return")
        .label_style((FAMILY, 14))
        .x_label_formatter(&|x| format!("{:.0}k", x / 1e3))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(train, &BLUE))
        .map_err(|e| e.to_string())?
        .label("training (mean of last episodes)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(LineSeries::new(eval.clone(), &RED))
        .map_err(|e| e.to_string())?
        .label("evaluation (deterministic)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    chart
        .draw_series(eval.into_iter().map(|p| Circle::new(p, 3, RED.filled())))
        .map_err(|e| e.to_string())?;
    font::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.8)?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
