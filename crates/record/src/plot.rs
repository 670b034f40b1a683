//! PNG plots: line plots of time series and scatter plots for landing dispersion.
//!
//! Text is rendered by plotters' `ab_glyph` backend from DejaVu Sans embedded in the binary
//! (the `dejavu` crate), registered once under the family name `sans-serif`, so plots need
//! no system fonts or fontconfig.
//!
//! Ranges are chosen from the finite data (NaN and infinities are skipped: a line is broken
//! where a value is not finite), padded by 5 %; a constant series gets a range of ±5 % of its
//! value (±1 around zero).

use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// Default image size, pixels.
pub const DEFAULT_SIZE: (u32, u32) = (1024, 640);

/// The font family every plot uses.
const FONT: &str = "sans-serif";

/// Registers the embedded font once. Returns false if the font could not be parsed (which
/// would be a packaging bug; text then fails to draw and the plot call reports it).
pub(crate) fn ensure_font() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(
            FONT,
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        )
        .is_ok()
    })
}

/// A named line or point set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Series<'a> {
    pub name: &'a str,
    pub points: &'a [(f64, f64)],
}

/// Tableau-10 colours: distinguishable and colour-blind friendlier than pure RGB.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Range of the finite values of `it`, padded; see the module documentation.
pub fn auto_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    // A constant series, or one that varies only by round-off (a swing angle of 1e-15 deg
    // in a symmetric drop): shown as constant, about 0 when it is round-off about 0, so the
    // ticks do not all read "0.0" / "-0.0".
    let mag = lo.abs().max(hi.abs());
    if hi - lo <= 1e-9 * mag.max(1.0) {
        let c = if mag <= 1e-9 { 0.0 } else { 0.5 * (lo + hi) };
        let d = if c == 0.0 { 1.0 } else { 0.05 * c.abs() };
        return (c - d, c + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// A tick label on an axis spanning `span`: one decimal more than ticks about a tenth of the
/// span apart need (steps of 0.25 stay distinct), trailing zeros dropped, and no "-0" (a
/// tick at round-off below zero reads "0").
pub fn tick_label(v: f64, span: f64) -> String {
    let decimals = if span.is_finite() && span > 0.0 {
        (-(span / 10.0).log10()).ceil().clamp(0.0, 9.0) as usize + 1
    } else {
        2
    };
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Splits points into runs of finite points (a line is broken at NaN/inf).
fn finite_runs(points: &[(f64, f64)]) -> impl Iterator<Item = &[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|run| !run.is_empty())
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Options of a line plot. `Default` gives 1024 x 640 with linear axes.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [Series<'a>],
    pub size: (u32, u32),
    /// Fixed ranges instead of automatic ones.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Half-widths of vertical uncertainty bars, one slice per series (index-aligned with
    /// its points; empty: none); the points of a series with bars are also marked.
    pub y_errors: &'a [&'a [f64]],
}

impl Default for LinePlot<'_> {
    fn default() -> Self {
        LinePlot {
            title: "",
            x_label: "",
            y_label: "",
            series: &[],
            size: DEFAULT_SIZE,
            x_range: None,
            y_range: None,
            y_errors: &[],
        }
    }
}

/// Writes a PNG line plot (1024 x 640) of `series`, with a legend when there are several.
pub fn line_plot(
    path: impl AsRef<Path>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> Result<()> {
    line_plot_with(
        path,
        &LinePlot {
            title,
            x_label,
            y_label,
            series,
            ..LinePlot::default()
        },
    )
}

/// Environment variable naming a file that every plot written appends its tick labels to.
pub const AUDIT_ENV: &str = "PARADYN_PLOT_AUDIT";

/// With [`AUDIT_ENV`] set to a file, append one JSON line `{"file", "x", "y"}` with the tick
/// labels of the plot just written (a test checks that every plot of every command has
/// readable axes). Errors are ignored: the audit never fails a run.
fn audit(path: &Path, ticks: impl FnOnce() -> (Vec<String>, Vec<String>)) {
    let Some(log) = std::env::var_os(AUDIT_ENV) else {
        return;
    };
    let (x, y) = ticks();
    let line = serde_json::json!({"file": path.display().to_string(), "x": x, "y": y});
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
    {
        use std::io::Write as _;
        let _ = writeln!(f, "{line}");
    }
}

/// Writes a PNG line plot with full options.
pub fn line_plot_with(path: impl AsRef<Path>, plot: &LinePlot<'_>) -> Result<()> {
    let path = path.as_ref();
    ensure_font();
    let root = BitMapBackend::new(path, plot.size).into_drawing_area();
    draw_line_plot(&root, plot).map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    audit(path, || line_plot_ticks(plot));
    Ok(())
}

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_line_plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &LinePlot<'_>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let all = || plot.series.iter().flat_map(|s| s.points.iter());
    let err = |i: usize, k: usize| {
        plot.y_errors
            .get(i)
            .and_then(|e| e.get(k))
            .copied()
            .filter(|e| e.is_finite())
            .unwrap_or(0.0)
    };
    // The bars' ends count in the range.
    let bar_ends = || {
        plot.series.iter().enumerate().flat_map(move |(i, s)| {
            s.points
                .iter()
                .enumerate()
                .flat_map(move |(k, p)| [p.1 - err(i, k), p.1 + err(i, k)])
        })
    };
    let (x0, x1) = plot
        .x_range
        .unwrap_or_else(|| auto_range(all().map(|p| p.0)));
    let (y0, y1) = plot
        .y_range
        .unwrap_or_else(|| auto_range(all().map(|p| p.1).chain(bar_ends())));
    let mut chart = ChartBuilder::on(root)
        .caption(plot.title, (FONT, 26))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(84)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(plot.x_label)
        .y_desc(plot.y_label)
        .x_label_formatter(&|v| tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (i, s) in plot.series.iter().enumerate() {
        let c = color(i);
        let style = ShapeStyle::from(&c).stroke_width(2);
        if plot.y_errors.get(i).is_some_and(|e| !e.is_empty()) {
            let finite = s
                .points
                .iter()
                .enumerate()
                .filter(|(_, p)| p.0.is_finite() && p.1.is_finite());
            chart.draw_series(finite.clone().map(|(k, &(x, y))| {
                let e = err(i, k);
                ErrorBar::new_vertical(x, y - e, y, y + e, style.filled(), 10)
            }))?;
            chart.draw_series(finite.map(|(_, &p)| Circle::new(p, 4, style.filled())))?;
        }
        let mut labelled = false;
        for run in finite_runs(s.points) {
            let drawn = chart.draw_series(LineSeries::new(run.iter().copied(), style))?;
            // One legend entry per series, however many runs it is broken into.
            if !labelled && !s.name.is_empty() {
                drawn.label(s.name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
                labelled = true;
            }
        }
    }
    if plot.series.len() > 1 {
        chart
            .configure_series_labels()
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// An ellipse drawn on a scatter plot (e.g. a CEP or 2-sigma dispersion ellipse).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse<'a> {
    pub label: &'a str,
    pub center: (f64, f64),
    /// Semi-axes along the ellipse's own axes, before rotation.
    pub semi_axes: (f64, f64),
    /// Rotation of the first semi-axis from +x, counter-clockwise, radians.
    pub angle_rad: f64,
}

impl Ellipse<'_> {
    /// `n` points around the ellipse, closed (first point repeated).
    pub fn outline(&self, n: usize) -> Vec<(f64, f64)> {
        let (s, c) = self.angle_rad.sin_cos();
        (0..=n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                let (u, v) = (self.semi_axes.0 * t.cos(), self.semi_axes.1 * t.sin());
                (self.center.0 + c * u - s * v, self.center.1 + s * u + c * v)
            })
            .collect()
    }
}

/// A scatter plot with optional ellipses, polylines and a marked target point.
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterPlot<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Point sets, each in its own colour.
    pub points: &'a [Series<'a>],
    pub ellipses: &'a [Ellipse<'a>],
    pub polylines: &'a [Series<'a>],
    /// Target (e.g. the intended impact point), drawn as a red cross.
    pub target: Option<(f64, f64)>,
    /// Same scale on both axes (ground plots).
    pub equal_aspect: bool,
    pub size: (u32, u32),
}

