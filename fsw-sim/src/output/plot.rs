//! Line plots, as PNG and SVG: the drawing every figure of the program goes through.
//!
//! ```text
//!   Series       one labelled line; non-finite points become gaps, long runs a min/max envelope
//!   LinePlot     title, axis labels with units, legend, optional log x and y; .png + .svg
//!   axes         padded linear ranges, whole decades on log axes, tick labels fitted to the span
//! ```
//!
//! Text is drawn with the DejaVu Sans font embedded from `assets/DejaVuSans.ttf`, registered
//! once with plotters as `sans-serif`, so the figures do not depend on system fonts.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

/// The embedded TrueType font (DejaVu Sans, see `assets/README.md` for its licence).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Pixel size of every figure (width, height).
pub const PLOT_SIZE: (u32, u32) = (1000, 560);

/// Longest segment drawn point by point; longer ones are reduced to a min/max envelope.
const MAX_POINTS_PER_SEGMENT: usize = 4000;

/// Number of min/max buckets a long segment is reduced to.
const DECIMATION_BUCKETS: usize = 1500;

/// Line colours (the "tab10" palette), cycled when there are more series.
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

/// Registers the embedded font with plotters as `sans-serif` (once per process).
///
/// Every drawing function calls this; it is public so that other plotting code in the
/// program can rely on the same font.
pub fn ensure_font() -> Result<()> {
    // The outcome is kept for every later call. plotters' font error has neither
    // `Display` nor `Debug` (nor `Error`): there is no source to keep, only the fact.
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font("sans-serif", FontStyle::Normal, FONT)
                .map_err(|_| "the embedded font assets/DejaVuSans.ttf could not be loaded".to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

/// One labelled line of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points in order; a non-finite point (or, on a log axis, y <= 0) breaks the line.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from paired x and y slices (the longer one is truncated to the shorter).
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Self { label: label.into(), points: x.iter().copied().zip(y.iter().copied()).collect() }
    }

    /// The runs of drawable points, split wherever a point is not drawable.
    fn segments(&self, log_x: bool, log_y: bool) -> Vec<Vec<(f64, f64)>> {
        let mut segments = Vec::new();
        let mut current = Vec::new();
        for &(x, y) in &self.points {
            if x.is_finite() && y.is_finite() && (!log_x || x > 0.0) && (!log_y || y > 0.0) {
                current.push((x, y));
            } else if !current.is_empty() {
                segments.push(std::mem::take(&mut current));
            }
        }
        if !current.is_empty() {
            segments.push(current);
        }
        segments.into_iter().map(|s| decimate(&s)).collect()
    }
}

/// Reduces a long segment to the min and max of each of `DECIMATION_BUCKETS` index buckets,
/// which keeps its visual envelope.
fn decimate(segment: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let n = segment.len();
    if n <= MAX_POINTS_PER_SEGMENT {
        return segment.to_vec();
    }
    let mut out = Vec::with_capacity(2 * DECIMATION_BUCKETS + 2);
    out.push(segment[0]);
    for b in 0..DECIMATION_BUCKETS {
        let chunk = &segment[b * n / DECIMATION_BUCKETS..(b + 1) * n / DECIMATION_BUCKETS];
        if chunk.is_empty() {
            continue;
        }
        let (mut i_min, mut i_max) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[i_min].1 {
                i_min = i;
            }
            if p.1 > chunk[i_max].1 {
                i_max = i;
            }
        }
        let (a, b) = (i_min.min(i_max), i_min.max(i_max));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(segment[n - 1]);
    out
}

/// A line plot with a title, axis labels, a legend and one or more series.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Caption drawn above the plot.
    pub title: String,
    /// X-axis label, with its unit (e.g. `time [s]`).
    pub x_label: String,
    /// Y-axis label, with its unit.
    pub y_label: String,
    /// Logarithmic x axis (points with x <= 0 are skipped).
    pub log_x: bool,
    /// Logarithmic y axis (points with y <= 0 are skipped).
    pub log_y: bool,
    /// The lines, drawn in order, coloured from a fixed palette.
    pub series: Vec<Series>,
    /// Size in pixels (width, height); [`PLOT_SIZE`] by default.
    pub size: (u32, u32),
}

