//! Morphology pictures (paper Figures 5–6): a design drawn in orthographic side (x–z) and top
//! (x–y) views — every geom as its filled silhouette (the convex hull of points on its
//! surface, projected), painted far to near, in one colour per body; joints as white-ringed
//! dots, hinge axes as lines (⊙ when the axis points out of the view), slide axes as
//! arrows; the ground in the side view; a metre grid for scale.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{ReportError, Result};
use crate::font::{self, FAMILY};
use crate::scene::{Pose, Scene, V3, body_color};

/// Which way a view looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From −y towards +y: horizontal x, vertical z.
    Side,
    /// From +z down: horizontal x, vertical y.
    Top,
}

impl View {
    /// (horizontal, vertical, depth towards the viewer) of a world point.
    pub fn project(self, v: &V3) -> (f64, f64, f64) {
        match self {
            View::Side => (v[0], v[2], -v[1]),
            View::Top => (v[0], v[1], v[2]),
        }
    }

    fn name(self) -> &'static str {
        match self {
            View::Side => "side view (x-z)",
            View::Top => "top view (x-y)",
        }
    }

    fn axis_names(self) -> (&'static str, &'static str) {
        match self {
            View::Side => ("x (m)", "z (m)"),
            View::Top => ("x (m)", "y (m)"),
        }
    }
}

/// The convex hull of 2-D points, counter-clockwise (Andrew's monotone chain; a geometry
/// crate for these dozen lines would be a heavy dependency).
pub fn convex_hull(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|q| q.0.is_finite() && q.1.is_finite())
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &q in &p {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &q in p.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// A filled silhouette with its colour and depth (for painting far to near).
struct Shape {
    hull: Vec<(f64, f64)>,
    depth: f64,
    rgb: [f64; 3],
}

fn shapes(scene: &Scene, pose: &Pose, view: View) -> Vec<Shape> {
    let mut out: Vec<Shape> = scene
        .geoms
        .iter()
        .filter_map(|g| {
            let body = g.body?;
            let pts = scene.surface_points(g, pose);
            if pts.is_empty() {
                return None;
            }
            let proj: Vec<(f64, f64, f64)> = pts.iter().map(|v| view.project(v)).collect();
            let depth = proj.iter().map(|p| p.2).sum::<f64>() / proj.len() as f64;
            let hull = convex_hull(&proj.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>());
            Some(Shape {
                hull,
                depth,
                rgb: body_color(body),
            })
        })
        .collect();
    out.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    out
}

/// The extent (x0, x1, y0, y1, z0, z1) of a design's robot geoms.
fn extent(scene: &Scene, pose: &Pose) -> (f64, f64, f64, f64, f64, f64) {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut z = [f64::INFINITY, f64::NEG_INFINITY];
    for g in &scene.geoms {
        if g.body.is_none() {
            continue;
        }
        for v in scene.surface_points(g, pose) {
            b[0] = b[0].min(v[0]);
            b[1] = b[1].max(v[0]);
            b[2] = b[2].min(v[1]);
            b[3] = b[3].max(v[1]);
            z[0] = z[0].min(v[2]);
            z[1] = z[1].max(v[2]);
        }
    }
    if !b[0].is_finite() {
        return (-1.0, 1.0, -1.0, 1.0, 0.0, 1.0);
    }
    (b[0], b[1], b[2], b[3], z[0], z[1])
}

/// Height of the highest world plane at or below the robot (the ground in the side view).
fn ground(scene: &Scene, pose: &Pose, zmin: f64) -> Option<f64> {
    scene
        .geoms
        .iter()
        .filter(|g| g.body.is_none() && g.kind == "plane")
        .map(|g| scene.geom_frame(g, pose).0[2])
        .filter(|&h| h <= zmin + 0.05)
        .fold(None, |acc: Option<f64>, h| {
            Some(acc.map_or(h, |a| a.max(h)))
        })
}

fn rgb(c: [f64; 3], shade: f64) -> RGBColor {
    let f = |x: f64| ((x * shade).clamp(0.0, 1.0) * 255.0) as u8;
    RGBColor(f(c[0]), f(c[1]), f(c[2]))
}

/// Draws `scene`'s first pose as a side and a top view, side by side, into a PNG.
/// `title` and `subtitle` go above the views.
pub fn draw_design(scene: &Scene, title: &str, subtitle: &str, path: &Path) -> Result<()> {
    draw(scene, title, subtitle, path).map_err(|message| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    })
}

