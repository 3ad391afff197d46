//! Line plots as PNG bytes, drawn with `plotters` into an in-memory RGB buffer.
//!
//! Used by `prism fresnel` (reflectance against incidence angle), `prism ior` (index against
//! wavelength) and `prism converge` (log–log error against time). [`Plot::to_png`] returns the
//! encoded bytes; the caller writes them (atomically, like the film does).
//!
//! Text uses DejaVu Sans, bundled as `assets/DejaVuSans.ttf` (Bitstream Vera licence,
//! `assets/DejaVuSans.LICENSE`) and registered with plotters' pure-Rust `ab_glyph` backend, so
//! no system font library (fontconfig, freetype) is needed to build or run.
//!
//! Data rules:
//! - A point with a NaN or infinite coordinate is skipped, and so is a point with a coordinate
//!   `<= 0` on a log axis; a skipped point breaks its series' line into pieces. A point left
//!   without a drawable neighbour is drawn as a marker so it is not lost.
//! - A series with no drawable point still gets a legend entry, marked "(no data)".
//! - With `range: None` an axis fits its drawable points plus a 5 % margin (a log axis then
//!   widens to whole decades, so it always has decade ticks). If no point is drawable, an auto
//!   range is an `Err`; with both ranges given, an empty plot is a valid image of bare axes.
//! - An explicit range must be finite with `lo < hi`, and `lo > 0` on a log axis. Points outside
//!   it are clipped at the frame; a curve reaching more than `CLIP_SPANS` spans beyond the
//!   frame is cut there first, so plotters' pixel arithmetic never overflows.

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::CoordTranslate;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::OnceLock;

/// The bundled font: DejaVu Sans 2.37, Bitstream Vera licence (`assets/DejaVuSans.LICENSE`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family the font is registered under: the one plotters' default text styles ask for.
const FONT_FAMILY: &str = "sans-serif";

/// Smallest accepted image side, pixels: below this the axis labels leave no room to plot.
pub const MIN_SIDE: u32 = 160;

/// Largest accepted image side, pixels (an 8192² RGB buffer is 200 MB).
pub const MAX_SIDE: u32 = 8192;

/// The image height at which text and line sizes are the nominal ones below; they scale with
/// the smaller image side.
const NOMINAL_SIDE: f64 = 600.0;

/// Smallest scale applied to the nominal sizes, so text on small images stays legible.
const MIN_SCALE: f64 = 0.75;
/// Nominal title font size, pixels.
const TITLE_PX: f64 = 24.0;
/// Nominal axis-label font size, pixels.
const LABEL_PX: f64 = 18.0;
/// Nominal tick-label and legend font size, pixels.
const TICK_PX: f64 = 15.0;
/// Nominal series line width, pixels.
const LINE_PX: f64 = 2.0;
/// Nominal marker radius, pixels.
const MARKER_PX: f64 = 3.5;
/// Nominal dash length and gap of a dashed series, pixels.
const DASH_PX: (f64, f64) = (9.0, 6.0);
/// Nominal outer margin of the figure, pixels.
const MARGIN_PX: f64 = 14.0;
/// Nominal width of the legend's line swatch, pixels.
const SWATCH_PX: f64 = 28.0;
/// Number of tick labels asked of plotters per axis.
const TICKS: usize = 8;
/// Relative widening of both ends of a log range. plotters finds the first decade tick as
/// `10^ceil(log10(lo))`, and `log10(0.001)` rounds to `-2.9999999999999996`: without this a
/// range starting on a decade loses its first tick (and, by the same rounding, its last).
const LOG_EDGE_NUDGE: f64 = 1e-9;
/// Tick magnitudes printed as plain decimals.
const PLAIN: std::ops::Range<f64> = 1e-3..1e5;
/// Auto-range margin, as a fraction of the data span on each side.
const AUTO_MARGIN: f64 = 0.05;
/// Legend spots tried, as fractions (left→right, top→bottom) of the free room in the plot
/// area, best-liked first; the one covering the fewest curve pixels wins.
const LEGEND_SPOTS: [(f64, f64); 8] =
    [(1.0, 0.0), (0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.5), (0.0, 0.5), (0.5, 0.0), (0.5, 1.0)];
/// Gap between the legend box and the plot frame, pixels.
const LEGEND_INSET: i32 = 5;

/// One curve: points joined in order, in one colour, named in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Data points `(x, y)`, drawn in this order.
    pub points: Vec<(f64, f64)>,
    /// Line and marker colour, sRGB 8-bit.
    pub color: [u8; 3],
    /// Draw the line dashed instead of solid.
    pub dashed: bool,
    /// Draw a filled circle at every point.
    pub markers: bool,
}

