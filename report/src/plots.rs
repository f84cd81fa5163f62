//! Line plots of a run (PNG, plotters): best and mean proxy fitness per generation per island,
//! structural diversity per generation per island, and training curves of final-evaluation
//! runs (the trainer's `metrics.csv`), mean over seeds with the seeds' range shaded.

use std::path::{Path, PathBuf};

use evolution::rundir::GenerationRow;
use plotters::prelude::*;

use crate::error::{ReportError, Result, read_to_string};
use crate::font::{self, FAMILY};

/// One line of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points (x, y), in x order.
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette.
    pub color: usize,
    /// Dashed line.
    pub dashed: bool,
    /// Optional band (x, low, high) drawn behind the line.
    pub band: Band,
}

/// A plot's axes and title.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x: String,
    /// y-axis label.
    pub y: String,
}

/// Palette colour `i`.
pub fn color(i: usize) -> RGBColor {
    let c = crate::scene::body_color(i);
    RGBColor(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

fn plot_err(path: &Path) -> impl Fn(String) -> ReportError + '_ {
    move |message| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    }
}

/// Draws `series` into a 960 × 560 PNG at `path`.
pub fn line_plot(path: &Path, axes: &Axes, series: &[Series]) -> Result<()> {
    draw_lines(path, axes, series).map_err(plot_err(path))
}

fn draw_lines(path: &Path, axes: &Axes, series: &[Series]) -> std::result::Result<(), String> {
    font::register()?;
    let xs = series.iter().flat_map(|s| {
        s.points
            .iter()
            .map(|p| p.0)
            .chain(s.band.iter().map(|b| b.0))
    });
    let ys = series.iter().flat_map(|s| {
        s.points
            .iter()
            .map(|p| p.1)
            .chain(s.band.iter().flat_map(|b| [b.1, b.2]))
    });
    let range = |it: &mut dyn Iterator<Item = f64>| {
        it.filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let (mut x0, mut x1) = range(&mut xs.into_iter());
    let (mut y0, mut y1) = range(&mut ys.into_iter());
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.08).max(1e-3);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let root = BitMapBackend::new(path, (960, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&axes.title, (FAMILY, 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    // whole numbers (generations) get whole ticks; large ranges (steps) are written in k
    let integral = series
        .iter()
        .flat_map(|s| s.points.iter())
        .all(|p| p.0.fract() == 0.0);
    let x_fmt = move |x: &f64| {
        if x1 - x0 >= 5_000.0 {
            format!("{:.0}k", x / 1e3)
        } else if integral {
            format!("{x:.0}")
        } else {
            format!("{x:.2}")
        }
    };
    let x_labels = if integral && x1 - x0 <= 20.0 {
        (x1 - x0) as usize + 1
    } else {
        10
    };
    chart
        .configure_mesh()
        .x_desc(axes.x.as_str())
        .y_desc(axes.y.as_str())
        .x_labels(x_labels)
        .x_label_formatter(&x_fmt)
        .label_style((FAMILY, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for s in series {
        let c = color(s.color);
        if s.band.len() >= 2 {
            let mut poly: Vec<(f64, f64)> = s.band.iter().map(|b| (b.0, b.2)).collect();
            poly.extend(s.band.iter().rev().map(|b| (b.0, b.1)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.15).filled())))
                .map_err(|e| e.to_string())?;
        }
        let style = ShapeStyle::from(&c).stroke_width(2);
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.clone(), 8, 5, style))
                .map_err(|e| e.to_string())?
        } else {
            chart
                .draw_series(LineSeries::new(s.points.clone(), style))
                .map_err(|e| e.to_string())?
        };
        anno.label(s.label.as_str()).legend(move |(x, y)| {
            PathElement::new(
                vec![(x, y), (x + 22, y)],
                ShapeStyle::from(&c).stroke_width(2),
            )
        });
        if s.points.len() <= 60 {
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&p| Circle::new(p, 3, ShapeStyle::from(&c).filled())),
                )
                .map_err(|e| e.to_string())?;
        }
    }
    if !series.is_empty() {
        font::draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 0.85)?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// One group of points of a scatter plot.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterGroup {
    /// Legend text.
    pub label: String,
    /// Colour index into the palette.
    pub color: usize,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// Draws `groups` as points into a 720 × 600 PNG at `path`.
pub fn scatter_plot(path: &Path, axes: &Axes, groups: &[ScatterGroup]) -> Result<()> {
    draw_scatter(path, axes, groups).map_err(plot_err(path))
}

fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

