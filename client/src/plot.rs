//! PNG plots of plain time series (plotters, bitmap backend): stacked panels sharing one time
//! axis, each with several labelled lines and optional dashed threshold lines. Used by
//! `armctl scenario run` and by `armctl replay --plot`; the caller turns its data into
//! [`Panel`]s, this module only draws.
//!
//! Text is rendered by plotters' pure-Rust `ab_glyph` path with DejaVu Sans (the `dejavu`
//! crate's bundled TTF, Bitstream Vera / DejaVu licence), registered as `sans-serif`: no
//! fontconfig or freetype is needed on the machine.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::register_font;

/// What is drawn: core's figure data (a scenario declares its plots with these types; replay
/// and the demo build the same ones). One line of a panel is a [`Series`] (label, one value per
/// time sample, dashed or solid); a [`Panel`] stacks series with thresholds (drawn dashed in
/// grey) and an optional fixed y range (values outside are clipped).
pub use armd_core::scenario::{FigurePanel as Panel, FigureSeries as Series};

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("plot {file}: series {series:?} of panel {panel:?} has {got} values for {expected} time samples")]
    Length {
        file: String,
        panel: String,
        series: String,
        got: usize,
        expected: usize,
    },
    #[error("plot {file}: no time samples")]
    Empty { file: String },
    #[error("plot {file}: {message}")]
    Draw { file: String, message: String },
    #[error("plot {file}: the bundled font (DejaVu Sans) was not accepted by the renderer")]
    Font { file: String },
}

/// Registers the bundled font as `sans-serif` (normal and bold), once per process.
pub(crate) fn register_fonts() -> bool {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *REGISTERED.get_or_init(|| {
        register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold()).is_ok()
    })
}

const THRESHOLD_COLORS: [RGBColor; 3] = [
    RGBColor(110, 110, 110),
    RGBColor(200, 80, 80),
    RGBColor(230, 150, 40),
];

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Draw `panels` stacked vertically over the time vector `t` (s) into the PNG `path`.
/// Width is `width` pixels, each panel `panel_height` pixels high.
pub fn plot_panels(
    path: &Path,
    title: &str,
    t: &[f64],
    panels: &[Panel],
    width: u32,
    panel_height: u32,
) -> Result<(), PlotError> {
    let file = path.display().to_string();
    if t.is_empty() {
        return Err(PlotError::Empty { file });
    }
    if !register_fonts() {
        return Err(PlotError::Font { file });
    }
    for panel in panels {
        for s in &panel.series {
            if s.values.len() != t.len() {
                return Err(PlotError::Length {
                    file,
                    panel: panel.title.clone(),
                    series: s.label.clone(),
                    got: s.values.len(),
                    expected: t.len(),
                });
            }
        }
    }
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        file: file.clone(),
        message: e.to_string(),
    };
    let height = 40 + panel_height * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| draw_err(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    let (t0, t1) = (t[0], *t.last().unwrap());
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (lo, hi) = panel.y_range.unwrap_or_else(|| auto_range(panel));
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(64)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(|e| draw_err(&e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(panel.y_label.as_str())
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| draw_err(&e))?;
        // A threshold with an empty label continues the previous one (e.g. the -μ of ±μ).
        let mut color_index = 0;
        for (k, (label, value)) in panel.thresholds.iter().enumerate() {
            if !label.is_empty() && k > 0 {
                color_index += 1;
            }
            let color = THRESHOLD_COLORS[color_index % THRESHOLD_COLORS.len()];
            let style = ShapeStyle::from(&color).stroke_width(1);
            let anno = chart
                .draw_series(DashedLineSeries::new(
                    [(t0, *value), (t1, *value)],
                    6,
                    4,
                    style,
                ))
                .map_err(|e| draw_err(&e))?;
            if !label.is_empty() {
                anno.label(label.as_str())
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], color));
            }
        }
        for (k, s) in panel.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let style = ShapeStyle::from(&color).stroke_width(if s.dashed { 1 } else { 2 });
            // Split at non-finite values so that gaps stay gaps; clip to the range.
            let mut first = true;
            for run in finite_runs(t, &s.values, lo, hi) {
                let anno = if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(run, 5, 4, style))
                        .map_err(|e| draw_err(&e))?
                } else {
                    chart
                        .draw_series(LineSeries::new(run, style))
                        .map_err(|e| draw_err(&e))?
                };
                if first {
                    anno.label(s.label.as_str()).legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                    });
                    first = false;
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| draw_err(&e))?;
    }
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

/// Data range of a panel's finite values (and thresholds), padded by 5 %.
fn auto_range(panel: &Panel) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let values = panel.series.iter().flat_map(|s| s.values.iter().copied());
    for v in values
        .chain(panel.thresholds.iter().map(|(_, v)| *v))
        .filter(|v| v.is_finite())
    {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

/// Runs of consecutive finite samples, clipped to `[lo, hi]`.
fn finite_runs(t: &[f64], v: &[f64], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for (&ti, &vi) in t.iter().zip(v) {
        if vi.is_finite() {
            current.push((ti, vi.clamp(lo, hi)));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_and_rejects_mismatched_lengths() {
        let dir = std::env::temp_dir().join(format!("armctl-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let sin: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        let mut gap = sin.clone();
        gap[50] = f64::NAN;
        let panel = Panel::new("test", "y")
            .with(Series::solid("sin", sin))
            .with(Series::dashed("gap", gap))
            .threshold("half", 0.5);
        let path = dir.join("ok.png");
        plot_panels(&path, "title", &t, std::slice::from_ref(&panel), 400, 200).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let bad = Panel::new("bad", "y").with(Series::solid("short", vec![0.0; 3]));
        let err = plot_panels(&dir.join("bad.png"), "t", &t, &[bad], 400, 200).unwrap_err();
        assert!(
            err.to_string()
                .contains("series \"short\" of panel \"bad\" has 3 values for 200 time samples"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