impl Series {
    /// A solid line without markers.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, color: [u8; 3]) -> Self {
        Series { name: name.into(), points, color, dashed: false, markers: false }
    }
}

/// One axis: its label, its range (auto when `None`) and whether it is logarithmic.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Axis label, drawn beside the tick labels.
    pub label: String,
    /// Fixed `(lo, hi)`, or `None` to fit the data.
    pub range: Option<(f64, f64)>,
    /// Logarithmic (base 10) scale.
    pub log: bool,
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis { label: label.into(), range: None, log: false }
    }

    /// A logarithmic axis with an automatic range.
    pub fn log(label: impl Into<String>) -> Self {
        Axis { label: label.into(), range: None, log: true }
    }

    /// The same axis with a fixed range.
    pub fn with_range(self, lo: f64, hi: f64) -> Self {
        Axis { range: Some((lo, hi)), ..self }
    }
}

/// A line plot: title, two axes, curves and the image size in pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Curves, drawn in order and listed in the legend in order.
    pub series: Vec<Series>,
    /// Image width, pixels, in `MIN_SIDE..=MAX_SIDE`.
    pub width: u32,
    /// Image height, pixels, in `MIN_SIDE..=MAX_SIDE`.
    pub height: u32,
}

/// A series cut into runs of consecutive drawable points.
struct Prepared<'a> {
    series: &'a Series,
    runs: Vec<Vec<(f64, f64)>>,
    /// Whether the series has a drawable point (its runs may still all be clipped off).
    drawable: bool,
}

impl Prepared<'_> {
    /// The runs clipped to `CLIP_SPANS` around the frame (`clip_run`).
    fn clipped(self, xr: (f64, f64), yr: (f64, f64), log: (bool, bool)) -> Self {
        let runs = self.runs.iter().flat_map(|r| clip_run(r, xr, yr, log)).collect();
        Prepared { runs, ..self }
    }
}

/// Pixel sizes of a series' line and marker, shared by the curves and the legend.
#[derive(Clone, Copy)]
struct Swatch {
    swatch: i32,
    line_w: u32,
    marker_r: i32,
    dash: u32,
    space: u32,
}