fn draw_scatter(
    path: &Path,
    axes: &Axes,
    groups: &[ScatterGroup],
) -> std::result::Result<(), String> {
    font::register()?;
    let all = || groups.iter().flat_map(|g| g.points.iter());
    let (x0, x1) = padded(all().map(|p| p.0));
    let (y0, y1) = padded(all().map(|p| p.1));
    let root = BitMapBackend::new(path, (720, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&axes.title, (FAMILY, 20))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(axes.x.as_str())
        .y_desc(axes.y.as_str())
        .label_style((FAMILY, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for g in groups {
        let c = color(g.color);
        chart
            .draw_series(
                g.points
                    .iter()
                    .map(|&p| Circle::new(p, 5, ShapeStyle::from(&c).filled())),
            )
            .map_err(|e| e.to_string())?
            .label(g.label.as_str())
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, ShapeStyle::from(&c).filled()));
    }
    font::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.85)?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Islands present in `rows`, in order.
fn islands(rows: &[GenerationRow]) -> Vec<usize> {
    let mut v: Vec<usize> = rows.iter().map(|r| r.island).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Best (solid) and mean (dashed) proxy fitness per generation, one colour per island.
pub fn fitness_series(rows: &[GenerationRow]) -> Vec<Series> {
    let mut out = Vec::new();
    for i in islands(rows) {
        let mine: Vec<&GenerationRow> = rows.iter().filter(|r| r.island == i).collect();
        let pts = |f: fn(&GenerationRow) -> Option<f64>| {
            mine.iter()
                .filter_map(|r| f(r).map(|v| (r.generation as f64, v)))
                .collect::<Vec<_>>()
        };
        out.push(Series {
            label: format!("island {i} best"),
            points: pts(|r| r.best),
            color: i,
            dashed: false,
            band: Vec::new(),
        });
        out.push(Series {
            label: format!("island {i} mean"),
            points: pts(|r| r.mean),
            color: i,
            dashed: true,
            band: Vec::new(),
        });
    }
    out
}

/// Mean pairwise structural distance of each island's members per generation.
pub fn diversity_series(rows: &[GenerationRow]) -> Vec<Series> {
    islands(rows)
        .into_iter()
        .map(|i| Series {
            label: format!("island {i}"),
            points: rows
                .iter()
                .filter(|r| r.island == i)
                .map(|r| (r.generation as f64, r.diversity))
                .collect(),
            color: i,
            dashed: false,
            band: Vec::new(),
        })
        .collect()
}

/// One training run's curve from its `metrics.csv`: (steps, episode return) rows with a
/// finite return, and (steps, evaluation return) rows where an evaluation ran.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curve {
    /// Training episode return (mean of the episodes finished in the iteration).
    pub train: Vec<(f64, f64)>,
    /// Deterministic evaluation return.
    pub eval: Vec<(f64, f64)>,
}

/// Reads a trainer's `metrics.csv` (columns by header name, so added columns are fine).
pub fn read_metrics(path: &Path) -> Result<Curve> {
    let text = read_to_string(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| ReportError::format(path, "empty file"))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| ReportError::format(path, format!("no `{name}` column")))
    };
    let (cs, cr, ce) = (col("steps")?, col("episode_return")?, col("eval_return")?);
    let mut curve = Curve::default();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |c: usize| f.get(c).copied().unwrap_or("");
        let steps: f64 = get(cs).parse().map_err(|_| {
            ReportError::format(path, format!("line {}: steps `{}`", i + 2, get(cs)))
        })?;
        if let Ok(r) = get(cr).parse::<f64>() {
            curve.train.push((steps, r));
        }
        if let Ok(r) = get(ce).parse::<f64>() {
            curve.eval.push((steps, r));
        }
    }
    Ok(curve)
}

/// A shaded range: (x, low, high) points.
pub type Band = Vec<(f64, f64, f64)>;

/// Mean over curves at each x of the first curve (curves from the same budget share their
/// x values), with the min–max band. Points where not every curve has a value are dropped.
pub fn mean_curve(curves: &[Vec<(f64, f64)>]) -> (Vec<(f64, f64)>, Band) {
    let Some(first) = curves.first() else {
        return (Vec::new(), Vec::new());
    };
    let mut mean = Vec::new();
    let mut band = Vec::new();
    for &(x, _) in first {
        let ys: Vec<f64> = curves
            .iter()
            .filter_map(|c| c.iter().find(|p| p.0 == x).map(|p| p.1))
            .collect();
        if ys.len() == curves.len() {
            let m = ys.iter().sum::<f64>() / ys.len() as f64;
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            mean.push((x, m));
            band.push((x, lo, hi));
        }
    }
    (mean, band)
}

/// Training curves of designs: for each `(label, metrics.csv files of its seeds)`, the mean
/// training return over seeds with the seeds' range.
pub fn training_series(designs: &[(String, Vec<PathBuf>)]) -> Result<Vec<Series>> {
    let mut out = Vec::new();
    for (k, (label, files)) in designs.iter().enumerate() {
        let curves: Vec<Vec<(f64, f64)>> = files
            .iter()
            .map(|f| read_metrics(f).map(|c| c.train))
            .collect::<Result<_>>()?;
        let (points, band) = mean_curve(&curves);
        out.push(Series {
            label: format!("{label} ({} seeds)", files.len()),
            points,
            color: k,
            dashed: false,
            band,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_curve_aligns_on_x() {
        let a = vec![(1.0, 1.0), (2.0, 3.0)];
        let b = vec![(1.0, 3.0), (2.0, 5.0), (3.0, 9.0)];
        let (m, band) = mean_curve(&[a, b]);
        assert_eq!(m, vec![(1.0, 2.0), (2.0, 4.0)]);
        assert_eq!(band[1], (2.0, 3.0, 5.0));
    }

    #[test]
    fn metrics_columns_are_found_by_name() {
        let dir = std::env::temp_dir().join(format!("report-metrics-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("metrics.csv");
        std::fs::write(
            &p,
            "steps,x,episode_return,eval_return\n2048,0,,\n4096,1,12.5,\n6144,2,20,30\n",
        )
        .unwrap();
        let c = read_metrics(&p).unwrap();
        assert_eq!(c.train, vec![(4096.0, 12.5), (6144.0, 20.0)]);
        assert_eq!(c.eval, vec![(6144.0, 30.0)]);
        std::fs::write(&p, "steps,x\n1,2\n").unwrap();
        let err = read_metrics(&p).unwrap_err().to_string();
        assert!(err.contains("episode_return"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