impl LinePlot {
    /// An empty linear plot of [`PLOT_SIZE`].
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
            series: Vec::new(),
            size: PLOT_SIZE,
        }
    }

    /// Sets the logarithmic x axis on or off (frequency axes).
    #[must_use]
    pub fn with_log_x(mut self, log_x: bool) -> Self {
        self.log_x = log_x;
        self
    }

    /// Sets the logarithmic y axis on or off.
    #[must_use]
    pub fn with_log_y(mut self, log_y: bool) -> Self {
        self.log_y = log_y;
        self
    }

    /// Adds a series.
    #[must_use]
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Writes `dir/{stem}.png` and `dir/{stem}.svg`; returns the two paths (PNG first).
    pub fn write_png_svg(&self, dir: &Path, stem: &str) -> Result<[PathBuf; 2]> {
        let png = dir.join(format!("{stem}.png"));
        let svg = dir.join(format!("{stem}.svg"));
        self.write_png(&png)?;
        self.write_svg(&svg)?;
        Ok([png, svg])
    }

    /// Writes the plot as a PNG file.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let root = BitMapBackend::new(path, self.size).into_drawing_area();
        self.render(&root).with_context(|| format!("cannot draw {}", path.display()))
    }

    /// Writes the plot as an SVG file.
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        let root = SVGBackend::new(path, self.size).into_drawing_area();
        self.render(&root).with_context(|| format!("cannot draw {}", path.display()))
    }

    /// The plot as an SVG document in a string.
    pub fn to_svg_string(&self) -> Result<String> {
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, self.size).into_drawing_area();
            self.render(&root).with_context(|| format!("cannot draw the plot {:?} as SVG", self.title))?;
        }
        Ok(buf)
    }

    /// Whether there is anything to draw: an error (naming the plot) if there are no series, or
    /// no series has a drawable point (finite, and positive on a log axis).
    pub fn check_drawable(&self) -> Result<()> {
        if self.series.is_empty() {
            bail!("the plot {:?} has no series", self.title);
        }
        let drawable = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0);
        if !self.series.iter().any(|s| s.points.iter().any(drawable)) {
            let why = if self.log_x || self.log_y { "finite (positive on a log axis)" } else { "finite" };
            bail!("the plot {:?} has no {why} data points to draw", self.title);
        }
        Ok(())
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        ensure_font()?;
        self.check_drawable()?;
        let segments: Vec<Vec<Vec<(f64, f64)>>> = self.series.iter().map(|s| s.segments(self.log_x, self.log_y)).collect();
        let all = || segments.iter().flatten().flatten();
        root.fill(&WHITE).map_err(draw_error)?;
        if self.log_y {
            let y_range = decade_range(all().map(|p| p.1));
            // One style on the whole axis: `1e-3` ticks if any of it is outside 0.01..1e4.
            let scientific = y_range.start < 0.9e-2 || y_range.end > 1.1e4;
            // Within a single decade, ask for enough labels that plotters puts ticks at 2x, 3x,
            // ... 9x, and leave 7x and 9x unlabelled where they would crowd.
            let single_decade = (y_range.end / y_range.start).log10().round() <= 1.0;
            let labels = if single_decade { 10 } else { 9 };
            let fmt = move |v: &f64| {
                let mantissa = (*v / 10f64.powf((v.log10() + 1e-9).floor())).round();
                if single_decade && (mantissa == 7.0 || mantissa == 9.0) { String::new() } else { format_log_tick(*v, scientific) }
            };
            self.draw_with_x(root, &segments, y_range.clone().log_scale(), labels, &fmt)?;
        } else {
            let y_range = padded_linear_range(all().map(|p| p.1));
            let span = y_range.end - y_range.start;
            let fmt = move |v: &f64| format_linear_tick(*v, span);
            self.draw_with_x(root, &segments, y_range, 9, &fmt)?;
        }
        root.present().map_err(draw_error)?;
        Ok(())
    }

    /// Picks the x axis (linear or decades) and draws.
    fn draw_with_x<DB, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        segments: &[Vec<Vec<(f64, f64)>>],
        y_range: Y,
        y_labels: usize,
        y_fmt: &dyn Fn(&f64) -> String,
    ) -> Result<()>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        Y: AsRangedCoord<Value = f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let xs = || segments.iter().flatten().flatten().map(|p| p.0);
        if self.log_x {
            // The whole decades the data spans, without the padding a y axis gets.
            let (lo, hi) = xs().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let (lo_exp, hi_exp) = ((lo.log10() + 1e-9).floor(), (hi.log10() - 1e-9).ceil().max((lo.log10() + 1e-9).floor() + 1.0));
            let x_range = 10f64.powf(lo_exp) * (1.0 - 1e-9)..10f64.powf(hi_exp) * (1.0 + 1e-9);
            let scientific = x_range.start < 0.9e-2 || x_range.end > 1.1e4;
            let x_fmt = move |v: &f64| format_log_tick(*v, scientific);
            self.draw_chart(root, segments, x_range.log_scale(), &x_fmt, y_range, y_labels, y_fmt)
        } else {
            let x_range = padded_linear_range(xs());
            let x_span = x_range.end - x_range.start;
            let x_fmt = move |v: &f64| format_linear_tick(*v, x_span);
            self.draw_chart(root, segments, x_range, &x_fmt, y_range, y_labels, y_fmt)
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn draw_chart<DB, X, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        segments: &[Vec<Vec<(f64, f64)>>],
        x_range: X,
        x_fmt: &dyn Fn(&f64) -> String,
        y_range: Y,
        y_labels: usize,
        y_fmt: &dyn Fn(&f64) -> String,
    ) -> Result<()>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        X: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y: AsRangedCoord<Value = f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(96)
            .build_cartesian_2d(x_range, y_range)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style(("sans-serif", 19))
            .label_style(("sans-serif", 15))
            .x_labels(10)
            .y_labels(y_labels)
            .x_label_formatter(x_fmt)
            .y_label_formatter(y_fmt)
            .light_line_style(RGBColor(0, 0, 0).mix(0.05))
            .bold_line_style(RGBColor(0, 0, 0).mix(0.15))
            .draw()
            .map_err(draw_error)?;
        for (i, (series, segs)) in self.series.iter().zip(segments).enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let style = color.stroke_width(2);
            let label = if !segs.is_empty() {
                series.label.clone()
            } else if self.log_y && series.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()) {
                format!("{} (all <= 0, not shown)", series.label)
            } else {
                format!("{} (no data)", series.label)
            };
            // The first draw call carries the legend entry; the rest of the segments follow it.
            let first = segs.first().map(Vec::as_slice).unwrap_or(&[]);
            chart
                .draw_series(LineSeries::new(first.iter().copied(), style))
                .map_err(draw_error)?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
            for seg in segs.iter().skip(1) {
                chart.draw_series(LineSeries::new(seg.iter().copied(), style)).map_err(draw_error)?;
            }
            // An isolated point (a one-point segment) would be invisible as a line.
            let lone = segs.iter().filter(|s| s.len() == 1).map(|s| Circle::new(s[0], 3, color.filled()));
            chart.draw_series(lone).map_err(draw_error)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .margin(12)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(0, 0, 0).mix(0.4))
            .draw()
            .map_err(draw_error)?;
        Ok(())
    }
}