impl Plot {
    /// An 800 × 600 plot with no series yet.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Plot { title: title.into(), x, y, series: Vec::new(), width: 800, height: 600 }
    }

    /// Renders the plot and encodes it as PNG bytes (8-bit RGB, `width` × `height`).
    ///
    /// Errors: a size outside `MIN_SIDE..=MAX_SIDE`, a bad explicit range, an auto range with no
    /// drawable point to fit, or a failure inside plotters or the PNG encoder.
    pub fn to_png(&self) -> Result<Vec<u8>, String> {
        let img = self.to_rgb()?;
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).map_err(|e| format!("plot: PNG encoding failed: {e}"))?;
        Ok(out.into_inner())
    }

    /// Renders the plot into an RGB image; [`Plot::to_png`] without the encoding.
    pub fn to_rgb(&self) -> Result<image::RgbImage, String> {
        for (side, v) in [("width", self.width), ("height", self.height)] {
            if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
                return Err(format!("plot: {side} {v} px is outside {MIN_SIDE}..={MAX_SIDE}"));
            }
        }
        register_bundled_font()?;
        let prepared: Vec<Prepared> = self.series.iter().map(|s| prepare(s, self.x.log, self.y.log)).collect();
        let pts = || prepared.iter().flat_map(|p| p.runs.iter().flatten());
        let xr = axis_range(&self.x, "x", pts().map(|p| p.0))?;
        let yr = axis_range(&self.y, "y", pts().map(|p| p.1))?;
        let prepared: Vec<Prepared> =
            prepared.into_iter().map(|p| p.clipped(xr, yr, (self.x.log, self.y.log))).collect();

        let (w, h) = (self.width, self.height);
        let mut buf = vec![255u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(plotters_err)?;
            let nudge = |(lo, hi): (f64, f64), log: bool| {
                if log {
                    (lo * (1.0 - LOG_EDGE_NUDGE), hi * (1.0 + LOG_EDGE_NUDGE))
                } else {
                    (lo, hi)
                }
            };
            let ((x0, x1), (y0, y1)) = (nudge(xr, self.x.log), nudge(yr, self.y.log));
            match (self.x.log, self.y.log) {
                (false, false) => self.draw(&root, x0..x1, y0..y1, xr, yr, &prepared)?,
                (true, false) => self.draw(&root, (x0..x1).log_scale(), y0..y1, xr, yr, &prepared)?,
                (false, true) => self.draw(&root, x0..x1, (y0..y1).log_scale(), xr, yr, &prepared)?,
                (true, true) => self.draw(&root, (x0..x1).log_scale(), (y0..y1).log_scale(), xr, yr, &prepared)?,
            }
            root.present().map_err(plotters_err)?;
        }
        image::RgbImage::from_raw(w, h, buf).ok_or_else(|| "plot: image buffer size mismatch".to_string())
    }

    /// Draws title, mesh, curves and legend; generic over linear and log coordinates.
    fn draw<X, Y>(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, Shift>,
        xs: X,
        ys: Y,
        xr: (f64, f64),
        yr: (f64, f64),
        prepared: &[Prepared],
    ) -> Result<(), String>
    where
        X: AsRangedCoord<Value = f64> + Clone,
        Y: AsRangedCoord<Value = f64> + Clone,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let k = (f64::from(self.width.min(self.height)) / NOMINAL_SIDE).max(MIN_SCALE);
        let px = |v: f64| (v * k).round().max(1.0);
        let title_font = TextStyle::from((FONT_FAMILY, px(TITLE_PX)).into_font());
        let label_font = TextStyle::from((FONT_FAMILY, px(LABEL_PX)).into_font());
        let tick_font = TextStyle::from((FONT_FAMILY, px(TICK_PX)).into_font());
        let fx = tick_formatter(self.x.log, xr);
        let fy = tick_formatter(self.y.log, yr);

        // plotters does not size the label areas itself: measure the widest tick label.
        let text_w = |t: &str, f: &TextStyle| root.estimate_text_size(t, f).map(|d| d.0).map_err(plotters_err);
        let text_h = |f: &TextStyle| root.estimate_text_size("0Ag", f).map(|d| d.1).map_err(plotters_err);
        let y_coord: Y::CoordDescType = ys.clone().into();
        let mut y_tick_w = 0;
        for v in y_coord.key_points(TICKS) {
            y_tick_w = y_tick_w.max(text_w(&fy(&v), &tick_font)?);
        }
        let gap = px(8.0) as u32;
        let label_h = if self.y.label.is_empty() { 0 } else { text_h(&label_font)? + gap };
        let y_area = y_tick_w + label_h + 2 * gap;
        let x_label_h = if self.x.label.is_empty() { 0 } else { text_h(&label_font)? + gap };
        let x_area = text_h(&tick_font)? + x_label_h + 2 * gap;

        let mut builder = ChartBuilder::on(root);
        builder.margin(px(MARGIN_PX) as u32).x_label_area_size(x_area).y_label_area_size(y_area);
        if !self.title.is_empty() {
            builder.caption(&self.title, title_font);
        }
        let mut chart = builder.build_cartesian_2d(xs, ys).map_err(plotters_err)?;
        chart
            .configure_mesh()
            .x_labels(TICKS)
            .y_labels(TICKS)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(self.x.label.as_str())
            .y_desc(self.y.label.as_str())
            .label_style(tick_font.clone())
            .axis_desc_style(label_font)
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(240, 240, 240))
            .axis_style(BLACK)
            .draw()
            .map_err(plotters_err)?;

        let line_w = px(LINE_PX) as u32;
        let marker_r = px(MARKER_PX) as i32;
        let (dash, space) = (px(DASH_PX.0) as u32, px(DASH_PX.1) as u32);
        let swatch = px(SWATCH_PX) as i32;
        for p in prepared {
            let s = p.series;
            let color = RGBColor(s.color[0], s.color[1], s.color[2]);
            let line = color.stroke_width(line_w);
            let (dashed, markers) = (s.dashed, s.markers);
            for run in &p.runs {
                if dashed {
                    chart.draw_series(DashedLineSeries::new(run.iter().copied(), dash, space, line))
                } else {
                    chart.draw_series(LineSeries::new(run.iter().copied(), line))
                }
                .map_err(plotters_err)?;
                if markers || run.len() == 1 {
                    chart
                        .draw_series(run.iter().map(|&q| Circle::new(q, marker_r, color.filled())))
                        .map_err(plotters_err)?;
                }
            }
        }

        if !prepared.is_empty() {
            let style = Swatch { swatch, line_w, marker_r, dash, space };
            self.draw_legend(&chart.plotting_area().strip_coord_spec(), &chart, prepared, &tick_font, style)?;
        }
        Ok(())
    }

    /// Draws the legend box in the plot-area spot that hides the fewest curve pixels.
    fn draw_legend<CT: CoordTranslate<From = (f64, f64)>>(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        chart: &ChartContext<'_, BitMapBackend<'_>, CT>,
        prepared: &[Prepared],
        font: &TextStyle,
        sw: Swatch,
    ) -> Result<(), String> {
        let names: Vec<String> = prepared
            .iter()
            .map(|p| if p.drawable { p.series.name.clone() } else { format!("{} (no data)", p.series.name) })
            .collect();
        let mut text_w = 0;
        for n in &names {
            text_w = text_w.max(area.estimate_text_size(n, font).map_err(plotters_err)?.0 as i32);
        }
        let text_h = area.estimate_text_size("0Ag", font).map_err(plotters_err)?.1 as i32;
        let line_h = text_h * 3 / 2;
        let pad = line_h / 2;
        let size = (pad + sw.swatch + pad + text_w + pad, 2 * pad + line_h * names.len() as i32);

        let plot = chart.plotting_area();
        let base = plot.get_base_pixel();
        let curves: Vec<Vec<(i32, i32)>> = prepared
            .iter()
            .flat_map(|p| &p.runs)
            .map(|run| {
                run.iter()
                    .map(|q| {
                        let (bx, by) = plot.map_coordinate(q);
                        (bx - base.0, by - base.1)
                    })
                    .collect()
            })
            .collect();
        let (x0, y0) = best_legend_spot(size, area.dim_in_pixel(), &curves);

        let frame = [(x0, y0), (x0 + size.0, y0 + size.1)];
        area.draw(&Rectangle::new(frame, WHITE.mix(0.9).filled())).map_err(plotters_err)?;
        area.draw(&Rectangle::new(frame, BLACK.stroke_width(1))).map_err(plotters_err)?;
        let text_style = font.pos(Pos::new(HPos::Left, VPos::Center));
        for (i, (p, name)) in prepared.iter().zip(&names).enumerate() {
            let s = p.series;
            let color = RGBColor(s.color[0], s.color[1], s.color[2]);
            let line = color.stroke_width(sw.line_w);
            let y = y0 + pad + line_h * i as i32 + line_h / 2;
            let (a, b) = ((x0 + pad, y), (x0 + pad + sw.swatch, y));
            if s.dashed {
                area.draw(&DashedPathElement::new([a, b], sw.dash, sw.space, line)).map_err(plotters_err)?;
            } else {
                area.draw(&PathElement::new([a, b], line)).map_err(plotters_err)?;
            }
            if s.markers {
                area.draw(&Circle::new((x0 + pad + sw.swatch / 2, y), sw.marker_r, color.filled()))
                    .map_err(plotters_err)?;
            }
            area.draw(&Text::new(name.as_str(), (b.0 + pad, y), &text_style)).map_err(plotters_err)?;
        }
        Ok(())
    }
}