impl Default for ScatterPlot<'_> {
    fn default() -> Self {
        ScatterPlot {
            title: "",
            x_label: "",
            y_label: "",
            points: &[],
            ellipses: &[],
            polylines: &[],
            target: None,
            equal_aspect: true,
            size: DEFAULT_SIZE,
        }
    }
}

/// Writes a PNG scatter plot.
pub fn scatter_plot(path: impl AsRef<Path>, plot: &ScatterPlot<'_>) -> Result<()> {
    let path = path.as_ref();
    ensure_font();
    let root = BitMapBackend::new(path, plot.size).into_drawing_area();
    draw_scatter_plot(&root, plot).map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    audit(path, || scatter_plot_ticks(plot));
    Ok(())
}

fn draw_scatter_plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &ScatterPlot<'_>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let outlines: Vec<Vec<(f64, f64)>> = plot.ellipses.iter().map(|e| e.outline(120)).collect();
    let all: Vec<(f64, f64)> = plot
        .points
        .iter()
        .chain(plot.polylines)
        .flat_map(|s| s.points.iter().copied())
        .chain(outlines.iter().flatten().copied())
        .chain(plot.target)
        .collect();
    let (mut x0, mut x1) = auto_range(all.iter().map(|p| p.0));
    let (mut y0, mut y1) = auto_range(all.iter().map(|p| p.1));
    const MARGIN: u32 = 16;
    const X_AREA: u32 = 56;
    const Y_AREA: u32 = 84;
    const CAPTION: u32 = 40;
    if plot.equal_aspect {
        // Widen the shorter range so one metre is as many pixels on both axes.
        let (w, h) = plot.size;
        let pw = f64::from(w.saturating_sub(2 * MARGIN + Y_AREA).max(1));
        let ph = f64::from(h.saturating_sub(2 * MARGIN + X_AREA + CAPTION).max(1));
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
        (y0, y1) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
    }
    let mut chart = ChartBuilder::on(root)
        .caption(plot.title, (FONT, 26))
        .margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(plot.x_label)
        .y_desc(plot.y_label)
        .x_label_formatter(&|v| tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let mut legend = 0;
    let mut colour = 0;
    for s in plot.points {
        let c = color(colour);
        colour += 1;
        let finite = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let drawn = chart.draw_series(finite.map(|p| Circle::new(p, 3, c.filled())))?;
        if !s.name.is_empty() {
            drawn
                .label(s.name)
                .legend(move |(x, y)| Circle::new((x + 12, y), 4, c.filled()));
            legend += 1;
        }
    }
    for (e, outline) in plot.ellipses.iter().zip(&outlines) {
        let c = color(colour);
        colour += 1;
        let drawn =
            chart.draw_series(LineSeries::new(outline.iter().copied(), c.stroke_width(2)))?;
        if !e.label.is_empty() {
            drawn.label(e.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
            });
            legend += 1;
        }
    }
    for s in plot.polylines {
        let c = color(colour);
        colour += 1;
        let mut labelled = false;
        for run in finite_runs(s.points) {
            let drawn =
                chart.draw_series(LineSeries::new(run.iter().copied(), c.stroke_width(2)))?;
            if !labelled && !s.name.is_empty() {
                drawn.label(s.name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
                labelled = true;
                legend += 1;
            }
        }
    }
    if let Some(t) = plot.target {
        let red = RGBColor(200, 0, 0);
        chart
            .draw_series(std::iter::once(Cross::new(t, 9, red.stroke_width(3))))?
            .label("target")
            .legend(move |(x, y)| Cross::new((x + 12, y), 6, red.stroke_width(2)));
        legend += 1;
    }
    if legend > 0 {
        chart
            .configure_series_labels()
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;

/// A line plot that owns its data: what a command plots, built apart from the drawing so a
/// test can check it ([`PlotSpec::ticks`]) without reading a PNG.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSpec {
    /// File name (in the run directory).
    pub file: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Named series.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

impl PlotSpec {
    fn with<R>(&self, f: impl FnOnce(&LinePlot<'_>) -> R) -> R {
        let series: Vec<Series<'_>> = self
            .series
            .iter()
            .map(|(n, p)| Series { name: n, points: p })
            .collect();
        f(&LinePlot {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            series: &series,
            ..LinePlot::default()
        })
    }

    /// Write the PNG into `dir`.
    pub fn render(&self, dir: &Path) -> Result<()> {
        self.with(|p| line_plot_with(dir.join(&self.file), p))
    }

    /// The tick labels the plot draws on its x and y axes, in drawing order (read from the
    /// drawing itself, through a backend that records text).
    pub fn ticks(&self) -> (Vec<String>, Vec<String>) {
        self.with(line_plot_ticks)
    }
}

/// Texts drawn, with their anchor positions (pixels).
type Texts = std::rc::Rc<std::cell::RefCell<Vec<(String, (i32, i32))>>>;

/// A drawing backend that draws nothing and records every text with its anchor position.
struct TextRecorder {
    size: (u32, u32),
    texts: Texts,
}

impl DrawingBackend for TextRecorder {
    type ErrorType = std::io::Error;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(
        &mut self,
    ) -> std::result::Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(
        &mut self,
    ) -> std::result::Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        _: plotters_backend::BackendCoord,
        _: plotters_backend::BackendColor,
    ) -> std::result::Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_text<S: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        _style: &S,
        pos: plotters_backend::BackendCoord,
    ) -> std::result::Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.texts.borrow_mut().push((text.to_string(), pos));
        Ok(())
    }
}