fn draw(
    scene: &Scene,
    title: &str,
    subtitle: &str,
    path: &Path,
) -> std::result::Result<(), String> {
    font::register()?;
    let pose = scene.poses.first().ok_or("the scene has no pose")?;
    let (w, h) = (1280u32, 620u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (head, body) = root.split_vertically(64);
    head.draw(&Text::new(title, (16, 8), (FAMILY, 24).into_font()))
        .map_err(|e| e.to_string())?;
    head.draw(&Text::new(
        subtitle,
        (16, 38),
        (FAMILY, 16).into_font().color(&RGBColor(80, 80, 80)),
    ))
    .map_err(|e| e.to_string())?;
    let (x0, x1, y0, y1, z0, z1) = extent(scene, pose);
    let ground_z = ground(scene, pose, z0);
    let (left, right) = body.split_horizontally(w / 2);
    let zlo = ground_z.map_or(z0, |g| g.min(z0));
    let side = Frame::new(&left, (x0, x1), (zlo, z1));
    let top = Frame::new(&right, (x0, x1), (y0, y1));
    // one scale (metres per pixel) for both views, so they compare
    let scale = side.scale.max(top.scale);
    panel(
        &left,
        scene,
        pose,
        View::Side,
        side.ranges(scale),
        scale,
        ground_z,
    )?;
    panel(
        &right,
        scene,
        pose,
        View::Top,
        top.ranges(scale),
        scale,
        None,
    )?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Pixel size of a panel's plotting area and the extent it must show.
struct Frame {
    plot_w: f64,
    plot_h: f64,
    centre: (f64, f64),
    /// Metres per pixel needed to show the padded extent.
    scale: f64,
}

const LABEL_X: u32 = 36;
const LABEL_Y: u32 = 56;
const MARGIN: u32 = 14;
const CAPTION: u32 = 30;

impl Frame {
    fn new(area: &DrawingArea<BitMapBackend<'_>, Shift>, hr: (f64, f64), vr: (f64, f64)) -> Frame {
        let (pw, ph) = area.dim_in_pixel();
        let plot_w = pw.saturating_sub(LABEL_Y + 2 * MARGIN).max(10) as f64;
        let plot_h = ph.saturating_sub(LABEL_X + CAPTION + 2 * MARGIN).max(10) as f64;
        let pad = 0.12 * ((hr.1 - hr.0).max(vr.1 - vr.0)).max(0.2);
        let scale = ((hr.1 - hr.0 + 2.0 * pad) / plot_w).max((vr.1 - vr.0 + 2.0 * pad) / plot_h);
        Frame {
            plot_w,
            plot_h,
            centre: ((hr.0 + hr.1) / 2.0, (vr.0 + vr.1) / 2.0),
            scale,
        }
    }

    /// The axis ranges at `scale` metres per pixel, centred on the extent.
    fn ranges(&self, scale: f64) -> ((f64, f64), (f64, f64)) {
        let (hw, hh) = (scale * self.plot_w / 2.0, scale * self.plot_h / 2.0);
        (
            (self.centre.0 - hw, self.centre.0 + hw),
            (self.centre.1 - hh, self.centre.1 + hh),
        )
    }
}

/// A tick label without a "-0.00".
fn tick(v: &f64) -> String {
    let v = if v.abs() < 5e-4 { 0.0 } else { *v };
    format!("{v:.2}")
}

fn panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    scene: &Scene,
    pose: &Pose,
    view: View,
    ((h0, h1), (v0, v1)): ((f64, f64), (f64, f64)),
    scale: f64,
    ground_z: Option<f64>,
) -> std::result::Result<(), String> {
    let (xn, yn) = view.axis_names();
    let mut chart = ChartBuilder::on(area)
        .caption(view.name(), (FAMILY, 18))
        .margin(MARGIN)
        .x_label_area_size(LABEL_X)
        .y_label_area_size(LABEL_Y)
        .build_cartesian_2d(h0..h1, v0..v1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(xn)
        .y_desc(yn)
        .label_style((FAMILY, 13))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;
    if let Some(g) = ground_z {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(h0, v0), (h1, g)],
                RGBColor(225, 220, 205).filled(),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(h0, g), (h1, g)],
                ShapeStyle::from(&RGBColor(120, 110, 90)).stroke_width(2),
            )))
            .map_err(|e| e.to_string())?;
    }
    for s in shapes(scene, pose, view) {
        if s.hull.len() < 3 {
            continue;
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                s.hull.clone(),
                rgb(s.rgb, 1.0).filled(),
            )))
            .map_err(|e| e.to_string())?;
        let mut outline = s.hull.clone();
        outline.push(s.hull[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline,
                ShapeStyle::from(&rgb(s.rgb, 0.55)).stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
    }
    // joints on top: anchor dot, axis line (hinge), arrow (slide)
    let axis_len = 18.0 * scale;
    for j in &scene.joints {
        let Some((a, axis)) = scene.joint_frame(j, pose) else {
            continue;
        };
        let (ah, av, _) = view.project(&a);
        let (dh, dv, dd) = view.project(&axis);
        let black = ShapeStyle::from(&BLACK).stroke_width(2);
        let planar = (dh * dh + dv * dv).sqrt();
        match j.kind.as_str() {
            "hinge" if planar < 0.35 * dd.abs().max(1e-9) => {
                // axis out of the picture: ⊙
                chart
                    .draw_series([
                        Circle::new((ah, av), 7, ShapeStyle::from(&WHITE).filled()),
                        Circle::new((ah, av), 7, black),
                        Circle::new((ah, av), 2, ShapeStyle::from(&BLACK).filled()),
                    ])
                    .map_err(|e| e.to_string())?;
            }
            "hinge" | "slide" => {
                let (uh, uv) = (dh / planar.max(1e-9), dv / planar.max(1e-9));
                let p = (ah - uh * axis_len, av - uv * axis_len);
                let q = (ah + uh * axis_len, av + uv * axis_len);
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![p, q], black)))
                    .map_err(|e| e.to_string())?;
                if j.kind == "slide" {
                    for (tip, sgn) in [(q, 1.0), (p, -1.0)] {
                        let back = (
                            tip.0 - sgn * uh * 6.0 * scale,
                            tip.1 - sgn * uv * 6.0 * scale,
                        );
                        let side = (-uv * 4.0 * scale, uh * 4.0 * scale);
                        chart
                            .draw_series(std::iter::once(Polygon::new(
                                vec![
                                    tip,
                                    (back.0 + side.0, back.1 + side.1),
                                    (back.0 - side.0, back.1 - side.1),
                                ],
                                ShapeStyle::from(&BLACK).filled(),
                            )))
                            .map_err(|e| e.to_string())?;
                    }
                }
                chart
                    .draw_series([
                        Circle::new((ah, av), 5, ShapeStyle::from(&WHITE).filled()),
                        Circle::new((ah, av), 5, black),
                    ])
                    .map_err(|e| e.to_string())?;
            }
            _ => {
                chart
                    .draw_series([
                        Circle::new((ah, av), 6, ShapeStyle::from(&BLACK).filled()),
                        Circle::new((ah, av), 3, ShapeStyle::from(&WHITE).filled()),
                    ])
                    .map_err(|e| e.to_string())?;
            }
        }
        if !j.actuated && j.kind == "hinge" {
            // an unactuated hinge is drawn hollow grey
            chart
                .draw_series(std::iter::once(Circle::new(
                    (ah, av),
                    3,
                    ShapeStyle::from(&RGBColor(150, 150, 150)).filled(),
                )))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// A one-line description of a design for a picture's subtitle: bodies, joints, motors,
/// total limb length.
pub fn describe(model: &mjcf::Model) -> String {
    let tree = mjcf::KinematicTree::new(model);
    let limb_len: f64 = tree
        .bodies
        .iter()
        .filter_map(|b| b.limb.as_ref().map(|l| l.length))
        .sum();
    let hinges = model
        .joints
        .iter()
        .filter(|j| j.kind == mjcf::JointKind::Hinge)
        .count();
    format!(
        "{} bodies, {} hinges, {} motors, depth {}, limbs {:.2} m total, mass {:.2} kg",
        tree.num_links(),
        hinges,
        model.nu,
        tree.max_depth(),
        limb_len,
        tree.total_mass
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let pts = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
            (0.2, 0.7),
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        for c in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            assert!(h.contains(&c));
        }
        assert_eq!(convex_hull(&[(1.0, 1.0)]), vec![(1.0, 1.0)]);
    }

    #[test]
    fn side_view_depth_points_at_the_viewer() {
        // the camera sits at −y: a point at more negative y is nearer
        assert!(View::Side.project(&[0.0, -1.0, 0.0]).2 > View::Side.project(&[0.0, 1.0, 0.0]).2);
    }
}