/// Registers the bundled font with plotters once per process.
pub(crate) fn register_bundled_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "plot: the bundled font assets/DejaVuSans.ttf is not a valid font".to_string())
    })
    .clone()
}

/// Formats a plotters error as a one-line message.
fn plotters_err<E: std::fmt::Display>(e: E) -> String {
    format!("plot: drawing failed: {e}")
}

/// How far beyond the frame, in spans of each axis (of log₁₀ on a log axis), a curve is
/// still handed to plotters: farther pieces are clipped off first, because plotters turns
/// coordinates into `i32` pixels and adds offsets to them, which overflows (a panic in a
/// debug build) for points like y = 1e300 on a unit axis. Eight spans keep every pixel
/// coordinate within about 17 × 8192.
const CLIP_SPANS: f64 = 8.0;

/// The pieces of `run` within `CLIP_SPANS` of the frame `xr` × `yr`: each segment clipped
/// to that window (Liang–Barsky, in the axes' drawn coordinates: log₁₀ on a log axis, where
/// a segment is straight on screen), so the part inside the frame is drawn as before. A
/// segment that leaves the window ends its piece; a point inside it is kept as it is.
fn clip_run(run: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64), log: (bool, bool)) -> Vec<Vec<(f64, f64)>> {
    let to = |v: f64, l: bool| if l { v.log10() } else { v };
    let from = |v: f64, l: bool| if l { 10f64.powf(v) } else { v };
    // On a log axis the window stays within f64's decades, so its edges map back to
    // positive finite values.
    let window = |(lo, hi): (f64, f64), l: bool| {
        let (a, b) = (to(lo, l), to(hi, l));
        let (a, b) = (a - CLIP_SPANS * (b - a), b + CLIP_SPANS * (b - a));
        if l {
            (a.max(-300.0), b.min(300.0))
        } else {
            (a, b)
        }
    };
    let (wx, wy) = (window(xr, log.0), window(yr, log.1));
    let inside = |(x, y): (f64, f64)| (wx.0..=wx.1).contains(&x) && (wy.0..=wy.1).contains(&y);
    let pts: Vec<(f64, f64)> = run.iter().map(|&(x, y)| (to(x, log.0), to(y, log.1))).collect();
    let back = |(x, y): (f64, f64)| (from(x, log.0), from(y, log.1));
    let mut out = Vec::new();
    if pts.len() == 1 {
        if inside(pts[0]) {
            out.push(run.to_vec());
        }
        return out;
    }
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (k, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        // Each edge as (p, q, the coordinate it fixes): the segment is inside it where
        // p·t ≤ q. The ends cut at an edge are put on it exactly (far points leave
        // a + t·d no digits to land there by itself).
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let (mut e0, mut e1) = (None, None);
        let edges = [
            (-dx, a.0 - wx.0, (0, wx.0)),
            (dx, wx.1 - a.0, (0, wx.1)),
            (-dy, a.1 - wy.0, (1, wy.0)),
            (dy, wy.1 - a.1, (1, wy.1)),
        ];
        for (p, q, edge) in edges {
            if p == 0.0 {
                if q < 0.0 {
                    t0 = 2.0; // parallel to this edge and outside it
                }
            } else if p < 0.0 {
                if q / p > t0 {
                    (t0, e0) = (q / p, Some(edge));
                }
            } else if q / p < t1 {
                (t1, e1) = (q / p, Some(edge));
            }
        }
        let at = |t: f64, edge: Option<(usize, f64)>| {
            let mut v = (a.0 + t * dx, a.1 + t * dy);
            match edge {
                Some((0, c)) => v.0 = c,
                Some((_, c)) => v.1 = c,
                None => {}
            }
            back(v)
        };
        if t0 > t1 || t0.is_nan() || t1.is_nan() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        // The run's own points where the segment does not cross the window's edge.
        let start = if t0 == 0.0 { run[k] } else { at(t0, e0) };
        let end = if t1 == 1.0 { run[k + 1] } else { at(t1, e1) };
        if t0 > 0.0 && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        if cur.is_empty() {
            cur.push(start);
        }
        cur.push(end);
        if t1 < 1.0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Cuts a series into runs of drawable points: finite, and positive on a log axis.
fn prepare(series: &Series, x_log: bool, y_log: bool) -> Prepared<'_> {
    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for &(x, y) in &series.points {
        if ok(x, x_log) && ok(y, y_log) {
            run.push((x, y));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    Prepared { series, drawable: !runs.is_empty(), runs }
}

/// The range of one axis: the explicit one, checked, or one fitted to the drawable values.
fn axis_range(axis: &Axis, name: &str, values: impl Iterator<Item = f64>) -> Result<(f64, f64), String> {
    if let Some((lo, hi)) = axis.range {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!("plot: {name} range ({lo}, {hi}) must be finite with lo < hi"));
        }
        if axis.log && lo <= 0.0 {
            return Err(format!("plot: {name} range ({lo}, {hi}) must be positive on a log axis"));
        }
        return Ok((lo, hi));
    }
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return Err(format!(
            "plot: no drawable point (finite, and positive on a log axis) to fit the {name} axis range; \
             give the axis a range"
        ));
    }
    if axis.log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = AUTO_MARGIN * (h - l);
        // Whole decades: plotters' log axis ticks only at powers of ten.
        let (l, h) = ((l - pad).floor(), (h + pad).ceil());
        let h = if h > l { h } else { l + 1.0 };
        Ok((10f64.powf(l), 10f64.powf(h)))
    } else {
        let span = hi - lo;
        // A flat series gets a unit-scale window around its value.
        let pad = if span > 0.0 { AUTO_MARGIN * span } else { 0.5 * lo.abs().max(1.0) };
        Ok((lo - pad, hi + pad))
    }
}