/// The numeric labels of a drawing split by axis: the x-axis labels share a row, the
/// y-axis labels a column (the largest such groups).
fn axis_ticks(texts: &[(String, (i32, i32))]) -> (Vec<String>, Vec<String>) {
    let numeric: Vec<&(String, (i32, i32))> = texts
        .iter()
        .filter(|(t, _)| t.trim().parse::<f64>().is_ok())
        .collect();
    let group = |key: &dyn Fn(&(i32, i32)) -> i32| -> Vec<String> {
        let mut counts: std::collections::BTreeMap<i32, usize> = Default::default();
        for (_, p) in &numeric {
            *counts.entry(key(p)).or_default() += 1;
        }
        let best = counts.iter().max_by_key(|(_, n)| **n).map(|(k, _)| *k);
        numeric
            .iter()
            .filter(|(_, p)| Some(key(p)) == best)
            .map(|(t, _)| t.clone())
            .collect()
    };
    (group(&|p| p.1), group(&|p| p.0))
}

/// The axis tick labels of what `draw` draws on a `size` canvas.
fn recorded_ticks(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<TextRecorder, Shift>),
) -> (Vec<String>, Vec<String>) {
    ensure_font();
    let texts = Texts::default();
    let rec = TextRecorder {
        size,
        texts: std::rc::Rc::clone(&texts),
    };
    draw(&rec.into_drawing_area());
    let texts = texts.borrow();
    axis_ticks(&texts)
}

/// The tick labels of a line plot on its x and y axes.
pub fn line_plot_ticks(plot: &LinePlot<'_>) -> (Vec<String>, Vec<String>) {
    recorded_ticks(plot.size, |root| {
        let _ = draw_line_plot(root, plot);
    })
}

/// The tick labels of a scatter plot on its x and y axes.
pub fn scatter_plot_ticks(plot: &ScatterPlot<'_>) -> (Vec<String>, Vec<String>) {
    recorded_ticks(plot.size, |root| {
        let _ = draw_scatter_plot(root, plot);
    })
}
