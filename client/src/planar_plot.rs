//! x-y plots of a planar robot (issue 13 §2, §4; the review's Fig. 4 and 5): the tip path
//! against the reference, the robot's shape ([`crate::planar_shape`]) at a few instants, and
//! the point obstacles (the minimum safe distance r filled, the avoidance distance R dashed).
//! Drawn for `hyriso` by `armctl replay FILE --plot OUT.png` (as `OUT-planar.png`) and by
//! `armctl scenario run hyriso-* --out DIR` (`DIR/hyriso-planar.png`). Equal scales on both
//! axes, so the arcs look like arcs.

use std::path::{Path, PathBuf};

use armd_core::model::JVec;
use armd_core::wire::Obstacle;
use plotters::prelude::*;

use crate::planar_shape::{HyrisoShape, PlanarShape};
use crate::plot::{register_fonts, PlotError};

/// What one x-y figure shows.
#[derive(Clone, Debug, Default)]
pub struct PlanarView {
    pub title: String,
    /// The measured tip path, m.
    pub tip: Vec<[f64; 2]>,
    /// The reference path, m (non-finite points leave gaps).
    pub reference: Vec<[f64; 2]>,
    /// The robot at a few instants, with their labels (`t = 1.50 s`).
    pub shapes: Vec<(String, PlanarShape)>,
    pub obstacles: Vec<Obstacle>,
}

/// How many instants the robot is drawn at.
pub const SHAPE_INSTANTS: usize = 5;

/// `SHAPE_INSTANTS` indices spread evenly over `0..n` (first and last included).
pub fn instants(n: usize) -> Vec<usize> {
    match n {
        0 => Vec::new(),
        1 => vec![0],
        _ => {
            let k = SHAPE_INSTANTS.min(n);
            (0..k).map(|i| i * (n - 1) / (k - 1).max(1)).collect()
        }
    }
}

/// The `hyriso` view of samples `(t, q, reference tip)`: the tip from the model's FK, the
/// shape at [`instants`].
pub fn hyriso_view(
    title: String,
    samples: &[(f64, JVec<6>, [f64; 2])],
    obstacles: Vec<Obstacle>,
) -> PlanarView {
    let shape = HyrisoShape::nominal();
    let tip = samples
        .iter()
        .map(|(_, q, _)| {
            let p = armd_core::model::RobotModel::fk(shape.robot(), q)
                .translation
                .vector;
            [p.x, p.y]
        })
        .collect();
    let shapes = instants(samples.len())
        .into_iter()
        .map(|k| {
            (
                format!("t = {:.2} s", samples[k].0),
                shape.at(&samples[k].1),
            )
        })
        .collect();
    PlanarView {
        title,
        tip,
        reference: samples.iter().map(|s| s.2).collect(),
        shapes,
        obstacles,
    }
}

/// The x-y figure of a `hyriso-*` scenario run, from its report's own series (the tip
/// panel's `x_d`, `y_d` and the joints panel's `theta1` .. `kappa4`, one value per sample)
/// and its `obstacles` parameter; `None` for another scenario or a report without them.
pub fn hyriso_scenario_view(
    report: &armd_core::scenario::ScenarioReport,
    obstacles: &[Vec<f64>],
) -> Option<PlanarView> {
    if !report.scenario.starts_with("hyriso") {
        return None;
    }
    let series = |label: &str| {
        report
            .figures
            .iter()
            .flat_map(|f| &f.panels)
            .flat_map(|p| &p.series)
            .find(|s| s.label == label)
            .map(|s| &s.values)
    };
    let (xd, yd) = (series("x_d")?, series("y_d")?);
    let q: Vec<&Vec<f64>> = armd_core::model::HYRISO_COORDINATES
        .iter()
        .map(|c| series(c))
        .collect::<Option<_>>()?;
    let n = report.t.len();
    if xd.len() != n || yd.len() != n || q.iter().any(|v| v.len() != n) {
        return None;
    }
    let samples: Vec<(f64, JVec<6>, [f64; 2])> = (0..n)
        .map(|k| {
            (
                report.t[k],
                JVec::<6>::from_fn(|i, _| q[i][k]),
                [xd[k], yd[k]],
            )
        })
        .collect();
    let obstacles = obstacles
        .iter()
        .filter(|o| o.len() == 4)
        .map(|o| Obstacle::new(o[0], o[1], o[2], o[3]))
        .collect();
    Some(hyriso_view(
        format!("{} ({}): x-y", report.scenario, report.controller),
        &samples,
        obstacles,
    ))
}

/// `OUT.png` -> `OUT-planar.png` (next to the time-series plot).
pub fn planar_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "plot".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-planar.png"))
}

fn circle(c: [f64; 2], radius: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|i| {
            let a = i as f64 / 72.0 * std::f64::consts::TAU;
            (c[0] + radius * a.cos(), c[1] + radius * a.sin())
        })
        .collect()
}