/// Tick-label text: decimals from the axis span on a linear axis, two significant digits on a
/// log axis; scientific notation for every tick of an axis that reaches outside `PLAIN`.
fn tick_formatter(log: bool, (lo, hi): (f64, f64)) -> impl Fn(&f64) -> String {
    let big = lo.abs().max(hi.abs());
    let step = (hi - lo) / TICKS as f64;
    let plain = if log { PLAIN.contains(&lo) && PLAIN.contains(&hi) } else { PLAIN.contains(&big) };
    move |&v: &f64| {
        if v == 0.0 {
            "0".to_string()
        } else if !plain {
            let digits = if log { 1 } else { ((big / step).log10().ceil().max(0.0) as usize).min(6) };
            sci(v, digits)
        } else {
            let decimals = if log { 1.0 - v.abs().log10().floor() } else { 1.0 - step.log10().floor() };
            trim(format!("{v:.*}", decimals.clamp(0.0, 12.0) as usize))
        }
    }
}

/// `v` in scientific notation with `digits` mantissa decimals, trailing zeros dropped: `2.5e-7`.
fn sci(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim(m.to_string())),
        None => s,
    }
}

/// Drops trailing zeros (and a bare trailing point) after a decimal point.
fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The top-left corner, relative to the plot area, of the legend spot whose box covers the
/// fewest curve samples (curves in pixels relative to the plot area); ties go to the earlier
/// entry of `LEGEND_SPOTS`.
fn best_legend_spot(size: (i32, i32), area: (u32, u32), curves: &[Vec<(i32, i32)>]) -> (i32, i32) {
    let (w, h) = size;
    let free = (area.0 as i32 - w - 2 * LEGEND_INSET, area.1 as i32 - h - 2 * LEGEND_INSET);
    let corner = |(fx, fy): (f64, f64)| {
        (LEGEND_INSET + (fx * f64::from(free.0.max(0))) as i32, LEGEND_INSET + (fy * f64::from(free.1.max(0))) as i32)
    };
    let covered = |(x0, y0): (i32, i32)| {
        let (x0, y0, x1, y1) = (f64::from(x0), f64::from(y0), f64::from(x0 + w), f64::from(y0 + h));
        let inside = |(x, y): (f64, f64)| x >= x0 && x <= x1 && y >= y0 && y <= y1;
        let mut n = 0usize;
        for c in curves {
            for (i, &a) in c.iter().enumerate() {
                let a = (f64::from(a.0), f64::from(a.1));
                let Some(&b) = c.get(i + 1) else {
                    n += usize::from(inside(a));
                    continue;
                };
                let b = (f64::from(b.0), f64::from(b.1));
                // Sample every ~2 px along the segment, capped for far-off clipped points.
                let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 2.0).clamp(1.0, 512.0) as usize;
                for k in 0..steps {
                    let t = k as f64 / steps as f64;
                    n += usize::from(inside((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))));
                }
            }
        }
        n
    };
    let mut best = (usize::MAX, corner(LEGEND_SPOTS[0]));
    for spot in LEGEND_SPOTS {
        let c = corner(spot);
        let n = covered(c);
        if n < best.0 {
            best = (n, c);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: [u8; 3] = [220, 20, 20];
    const BLUE: [u8; 3] = [20, 20, 220];
    const GREEN: [u8; 3] = [20, 160, 20];

    fn decode(png: &[u8]) -> image::RgbImage {
        assert_eq!(image::guess_format(png).unwrap(), image::ImageFormat::Png);
        image::load_from_memory(png).unwrap().to_rgb8()
    }

    fn count(img: &image::RgbImage, c: [u8; 3]) -> usize {
        img.pixels().filter(|p| p.0 == c).count()
    }

    fn linear(lo: f64, hi: f64) -> Vec<(f64, f64)> {
        (0..=50).map(|i| lo + (hi - lo) * f64::from(i) / 50.0).map(|x| (x, x * x)).collect()
    }

    #[test]
    fn renders_every_series_at_the_requested_size() {
        let mut p = Plot::new("three curves", Axis::linear("x"), Axis::linear("y"));
        p.width = 700;
        p.height = 500;
        p.series.push(Series::new("square", linear(0.0, 2.0), RED));
        p.series.push(Series {
            dashed: true,
            ..Series::new("line", (0..20).map(|i| (0.1 * f64::from(i), 1.0)).collect(), BLUE)
        });
        p.series.push(Series { markers: true, ..Series::new("dots", vec![(0.5, 3.0), (1.5, 2.0)], GREEN) });
        let img = decode(&p.to_png().unwrap());
        assert_eq!(img.dimensions(), (700, 500));
        for c in [RED, BLUE, GREEN] {
            assert!(count(&img, c) > 50, "colour {c:?}: {} px", count(&img, c));
        }
        let ink = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(ink > 700 * 500 / 50, "nearly blank: {ink} px");
        // The title is drawn with the bundled font: dark pixels in the top strip.
        let title_ink = (0..40)
            .flat_map(|y| (0..700).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 100)
            .count();
        assert!(title_ink > 30, "no title text: {title_ink} px");
    }

    #[test]
    fn log_axes_span_whole_decades_and_render() {
        let pts: Vec<(f64, f64)> = (0..12).map(|i| 0.01 * 2f64.powi(i)).map(|t| (t, 0.3 / t)).collect();
        let mut p = Plot::new("converge", Axis::log("time (s)"), Axis::log("error"));
        p.series.push(Series { markers: true, ..Series::new("a", pts.clone(), RED) });
        p.series.push(Series::new("b", pts.iter().map(|&(t, e)| (t, e * e)).collect(), BLUE));
        let img = decode(&p.to_png().unwrap());
        assert_eq!(img.dimensions(), (800, 600));
        assert!(count(&img, RED) > 50 && count(&img, BLUE) > 50);
        let (lo, hi) = axis_range(&p.x, "x", pts.iter().map(|q| q.0)).unwrap();
        assert_eq!((lo, hi), (1e-3, 100.0));
        let (lo, hi) = axis_range(&Axis::log("y"), "y", [3.0, 3.0].into_iter()).unwrap();
        assert_eq!((lo, hi), (1.0, 10.0));
    }

    #[test]
    fn non_positive_values_on_a_log_axis_are_skipped() {
        let pts = vec![(1.0, 1.0), (2.0, 0.5), (3.0, 0.0), (4.0, -1.0), (5.0, 0.2), (6.0, 0.1)];
        let series = Series::new("s", pts.clone(), RED);
        let prepared = prepare(&series, false, true);
        assert_eq!(prepared.runs, vec![vec![(1.0, 1.0), (2.0, 0.5)], vec![(5.0, 0.2), (6.0, 0.1)]]);
        let mut p = Plot::new("", Axis::linear("x"), Axis::log("y"));
        p.series.push(Series::new("s", pts, RED));
        assert!(count(&decode(&p.to_png().unwrap()), RED) > 20);

        // Nothing positive left: the auto range has nothing to fit.
        p.series[0].points = vec![(1.0, 0.0), (2.0, -3.0)];
        let e = p.to_png().unwrap_err();
        assert!(e.contains("no drawable point") && e.contains("positive"), "{e}");
        // A fixed range on a log axis must itself be positive.
        p.y.range = Some((0.0, 1.0));
        assert!(p.to_png().unwrap_err().contains("positive"));
        p.y.range = Some((0.01, 1.0));
        p.x.range = Some((0.0, 3.0));
        assert_eq!(decode(&p.to_png().unwrap()).dimensions(), (800, 600));
    }

    #[test]
    fn nan_series_and_empty_plots() {
        let nan = Series::new("nan", vec![(f64::NAN, 1.0), (2.0, f64::NAN), (f64::INFINITY, 0.0)], BLUE);
        assert!(prepare(&nan, false, false).runs.is_empty());

        // Beside a good series an all-NaN one is only a "(no data)" legend entry.
        let mut p = Plot::new("nan", Axis::linear("x"), Axis::linear("y"));
        p.series = vec![Series::new("ok", linear(0.0, 1.0), RED), nan.clone()];
        let img = decode(&p.to_png().unwrap());
        assert!(count(&img, RED) > 50);

        // Alone, it leaves no data for an auto range: a clear error, no panic.
        p.series = vec![nan];
        let e = p.to_png().unwrap_err();
        assert!(e.contains("no drawable point") && e.contains("x axis"), "{e}");
        p.series.clear();
        assert!(p.to_png().unwrap_err().contains("no drawable point"));

        // With both ranges given, an empty plot is a valid image of bare axes.
        p.x.range = Some((0.0, 1.0));
        p.y.range = Some((-1.0, 1.0));
        let img = decode(&p.to_png().unwrap());
        assert_eq!(img.dimensions(), (800, 600));
        assert!(img.pixels().any(|q| q.0 == [0, 0, 0]), "axes are drawn");
    }

    #[test]
    fn bad_sizes_and_ranges_are_errors() {
        let mut p = Plot::new("t", Axis::linear("x"), Axis::linear("y"));
        p.series.push(Series::new("s", linear(0.0, 1.0), RED));
        for (w, h) in [(0, 600), (MIN_SIDE - 1, 600), (800, MAX_SIDE + 1)] {
            p.width = w;
            p.height = h;
            assert!(p.to_png().unwrap_err().contains("outside"), "{w}x{h}");
        }
        p.width = MIN_SIDE;
        p.height = MIN_SIDE;
        assert_eq!(decode(&p.to_png().unwrap()).dimensions(), (MIN_SIDE, MIN_SIDE));
        for r in [(1.0, 1.0), (2.0, 1.0), (f64::NAN, 1.0), (0.0, f64::INFINITY)] {
            p.x.range = Some(r);
            assert!(p.to_png().unwrap_err().contains("lo < hi"), "{r:?}");
        }
    }

    #[test]
    fn extreme_points_are_clipped_without_panic() {
        let mut p = Plot::new("clip", Axis::linear("x").with_range(0.0, 1.0), Axis::linear("y").with_range(0.0, 1.0));
        let pts = vec![(0.0, 0.0), (0.5, 1e300), (1.0, -1e300), (f64::MAX, 0.5), (0.2, 0.2)];
        p.series.push(Series { markers: true, dashed: true, ..Series::new("wild", pts, RED) });
        assert_eq!(decode(&p.to_png().unwrap()).dimensions(), (800, 600));
        // A flat series still gets a window around its value.
        assert_eq!(axis_range(&Axis::linear("y"), "y", [2.0, 2.0].into_iter()).unwrap(), (1.0, 3.0));
    }

    #[test]
    fn curves_are_clipped_to_eight_spans_around_the_frame() {
        let unit = ((0.0, 1.0), (0.0, 1.0));
        let clip = |run: &[(f64, f64)], log| clip_run(run, unit.0, unit.1, log);
        // Inside: the points themselves.
        let inside = [(0.0, 0.0), (0.25, 0.75), (1.0, 1.0)];
        assert_eq!(clip(&inside, (false, false)), vec![inside.to_vec()]);
        // Out to y = 1e300: cut at the window's top, y = 1 + 8.
        assert_eq!(clip(&[(0.5, 0.5), (0.5, 1e300)], (false, false)), vec![vec![(0.5, 0.5), (0.5, 9.0)]]);
        // Out and back in: two pieces, each ending on the window's edge.
        assert_eq!(
            clip(&[(0.0, 0.0), (0.0, -1e300), (1.0, 0.0)], (false, false)),
            vec![vec![(0.0, 0.0), (0.0, -8.0)], vec![(1.0, -8.0), (1.0, 0.0)]]
        );
        // Wholly outside, and a lone point outside: nothing.
        assert!(clip(&[(20.0, 0.0), (30.0, 0.5)], (false, false)).is_empty());
        assert!(clip(&[(0.5, -9.5)], (false, false)).is_empty());
        // On a log axis the window is in decades: 1..10 reaches 10^-8..10^9.
        let log = clip_run(&[(0.5, 1.0), (0.5, 1e300)], (0.0, 1.0), (1.0, 10.0), (false, true));
        assert_eq!(log.len(), 1);
        assert_eq!(log[0][0], (0.5, 1.0));
        assert!((log[0][1].1 / 1e9 - 1.0).abs() < 1e-12, "{:?}", log[0][1]);
    }

    #[test]
    fn tick_labels_are_short() {
        let f = tick_formatter(false, (0.0, 90.0));
        assert_eq!((f(&0.0), f(&20.0), f(&90.0)), ("0".into(), "20".into(), "90".into()));
        let f = tick_formatter(false, (0.0, 1.0));
        assert_eq!((f(&0.2), f(&0.30000000000000004), f(&1.0)), ("0.2".into(), "0.3".into(), "1".into()));
        let f = tick_formatter(false, (1.51, 1.535));
        assert_eq!(f(&1.525), "1.525");
        let f = tick_formatter(false, (0.0, 2e-6));
        assert_eq!(f(&5e-7), "5e-7");
        let f = tick_formatter(true, (1e-3, 100.0));
        let ticks: Vec<String> = [1e-3, 2e-3, 0.01, 1.0, 20.0, 100.0].iter().map(&f).collect();
        assert_eq!(ticks, ["0.001", "0.002", "0.01", "1", "20", "100"]);
        // An axis reaching outside PLAIN writes every tick the same way.
        let f = tick_formatter(true, (1e-6, 100.0));
        let ticks: Vec<String> = [1e-6, 0.01, 1.0, 100.0, 2.5e5].iter().map(&f).collect();
        assert_eq!(ticks, ["1e-6", "1e-2", "1e0", "1e2", "2.5e5"]);
    }

    #[test]
    fn legend_avoids_the_curves() {
        let area = (600, 400);
        let size = (100, 60);
        // A curve through the upper right pushes the legend to the upper left.
        let curve = vec![vec![(450, 0), (600, 100)]];
        assert_eq!(best_legend_spot(size, area, &curve), (LEGEND_INSET, LEGEND_INSET));
        // With nothing to avoid the first choice, upper right, wins.
        assert_eq!(best_legend_spot(size, area, &[]), (600 - 100 - LEGEND_INSET, LEGEND_INSET));
    }
}