fn draw_error<E: std::error::Error + Send + Sync + 'static>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow::Error::new(e).context("plotting failed")
}

/// Min..max of the values with 5 % padding; a constant series gets a band around its value.
fn padded_linear_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let span = hi - lo;
    // Treat a span that is tiny relative to the magnitude as constant: the axis could not label it.
    if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad)..(hi + pad)
    } else {
        (lo - 0.05 * span)..(hi + 0.05 * span)
    }
}

/// The range of whole decades that contains the (positive) values, at least one decade wide.
fn decade_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    // A line lying on a decade boundary would hide in the frame: keep a little room.
    let mut lo_exp = (lo.log10() - 0.05).floor();
    let mut hi_exp = (hi.log10() + 0.05).ceil();
    if hi_exp <= lo_exp {
        lo_exp -= 0.5;
        hi_exp += 0.5;
    }
    // Widened by a hair so that rounding in the axis' ln() does not drop the end decades' ticks.
    10f64.powf(lo_exp) * (1.0 - 1e-9)..10f64.powf(hi_exp) * (1.0 + 1e-9)
}

/// A tick label for a linear axis spanning `span`: fixed decimals fitted to the tick spacing,
/// scientific notation for very large or small magnitudes.
fn format_linear_tick(v: f64, span: f64) -> String {
    let step = (span / 10.0).abs();
    if v == 0.0 || step == 0.0 || !step.is_finite() {
        return "0".to_string();
    }
    if v.abs() < 0.5 * step {
        return "0".to_string();
    }
    let step_exp = step.log10().floor() as i32;
    let mag = v.abs().max(span.abs());
    if !(1e-3..1e5).contains(&mag) {
        let v_exp = v.abs().log10().floor() as i32;
        let digits = (v_exp - step_exp).clamp(0, 4) as usize;
        return trim_exponent(&format!("{v:.digits$e}"));
    }
    let decimals = (-step_exp).clamp(0, 9) as usize;
    trim_fraction(format!("{v:.decimals$}"))
}