/// The square data range holding every point and obstacle band, padded by 5 %.
fn square_range(view: &PlanarView) -> ((f64, f64), (f64, f64)) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut add = |p: [f64; 2], pad: f64| {
        if p[0].is_finite() && p[1].is_finite() {
            lo = [lo[0].min(p[0] - pad), lo[1].min(p[1] - pad)];
            hi = [hi[0].max(p[0] + pad), hi[1].max(p[1] + pad)];
        }
    };
    for p in view.tip.iter().chain(&view.reference) {
        add(*p, 0.0);
    }
    for (_, s) in &view.shapes {
        for p in &s.polyline {
            add(*p, 0.0);
        }
    }
    for o in &view.obstacles {
        add([o.x, o.y], o.avoid_distance);
    }
    if !lo[0].is_finite() || !lo[1].is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-3) * 1.1;
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    (
        (c[0] - span / 2.0, c[0] + span / 2.0),
        (c[1] - span / 2.0, c[1] + span / 2.0),
    )
}

/// Runs of consecutive finite points.
fn finite_runs(points: &[[f64; 2]]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for p in points {
        if p[0].is_finite() && p[1].is_finite() {
            runs.last_mut().expect("never empty").push((p[0], p[1]));
        } else if !runs.last().expect("never empty").is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Draw `view` into the PNG `path`, `size` pixels square.
pub fn plot_planar(path: &Path, view: &PlanarView, size: u32) -> Result<(), PlotError> {
    let file = path.display().to_string();
    if view.tip.is_empty() && view.shapes.is_empty() {
        return Err(PlotError::Empty { file });
    }
    if !register_fonts() {
        return Err(PlotError::Font { file });
    }
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        file: file.clone(),
        message: e.to_string(),
    };
    let root = BitMapBackend::new(path, (size, size + 30)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let ((x0, x1), (y0, y1)) = square_range(view);
    let mut chart = ChartBuilder::on(&root)
        .caption(&view.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| draw_err(&e))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| draw_err(&e))?;
    let obstacle = RGBColor(200, 60, 60);
    for (k, o) in view.obstacles.iter().enumerate() {
        chart
            .draw_series(std::iter::once(Polygon::new(
                circle([o.x, o.y], o.safe_distance),
                obstacle.mix(0.35).filled(),
            )))
            .map_err(|e| draw_err(&e))?;
        let band = chart
            .draw_series(DashedLineSeries::new(
                circle([o.x, o.y], o.avoid_distance),
                4,
                3,
                ShapeStyle::from(&obstacle).stroke_width(1),
            ))
            .map_err(|e| draw_err(&e))?;
        if k == 0 {
            band.label("obstacles: r (filled), R (dashed)")
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], obstacle));
        }
    }
    let reference = RGBColor(90, 90, 90);
    for (k, run) in finite_runs(&view.reference).into_iter().enumerate() {
        let s = chart
            .draw_series(DashedLineSeries::new(
                run,
                5,
                4,
                ShapeStyle::from(&reference).stroke_width(1),
            ))
            .map_err(|e| draw_err(&e))?;
        if k == 0 {
            s.label("reference")
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], reference));
        }
    }
    let tip = RGBColor(31, 119, 180);
    for (k, run) in finite_runs(&view.tip).into_iter().enumerate() {
        let s = chart
            .draw_series(LineSeries::new(run, ShapeStyle::from(&tip).stroke_width(2)))
            .map_err(|e| draw_err(&e))?;
        if k == 0 {
            s.label("tip")
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], tip.stroke_width(2)));
        }
    }
    // Earlier instants lighter.
    let n = view.shapes.len().max(1);
    for (k, (label, shape)) in view.shapes.iter().enumerate() {
        let shade = (170.0 * (1.0 - (k + 1) as f64 / n as f64)) as u8;
        let color = RGBColor(shade, shade, shade.saturating_add(20));
        let line = ShapeStyle::from(&color).stroke_width(3);
        let s = chart
            .draw_series(LineSeries::new(
                shape.polyline.iter().map(|p| (p[0], p[1])),
                line,
            ))
            .map_err(|e| draw_err(&e))?;
        s.label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], line));
        chart
            .draw_series(
                shape
                    .joints
                    .iter()
                    .map(|p| Circle::new((p[0], p[1]), 3, color.filled())),
            )
            .map_err(|e| draw_err(&e))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| draw_err(&e))?;
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instants_spread_over_the_run() {
        assert_eq!(instants(0), Vec::<usize>::new());
        assert_eq!(instants(1), [0]);
        assert_eq!(instants(3), [0, 1, 2]);
        assert_eq!(instants(101), [0, 25, 50, 75, 100]);
        assert_eq!(
            planar_path(Path::new("out/rec.png")),
            Path::new("out/rec-planar.png")
        );
    }

    #[test]
    fn a_view_is_drawn_with_its_shapes_and_obstacles() {
        let q0 = JVec::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        let samples: Vec<(f64, JVec<6>, [f64; 2])> = (0..50)
            .map(|k| {
                let mut q = q0;
                q[3] += 0.01 * k as f64;
                (k as f64 * 0.1, q, [f64::NAN, f64::NAN])
            })
            .collect();
        let view = hyriso_view(
            "test".into(),
            &samples,
            vec![Obstacle::new(0.5, 0.2, 0.06, 0.03)],
        );
        assert_eq!(view.shapes.len(), SHAPE_INSTANTS);
        assert_eq!(view.shapes[4].0, "t = 4.90 s");
        // The tip path passes through the drawn tips.
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-12;
        assert!(close(view.shapes[0].1.joints[4], view.tip[0]));
        assert!(close(view.shapes[4].1.joints[4], view.tip[49]));
        let dir = std::env::temp_dir().join(format!("armctl-planar-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.png");
        plot_planar(&path, &view, 500).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
