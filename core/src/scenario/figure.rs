//! Plots a scenario declares, as plain data: stacked panels of time series over the run's
//! time vector, drawn by the client (`armctl scenario run --out`), so that a scenario's plots
//! live with its definition and any front end can draw them.

/// One line of a panel: one value per sample of the report's time vector.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureSeries {
    pub label: String,
    pub values: Vec<f64>,
    /// Drawn dashed (e.g. the desired value against a solid actual one).
    pub dashed: bool,
}

impl FigureSeries {
    pub fn solid(label: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            values,
            dashed: false,
        }
    }

    pub fn dashed(label: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            values,
            dashed: true,
        }
    }
}

/// One panel.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FigurePanel {
    pub title: String,
    pub y_label: String,
    pub series: Vec<FigureSeries>,
    /// Horizontal reference lines (label, value); an empty label continues the previous one
    /// (the `-μ` of `±μ`).
    pub thresholds: Vec<(String, f64)>,
    /// Fixed y range (values outside are clipped), else automatic.
    pub y_range: Option<(f64, f64)>,
}

impl FigurePanel {
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            y_label: y_label.into(),
            ..Default::default()
        }
    }

    pub fn with(mut self, series: FigureSeries) -> Self {
        self.series.push(series);
        self
    }

    pub fn threshold(mut self, label: impl Into<String>, value: f64) -> Self {
        self.thresholds.push((label.into(), value));
        self
    }

    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// One image: a file name (PNG, in the output directory), a title and its panels.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub file: String,
    pub title: String,
    pub panels: Vec<FigurePanel>,
    /// Pixel height of each panel (width is the client's).
    pub panel_height: u32,
}