/// `0.50` -> `0.5`, `2.000` -> `2` (ticks sit on one-significant-digit steps).
fn trim_fraction(s: String) -> String {
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// A tick label for a log axis: `1e-3` style if `scientific`, plain (`0.01`, `200`) otherwise.
fn format_log_tick(v: f64, scientific: bool) -> String {
    if v <= 0.0 || !v.is_finite() {
        return String::new();
    }
    let exp = (v.log10() + 1e-9).floor() as i32;
    if !scientific {
        let decimals = (-exp).max(0) as usize;
        return trim_fraction(format!("{v:.decimals$}"));
    }
    trim_exponent(&format!("{v:.1e}"))
}

/// `1.0e-3` -> `1e-3`, `2.50e4` -> `2.5e4`.
fn trim_exponent(s: &str) -> String {
    match s.split_once('e') {
        Some((mantissa, exp)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exp}")
        }
        _ => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_ticks() {
        let r = padded_linear_range([2.0, 2.0].into_iter());
        assert!(r.start < 2.0 && r.end > 2.0);
        let r = padded_linear_range([0.0].into_iter());
        assert_eq!(r, -1.0..1.0);
        let r = decade_range([3e-5, 2e-2].into_iter());
        assert!((r.start - 1e-5).abs() < 1e-13 && (r.end - 0.1).abs() < 1e-9);
        assert_eq!(format_linear_tick(0.2, 1.0), "0.2");
        assert_eq!(format_linear_tick(1.5e-5, 5e-5), "1.5e-5");
        assert_eq!(format_linear_tick(2e-5, 1e-4), "2e-5");
        assert_eq!(format_log_tick(1e-6, true), "1e-6");
        assert_eq!(format_log_tick(1.0, true), "1e0");
        assert_eq!(format_log_tick(0.1, false), "0.1");
        assert_eq!(format_log_tick(0.01, false), "0.01");
    }

    #[test]
    fn nan_splits_and_long_series_decimate() {
        let s = Series::new("s", &[0.0, 1.0, 2.0, 3.0], &[1.0, f64::NAN, 2.0, 3.0]);
        assert_eq!(s.segments(false, false).len(), 2);
        let x: Vec<f64> = (0..100_000).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        let segs = Series::new("s", &x, &y).segments(false, false);
        assert!(segs[0].len() <= 2 * DECIMATION_BUCKETS + 2);
    }
}
