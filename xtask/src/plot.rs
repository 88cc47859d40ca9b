//! Report charts written as both PNG (for quick viewing) and SVG (for papers).
//!
//! Each chart is drawn by one generic routine over [`DrawingBackend`] that runs
//! once per backend, so the PNG and the SVG cannot drift apart. Text uses the
//! bundled DejaVu Sans through plotters' `ab_glyph` feature, so rendering works
//! on machines without fontconfig or any system font.
//!
//! Plotters does not clip elements to the plotting area, so everything drawn in
//! data coordinates is clipped here first; otherwise a user-given `y_range`
//! would let lines spill over the axis labels.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The font is compiled in so that charts render identically everywhere.
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The one family registered with plotters; plotters' own defaults (tick
/// labels, captions) also ask for "sans-serif", so they find it too.
const FAMILY: &str = "sans-serif";

/// Distinguishable colours (Tableau 10 without its red and grey: red is kept
/// for reference values and moving obstacles, grey for static obstacles).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Colours of horizontal reference lines, in order.
const REF_COLORS: [RGBColor; 3] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(110, 110, 110),
];
const REFERENCE_RED: RGBColor = RGBColor(214, 39, 40);
const MOVER_COLOR: RGBColor = RGBColor(200, 30, 60);
const STATIC_FILL: RGBColor = RGBColor(175, 175, 175);
const STATIC_EDGE: RGBColor = RGBColor(110, 110, 110);
const NO_DATA: RGBColor = RGBColor(200, 200, 200);
const GRID_LIGHT: RGBColor = RGBColor(240, 240, 240);
const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);

const TITLE_H: u32 = 50;
const TITLE_FONT: f64 = 26.0;
const PANEL_TITLE_FONT: f64 = 20.0;
const TICK_FONT: f64 = 17.0;
const AXIS_FONT: f64 = 20.0;
const LEGEND_FONT: f64 = 17.0;
const NOTE_FONT: f64 = 14.0;
/// Light grid lines per major tick interval; plotters' default of 10 is busy.
const LIGHT_LINES: usize = 1;
const MARGIN: u32 = 12;

/// Returns the colour of the `i`-th series, cycling so any count works.
fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

// ---------------------------------------------------------------------------
// Public data types
// ---------------------------------------------------------------------------

/// One named curve of a [`LineChart`].
#[derive(Debug, Clone, Default)]
pub struct Series {
    pub name: String,
    /// Non-finite points are skipped and break the line, so gaps stay visible.
    pub points: Vec<(f64, f64)>,
    /// optional shaded band: (x, lo, hi)
    pub band: Vec<(f64, f64, f64)>,
}

/// An x–y line chart with optional shaded bands and reference lines.
#[derive(Debug, Clone, Default)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed y range; `None` fits the data, bands and reference lines.
    pub y_range: Option<(f64, f64)>,
    /// horizontal reference lines, e.g. the paper's value: (label, y)
    pub hlines: Vec<(String, f64)>,
}

/// A static obstacle of a [`MapChart`], in metres.
#[derive(Debug, Clone)]
pub enum MapShape {
    Polygon(Vec<(f64, f64)>),
    Circle { center: (f64, f64), radius: f64 },
}

/// A disc-shaped obstacle that moves back and forth along a segment.
#[derive(Debug, Clone, Default)]
pub struct MoverDraw {
    /// segment the disc moves back and forth along
    pub segment: ((f64, f64), (f64, f64)),
    pub radius: f64,
    /// positions to draw as (semi-transparent) discs, with an optional label such as "t=12s"
    pub snapshots: Vec<((f64, f64), Option<String>)>,
}

/// A driven trajectory on a [`MapChart`].
#[derive(Debug, Clone, Default)]
pub struct PathDraw {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// optional labels at points along the path, e.g. time stamps
    pub marks: Vec<((f64, f64), String)>,
}

/// A top-down map of a scenario in metres.
#[derive(Debug, Clone, Default)]
pub struct MapChart {
    pub title: String,
    /// (min, max) corners of the area shown; may be widened to keep 1 m = 1 m.
    pub bounds: ((f64, f64), (f64, f64)),
    pub statics: Vec<MapShape>,
    pub movers: Vec<MoverDraw>,
    pub paths: Vec<PathDraw>,
    pub start: (f64, f64),
    /// Drawn as markers numbered 1, 2, 3... in this order.
    pub targets: Vec<(f64, f64)>,
}

/// A grid of values, e.g. success rate over two swept parameters.
#[derive(Debug, Clone)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Cell centres along x. Cells get equal widths, so the grid is meant to be
    /// evenly spaced; each tick shows the given value.
    pub x_values: Vec<f64>,
    pub y_values: Vec<f64>,
    /// values[iy][ix]; NaN = no data (draw a neutral grey)
    pub values: Vec<Vec<f64>>,
    /// Values map onto the colour scale over this range and are clamped to it,
    /// so several heatmaps can share one scale.
    pub value_range: (f64, f64),
    /// format for the number written in each cell, e.g. percent
    pub cell_text: fn(f64) -> String,
    pub colorbar_label: String,
}

/// One bar of a [`BarChart`].
#[derive(Debug, Clone, Default)]
pub struct Bar {
    pub label: String,
    pub value: f64,
    /// optional 95% interval drawn as an error bar
    pub ci: Option<(f64, f64)>,
    /// The paper's value, drawn as a marker and short line across the bar (legend: "paper").
    pub reference: Option<f64>,
}

/// Bars from zero, one colour each, labelled on the x axis.
#[derive(Debug, Clone, Default)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub bars: Vec<Bar>,
    /// Fixed y range; `None` fits zero, the values, intervals and references.
    pub y_range: Option<(f64, f64)>,
}

// ---------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------

/// Writes `<stem>.png` and `<stem>.svg` with one line chart.
pub fn line_chart(stem: &Path, chart: &LineChart) -> Result<()> {
    render(stem, chart)
}

/// Writes several line charts stacked in one image under one title (e.g. commanded
/// against actual v_x, v_y and ω).
///
/// The panels share one x range (the union of their data) so that time lines
/// up vertically; each keeps its own title, y axis and legend.
pub fn stacked_line_charts(stem: &Path, title: &str, panels: &[LineChart]) -> Result<()> {
    render(stem, &Stacked { title, panels })
}

/// Writes a map at equal aspect (1 m is as long in x as in y): static obstacles grey,
/// mover segments dashed with semi-transparent snapshot discs, one colour per path,
/// the start and the numbered targets marked.
///
/// Bounds more elongated than 4:1 are widened in the short direction, so the
/// image never becomes a sliver; the plotted range is then widened to the
/// plotting area's exact pixel ratio, so the aspect stays exact.
pub fn map_chart(stem: &Path, chart: &MapChart) -> Result<()> {
    render(stem, chart)
}

/// Writes a heatmap of an evenly spaced grid, cells centred on the axis values, each
/// cell's value written in it, with a colour bar.
///
/// The scale is viridis (perceptually uniform and readable in greyscale);
/// cells without data are neutral grey and marked "n/a".
pub fn heatmap(stem: &Path, chart: &Heatmap) -> Result<()> {
    render(stem, chart)
}

/// Writes `<stem>.png` and `<stem>.svg` with one bar chart; each bar also
/// shows its value above it, and references and intervals get a legend.
pub fn bar_chart(stem: &Path, chart: &BarChart) -> Result<()> {
    render(stem, chart)
}

// ---------------------------------------------------------------------------
// Rendering to both backends
// ---------------------------------------------------------------------------

/// A chart that can lay itself out on any backend.
trait Figure {
    /// Image size in pixels; called after the font is registered, since some
    /// layouts depend on text widths.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Plotters' error types borrow the backend's error, which is not always
/// `Send + Sync`, so they are flattened into text.
fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        // Only Normal is registered: plotters falls back to it for other styles.
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("the bundled DejaVuSans.ttf could not be loaded")
    }
}

/// Appends the extension instead of replacing one, so a stem such as
/// `tau0.05` keeps its dot.
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn render(stem: &Path, fig: &impl Figure) -> Result<()> {
    ensure_font()?;
    if let Some(parent) = stem.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let size = fig.size();
    let png = with_suffix(stem, "png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        fig.draw(&root)
            .with_context(|| format!("drawing {}", png.display()))?;
        root.present()
            .map_err(pe)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    let svg = with_suffix(stem, "svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        fig.draw(&root)
            .with_context(|| format!("drawing {}", svg.display()))?;
        root.present()
            .map_err(pe)
            .with_context(|| format!("writing {}", svg.display()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Text helpers
// ---------------------------------------------------------------------------

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from(FontDesc::new(
        FontFamily::SansSerif,
        size,
        FontStyle::Normal,
    ))
    .color(&BLACK)
}

fn text_width(text: &str, size: f64) -> u32 {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Normal)
        .box_size(text)
        .map(|(w, _)| w)
        // Only reachable if the font vanished; a rough width keeps layout sane.
        .unwrap_or((text.chars().count() as f64 * size * 0.6) as u32)
}

/// Shortens `text` with an ellipsis so it fits `max_w` pixels rather than
/// running off the image.
fn fit_text(text: &str, size: f64, max_w: u32) -> String {
    if text_width(text, size) <= max_w {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let candidate: String = chars.iter().collect::<String>() + "…";
        if text_width(&candidate, size) <= max_w {
            return candidate;
        }
    }
    String::new()
}

/// Short, trailing-zero-free number for tick labels (avoids `0.15000000000000002`).
fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Tick label on an axis spanning `range`: plotters' tick values carry
/// rounding noise, which would print a zero tick as `5.55e-17`.
fn fmt_tick(v: f64, range: (f64, f64)) -> String {
    let span = (range.1 - range.0).abs();
    if v.abs() <= span * 1e-9 {
        "0".into()
    } else {
        fmt_num(v)
    }
}

/// Three significant digits, for values printed above bars.
fn fmt_sig3(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Draws the image title centred in a strip and returns the area below it.
fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    let (w, _) = area.dim_in_pixel();
    let (top, rest) = area.split_vertically(TITLE_H);
    let text = fit_text(title, TITLE_FONT, w.saturating_sub(20));
    if !text.is_empty() {
        top.draw(&Text::new(
            text,
            ((w / 2) as i32, (TITLE_H / 2) as i32),
            font(TITLE_FONT).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(pe)?;
    }
    Ok(rest)
}

// ---------------------------------------------------------------------------
// Ranges and clipping
// ---------------------------------------------------------------------------

fn finite2(p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// Min and max of the finite values, if any.
fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Turns an extent into a drawable range: pads by `frac` of the span, and
/// widens a zero-width range, because plotters maps a degenerate range onto
/// a single pixel.
fn padded(ext: Option<(f64, f64)>, frac: f64) -> (f64, f64) {
    let Some((lo, hi)) = ext else {
        return (0.0, 1.0);
    };
    let span = hi - lo;
    if !span.is_finite() {
        return (-1.0, 1.0);
    }
    if span <= 0.0 {
        let p = if lo.abs() > 1e-12 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        return (lo - p, hi + p);
    }
    (lo - span * frac, hi + span * frac)
}

/// Validates a caller-given range: non-finite ones are ignored, reversed or
/// degenerate ones repaired.
fn user_range(r: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (a, b) = r?;
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    Some(padded(Some((a.min(b), a.max(b))), 0.0))
}

#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Rect {
    fn new(x: (f64, f64), y: (f64, f64)) -> Self {
        Rect {
            x0: x.0,
            x1: x.1,
            y0: y.0,
            y1: y.1,
        }
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang–Barsky clipping of one segment.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    // t0 == 0 keeps the exact start point so consecutive segments still join.
    Some((
        if t0 == 0.0 { a } else { at(t0) },
        if t1 == 1.0 { b } else { at(t1) },
    ))
}

/// Splits a polyline into the visible runs inside `r`; non-finite points end
/// a run so missing data shows as a gap rather than a false straight line.
fn clip_polyline(points: &[(f64, f64)], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let flush = |cur: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            runs.push(std::mem::take(cur));
        }
    };
    for &p in points {
        if !finite2(p) {
            flush(&mut cur, &mut runs);
            prev = None;
            continue;
        }
        match prev {
            None => {
                if r.contains(p) {
                    cur.push(p);
                }
            }
            Some(q) => match clip_segment(q, p, r) {
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        flush(&mut cur, &mut runs);
                        cur.push(a);
                    }
                    cur.push(b);
                }
                None => flush(&mut cur, &mut runs),
            },
        }
        prev = Some(p);
    }
    flush(&mut cur, &mut runs);
    runs
}

/// Sutherland–Hodgman clipping of a polygon to `r`.
fn clip_polygon(poly: &[(f64, f64)], r: &Rect) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = poly.iter().copied().filter(|&p| finite2(p)).collect();
    for edge in 0..4 {
        let input = std::mem::take(&mut out);
        let Some(&last) = input.last() else {
            break;
        };
        let inside = |p: (f64, f64)| match edge {
            0 => p.0 >= r.x0,
            1 => p.0 <= r.x1,
            2 => p.1 >= r.y0,
            _ => p.1 <= r.y1,
        };
        // Only called for one point inside and one outside, so no division by zero.
        let cross = |a: (f64, f64), b: (f64, f64)| match edge {
            0 | 1 => {
                let x = if edge == 0 { r.x0 } else { r.x1 };
                (x, a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1))
            }
            _ => {
                let y = if edge == 2 { r.y0 } else { r.y1 };
                (a.0 + (y - a.1) / (b.1 - a.1) * (b.0 - a.0), y)
            }
        };
        let mut s = last;
        for &e in &input {
            if inside(e) {
                if !inside(s) {
                    out.push(cross(s, e));
                }
                out.push(e);
            } else if inside(s) {
                out.push(cross(s, e));
            }
            s = e;
        }
    }
    out
}

/// Approximates a circle in data coordinates, so its size is in metres and it
/// can be clipped like any polygon.
fn circle_polygon(c: (f64, f64), radius: f64) -> Vec<(f64, f64)> {
    if !(finite2(c) && radius.is_finite() && radius > 0.0) {
        return Vec::new();
    }
    (0..72)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            (c.0 + radius * a.cos(), c.1 + radius * a.sin())
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Legends and markers (drawn in pixel coordinates)
// ---------------------------------------------------------------------------

#[derive(Debug, Clone, Copy)]
enum Swatch {
    Line {
        color: RGBColor,
        dashed: bool,
        band: bool,
    },
    Patch {
        fill: RGBAColor,
        stroke: RGBColor,
        round: bool,
    },
    Marker(Marker),
    ErrorBar,
}

#[derive(Debug, Clone, Copy)]
enum Marker {
    Start,
    Target(usize),
    Diamond(RGBColor),
}

struct LegendEntry {
    label: String,
    swatch: Swatch,
}

const SWATCH_W: i32 = 34;
const LEGEND_ROW_H: i32 = 26;
const LEGEND_MAX_W: u32 = 300;

/// Width of the strip that holds the legend beside the plot; the legend
/// lives outside the plotting area so it can never hide data.
fn legend_width(entries: &[LegendEntry]) -> u32 {
    let Some(text) = entries
        .iter()
        .map(|e| text_width(&e.label, LEGEND_FONT))
        .max()
    else {
        return 0;
    };
    (8 + 10 + SWATCH_W as u32 + 8 + text + 12 + 8).min(LEGEND_MAX_W)
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    top: i32,
) -> Result<()> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let (x0, x1) = (8, w as i32 - 8);
    let y1 = top + 8 + LEGEND_ROW_H * entries.len() as i32;
    area.draw(&Rectangle::new([(x0, top), (x1, y1)], WHITE.filled()))
        .map_err(pe)?;
    area.draw(&Rectangle::new(
        [(x0, top), (x1, y1)],
        GRID_BOLD.stroke_width(1),
    ))
    .map_err(pe)?;
    let sx = x0 + 10;
    let tx = sx + SWATCH_W + 8;
    let max_text = (x1 - 6 - tx).max(0) as u32;
    for (i, e) in entries.iter().enumerate() {
        let cy = top + 4 + LEGEND_ROW_H * i as i32 + LEGEND_ROW_H / 2;
        draw_swatch(area, e.swatch, sx, cy)?;
        area.draw(&Text::new(
            fit_text(&e.label, LEGEND_FONT, max_text),
            (tx, cy),
            font(LEGEND_FONT).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

fn draw_swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    swatch: Swatch,
    sx: i32,
    cy: i32,
) -> Result<()> {
    let cx = sx + SWATCH_W / 2;
    match swatch {
        Swatch::Line {
            color,
            dashed,
            band,
        } => {
            if band {
                area.draw(&Rectangle::new(
                    [(sx, cy - 8), (sx + SWATCH_W, cy + 8)],
                    color.mix(0.2).filled(),
                ))
                .map_err(pe)?;
            }
            if dashed {
                for k in 0..3 {
                    let a = sx + k * 13;
                    area.draw(&PathElement::new(
                        vec![(a, cy), ((a + 8).min(sx + SWATCH_W), cy)],
                        color.stroke_width(2),
                    ))
                    .map_err(pe)?;
                }
            } else {
                area.draw(&PathElement::new(
                    vec![(sx, cy), (sx + SWATCH_W, cy)],
                    color.stroke_width(2),
                ))
                .map_err(pe)?;
            }
        }
        Swatch::Patch {
            fill,
            stroke,
            round,
        } => {
            if round {
                area.draw(&Circle::new((cx, cy), 9, fill.filled()))
                    .map_err(pe)?;
                area.draw(&Circle::new((cx, cy), 9, stroke.stroke_width(1)))
                    .map_err(pe)?;
            } else {
                let r = [(cx - 10, cy - 8), (cx + 10, cy + 8)];
                area.draw(&Rectangle::new(r, fill.filled())).map_err(pe)?;
                area.draw(&Rectangle::new(r, stroke.stroke_width(1)))
                    .map_err(pe)?;
            }
        }
        Swatch::Marker(m) => {
            if let Marker::Diamond(color) = m {
                area.draw(&PathElement::new(
                    vec![(sx, cy), (sx + SWATCH_W, cy)],
                    color.stroke_width(3),
                ))
                .map_err(pe)?;
            }
            draw_marker(area, (cx, cy), m)?;
        }
        Swatch::ErrorBar => {
            let style = BLACK.stroke_width(2);
            for seg in [
                vec![(cx, cy - 9), (cx, cy + 9)],
                vec![(cx - 6, cy - 9), (cx + 6, cy - 9)],
                vec![(cx - 6, cy + 9), (cx + 6, cy + 9)],
            ] {
                area.draw(&PathElement::new(seg, style)).map_err(pe)?;
            }
        }
    }
    Ok(())
}

/// Writes a small label with its lower left corner at `at` on a translucent
/// white box, so it stays legible over paths, grid lines and obstacles.
fn draw_note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    (x, y): (i32, i32),
    color: RGBColor,
) -> Result<()> {
    let w = text_width(text, NOTE_FONT) as i32;
    let h = (NOTE_FONT / 1.24).ceil() as i32;
    area.draw(&Rectangle::new(
        [(x - 2, y - h - 3), (x + w + 2, y + 2)],
        WHITE.mix(0.8).filled(),
    ))
    .map_err(pe)?;
    area.draw(&Text::new(
        text.to_string(),
        (x, y),
        font(NOTE_FONT)
            .color(&color)
            .pos(Pos::new(HPos::Left, VPos::Bottom)),
    ))
    .map_err(pe)?;
    Ok(())
}

/// Markers keep a fixed pixel size whatever the zoom, so they are drawn on a
/// pixel-addressed area at positions from [`ChartContext::backend_coord`].
fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    m: Marker,
) -> Result<()> {
    match m {
        Marker::Start => {
            let tri = vec![(x, y - 11), (x - 10, y + 7), (x + 10, y + 7)];
            area.draw(&Polygon::new(tri.clone(), BLACK.filled()))
                .map_err(pe)?;
            let mut outline = tri;
            outline.push((x, y - 11));
            area.draw(&PathElement::new(outline, WHITE.stroke_width(1)))
                .map_err(pe)?;
        }
        Marker::Target(n) => {
            area.draw(&Circle::new((x, y), 11, WHITE.filled()))
                .map_err(pe)?;
            area.draw(&Circle::new((x, y), 11, BLACK.stroke_width(2)))
                .map_err(pe)?;
            // Plotters' bitmap text sits ~3 px above its anchor and SVG
            // text ~1 px; 2 px down centres the digit well enough in both.
            area.draw(&Text::new(
                n.to_string(),
                (x, y + 2),
                font(14.0).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(pe)?;
        }
        Marker::Diamond(color) => {
            let d = 6;
            area.draw(&Polygon::new(
                vec![(x, y - d), (x + d, y), (x, y + d), (x - d, y)],
                color.filled(),
            ))
            .map_err(pe)?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Line charts
// ---------------------------------------------------------------------------

const LINE_X_LABEL_AREA: u32 = 50;
const LINE_Y_LABEL_AREA: u32 = 80;

impl LineChart {
    fn x_extent(&self) -> Option<(f64, f64)> {
        extent(
            self.series
                .iter()
                .flat_map(|s| {
                    let pts = s.points.iter().filter(|p| finite2(**p)).map(|p| p.0);
                    let band = s.band.iter().map(|b| b.0);
                    pts.chain(band)
                })
                .collect::<Vec<_>>(),
        )
    }

    /// Fits data, bands and reference lines, so the paper's value is always
    /// visible next to ours.
    fn y_range(&self) -> (f64, f64) {
        if let Some(r) = user_range(self.y_range) {
            return r;
        }
        let mut ys = Vec::new();
        for s in &self.series {
            ys.extend(s.points.iter().filter(|p| finite2(**p)).map(|p| p.1));
            ys.extend(
                s.band
                    .iter()
                    .filter(|b| b.0.is_finite())
                    .flat_map(|b| [b.1, b.2]),
            );
        }
        ys.extend(self.hlines.iter().map(|h| h.1));
        padded(extent(ys), 0.05)
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        let mut entries: Vec<LegendEntry> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| LegendEntry {
                label: s.name.clone(),
                swatch: Swatch::Line {
                    color: palette(i),
                    dashed: false,
                    band: !s.band.is_empty(),
                },
            })
            .collect();
        let (y0, y1) = self.y_range();
        for (j, (label, y)) in self.hlines.iter().enumerate() {
            let off = !(y.is_finite() && *y >= y0 && *y <= y1);
            entries.push(LegendEntry {
                label: if off {
                    format!("{label} (off scale)")
                } else {
                    label.clone()
                },
                swatch: Swatch::Line {
                    color: REF_COLORS[j % REF_COLORS.len()],
                    dashed: true,
                    band: false,
                },
            });
        }
        entries
    }
}

/// Draws one line chart (axes, bands, reference lines, curves) with its
/// legend in a strip of `legend_w` pixels on the right.
fn draw_line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &LineChart,
    x_range: (f64, f64),
    legend_w: u32,
    with_caption: bool,
) -> Result<()> {
    let (w, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_w));
    let y_range = chart.y_range();
    let caption = with_caption && !chart.title.is_empty();

    let mut builder = ChartBuilder::on(&plot_area);
    builder
        .margin(MARGIN)
        .margin_right(MARGIN * 2)
        .x_label_area_size(LINE_X_LABEL_AREA)
        .y_label_area_size(LINE_Y_LABEL_AREA);
    if caption {
        builder.caption(&chart.title, font(PANEL_TITLE_FONT));
    }
    let mut ctx = builder
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(pe)?;
    let x_fmt = |v: &f64| fmt_tick(*v, x_range);
    let y_fmt = |v: &f64| fmt_tick(*v, y_range);
    let mut mesh = ctx.configure_mesh();
    mesh.label_style(font(TICK_FONT))
        .axis_desc_style(font(AXIS_FONT))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .max_light_lines(LIGHT_LINES)
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD);
    if !chart.x_label.is_empty() {
        mesh.x_desc(&chart.x_label);
    }
    if !chart.y_label.is_empty() {
        mesh.y_desc(&chart.y_label);
    }
    mesh.draw().map_err(pe)?;

    let rect = Rect::new(x_range, y_range);
    // Bands first so that every line stays on top of every band.
    for (i, s) in chart.series.iter().enumerate() {
        let band: Vec<_> = s
            .band
            .iter()
            .filter(|b| b.0.is_finite() && b.1.is_finite() && b.2.is_finite())
            .collect();
        if band.len() < 2 {
            continue;
        }
        let outline: Vec<(f64, f64)> = band
            .iter()
            .map(|b| (b.0, b.1.min(b.2)))
            .chain(band.iter().rev().map(|b| (b.0, b.1.max(b.2))))
            .collect();
        let clipped = clip_polygon(&outline, &rect);
        if clipped.len() >= 3 {
            ctx.draw_series(std::iter::once(Polygon::new(
                clipped,
                palette(i).mix(0.18).filled(),
            )))
            .map_err(pe)?;
        }
    }
    for (j, (_, y)) in chart.hlines.iter().enumerate() {
        if y.is_finite() && *y >= y_range.0 && *y <= y_range.1 {
            ctx.draw_series(DashedLineSeries::new(
                vec![(x_range.0, *y), (x_range.1, *y)],
                10,
                6,
                REF_COLORS[j % REF_COLORS.len()].stroke_width(2),
            ))
            .map_err(pe)?;
        }
    }
    for (i, s) in chart.series.iter().enumerate() {
        let color = palette(i);
        for run in clip_polyline(&s.points, &rect) {
            if run.iter().all(|p| *p == run[0]) {
                // A lone (or repeated) point has no segment to draw; show a dot.
                ctx.draw_series(std::iter::once(Circle::new(run[0], 3, color.filled())))
                    .map_err(pe)?;
            } else {
                ctx.draw_series(std::iter::once(PathElement::new(
                    run,
                    color.stroke_width(2),
                )))
                .map_err(pe)?;
            }
        }
    }

    // Align the legend's top with the top of the plotting area.
    let caption_h = if caption {
        (PANEL_TITLE_FONT / 1.24) as i32 + 10
    } else {
        0
    };
    draw_legend(
        &legend_area,
        &chart.legend_entries(),
        MARGIN as i32 + caption_h,
    )
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        (1000, 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = draw_title(root, &self.title)?;
        let x_range = padded(self.x_extent(), 0.0);
        let legend_w = legend_width(&self.legend_entries());
        draw_line_panel(&area, self, x_range, legend_w, false)
    }
}

struct Stacked<'a> {
    title: &'a str,
    panels: &'a [LineChart],
}

impl Figure for Stacked<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, TITLE_H + 300 * self.panels.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = draw_title(root, self.title)?;
        if self.panels.is_empty() {
            let (w, h) = area.dim_in_pixel();
            area.draw(&Text::new(
                "no data",
                ((w / 2) as i32, (h / 2) as i32),
                font(AXIS_FONT).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(pe)?;
            return Ok(());
        }
        let x_range = padded(
            extent(
                self.panels
                    .iter()
                    .filter_map(LineChart::x_extent)
                    .flat_map(|(a, b)| [a, b]),
            ),
            0.0,
        );
        // One legend width for all panels keeps their x axes aligned.
        let legend_w = self
            .panels
            .iter()
            .map(|p| legend_width(&p.legend_entries()))
            .max()
            .unwrap_or(0);
        for (panel, sub) in self
            .panels
            .iter()
            .zip(area.split_evenly((self.panels.len(), 1)))
        {
            draw_line_panel(&sub, panel, x_range, legend_w, true)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Map chart
// ---------------------------------------------------------------------------

const MAP_LONG_SIDE: f64 = 850.0;
const MAP_MAX_ELONGATION: f64 = 4.0;
const MAP_X_LABEL_AREA: u32 = 50;
const MAP_Y_LABEL_AREA: u32 = 65;

impl MapChart {
    /// Sanitised bounds, never thinner than 1:`MAP_MAX_ELONGATION`.
    fn view(&self) -> ((f64, f64), (f64, f64)) {
        let ((ax, ay), (bx, by)) = self.bounds;
        let ok = [ax, ay, bx, by].iter().all(|v| v.is_finite()) && ax != bx && ay != by;
        let (mut x, mut y) = if ok {
            ((ax.min(bx), ax.max(bx)), (ay.min(by), ay.max(by)))
        } else {
            // Unusable bounds: fall back to everything that will be drawn.
            let pts = self.all_points();
            let x = padded(extent(pts.iter().map(|p| p.0)), 0.05);
            let y = padded(extent(pts.iter().map(|p| p.1)), 0.05);
            (x, y)
        };
        let (dx, dy) = (x.1 - x.0, y.1 - y.0);
        if dx > dy * MAP_MAX_ELONGATION {
            y = widen(y, dx / MAP_MAX_ELONGATION);
        } else if dy > dx * MAP_MAX_ELONGATION {
            x = widen(x, dy / MAP_MAX_ELONGATION);
        }
        (x, y)
    }

    fn all_points(&self) -> Vec<(f64, f64)> {
        let mut pts = vec![self.start];
        pts.extend(self.targets.iter().copied());
        for s in &self.statics {
            match s {
                MapShape::Polygon(p) => pts.extend(p.iter().copied()),
                MapShape::Circle { center, radius } => pts.extend(circle_polygon(*center, *radius)),
            }
        }
        for m in &self.movers {
            pts.extend([m.segment.0, m.segment.1]);
        }
        for p in &self.paths {
            pts.extend(p.points.iter().copied());
        }
        pts.retain(|p| finite2(*p));
        pts
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        let mut entries: Vec<LegendEntry> = self
            .paths
            .iter()
            .enumerate()
            .map(|(i, p)| LegendEntry {
                label: p.name.clone(),
                swatch: Swatch::Line {
                    color: palette(i),
                    dashed: false,
                    band: false,
                },
            })
            .collect();
        if finite2(self.start) {
            entries.push(LegendEntry {
                label: "start".into(),
                swatch: Swatch::Marker(Marker::Start),
            });
        }
        if !self.targets.is_empty() {
            entries.push(LegendEntry {
                label: "targets (in order)".into(),
                swatch: Swatch::Marker(Marker::Target(1)),
            });
        }
        if !self.statics.is_empty() {
            entries.push(LegendEntry {
                label: "static obstacle".into(),
                swatch: Swatch::Patch {
                    fill: STATIC_FILL.to_rgba(),
                    stroke: STATIC_EDGE,
                    round: false,
                },
            });
        }
        if !self.movers.is_empty() {
            entries.push(LegendEntry {
                label: "moving obstacle".into(),
                swatch: Swatch::Patch {
                    fill: MOVER_COLOR.mix(0.25),
                    stroke: MOVER_COLOR,
                    round: true,
                },
            });
        }
        entries
    }
}

/// Widens `r` symmetrically to `span`.
fn widen(r: (f64, f64), span: f64) -> (f64, f64) {
    let c = (r.0 + r.1) / 2.0;
    (c - span / 2.0, c + span / 2.0)
}

/// Widens one axis so that data units per pixel match on both axes.
fn fit_aspect(x: (f64, f64), y: (f64, f64), pw: u32, ph: u32) -> ((f64, f64), (f64, f64)) {
    let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
    let (dx, dy) = (x.1 - x.0, y.1 - y.0);
    if dx / dy < pw / ph {
        (widen(x, dy * pw / ph), y)
    } else {
        (x, widen(y, dx * ph / pw))
    }
}

impl Figure for MapChart {
    fn size(&self) -> (u32, u32) {
        let ((x0, x1), (y0, y1)) = self.view();
        let aspect = (x1 - x0) / (y1 - y0);
        let (pw, ph) = if aspect >= 1.0 {
            (MAP_LONG_SIDE, MAP_LONG_SIDE / aspect)
        } else {
            (MAP_LONG_SIDE * aspect, MAP_LONG_SIDE)
        };
        let legend_w = legend_width(&self.legend_entries());
        let w = pw.round() as u32 + 2 * MARGIN + MAP_Y_LABEL_AREA + legend_w;
        let h = TITLE_H + ph.round() as u32 + 2 * MARGIN + MAP_X_LABEL_AREA;
        // The title must fit even on a tall, narrow map.
        (w.max(text_width(&self.title, TITLE_FONT) + 40), h)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = draw_title(root, &self.title)?;
        let entries = self.legend_entries();
        let legend_w = legend_width(&entries);
        let (w, _) = area.dim_in_pixel();
        let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_w));
        let layout = |b: &mut ChartBuilder<'_, '_, DB>| {
            b.margin(MARGIN)
                .x_label_area_size(MAP_X_LABEL_AREA)
                .y_label_area_size(MAP_Y_LABEL_AREA);
        };
        // Measure the real plotting area first: the image size only
        // approximates it (rounding, a title wider than the map), and the
        // ranges must match it exactly for 1 m in x to equal 1 m in y.
        let (pw, ph) = {
            let mut b = ChartBuilder::on(&plot_area);
            layout(&mut b);
            let probe = b.build_cartesian_2d(0.0..1.0, 0.0..1.0).map_err(pe)?;
            probe.plotting_area().dim_in_pixel()
        };
        let (view_x, view_y) = self.view();
        let (xr, yr) = fit_aspect(view_x, view_y, pw, ph);
        let mut b = ChartBuilder::on(&plot_area);
        layout(&mut b);
        let mut ctx = b.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1).map_err(pe)?;
        let x_fmt = |v: &f64| fmt_tick(*v, xr);
        let y_fmt = |v: &f64| fmt_tick(*v, yr);
        ctx.configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .label_style(font(TICK_FONT))
            .axis_desc_style(font(AXIS_FONT))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .max_light_lines(LIGHT_LINES)
            .light_line_style(GRID_LIGHT)
            .bold_line_style(GRID_BOLD)
            .draw()
            .map_err(pe)?;
        let rect = Rect::new(xr, yr);

        for shape in &self.statics {
            let poly = match shape {
                MapShape::Polygon(p) => p.clone(),
                MapShape::Circle { center, radius } => circle_polygon(*center, *radius),
            };
            let clipped = clip_polygon(&poly, &rect);
            if clipped.len() < 3 {
                continue;
            }
            let mut outline = clipped.clone();
            outline.push(clipped[0]);
            ctx.draw_series(std::iter::once(Polygon::new(clipped, STATIC_FILL.filled())))
                .map_err(pe)?;
            ctx.draw_series(std::iter::once(PathElement::new(
                outline,
                STATIC_EDGE.stroke_width(1),
            )))
            .map_err(pe)?;
        }

        let mut mover_labels = Vec::new();
        for m in &self.movers {
            if let Some((a, b)) = clip_segment(m.segment.0, m.segment.1, &rect)
                .filter(|_| finite2(m.segment.0) && finite2(m.segment.1))
            {
                ctx.draw_series(DashedLineSeries::new(
                    vec![a, b],
                    8,
                    5,
                    MOVER_COLOR.mix(0.8).stroke_width(2),
                ))
                .map_err(pe)?;
            }
            for (c, label) in &m.snapshots {
                let clipped = clip_polygon(&circle_polygon(*c, m.radius), &rect);
                if clipped.len() >= 3 {
                    let mut outline = clipped.clone();
                    outline.push(clipped[0]);
                    ctx.draw_series(std::iter::once(Polygon::new(
                        clipped,
                        MOVER_COLOR.mix(0.22).filled(),
                    )))
                    .map_err(pe)?;
                    ctx.draw_series(std::iter::once(PathElement::new(
                        outline,
                        MOVER_COLOR.mix(0.7).stroke_width(1),
                    )))
                    .map_err(pe)?;
                }
                if let Some(label) = label {
                    // Upper right of the disc: off the disc's own segment
                    // whether that runs horizontally or vertically.
                    let r = m.radius.max(0.0) * std::f64::consts::FRAC_1_SQRT_2;
                    let corner = (c.0 + r, c.1 + r);
                    if finite2(corner) && rect.contains(*c) {
                        mover_labels.push((ctx.backend_coord(&corner), label.clone()));
                    }
                }
            }
        }

        let mut path_marks = Vec::new();
        for (i, p) in self.paths.iter().enumerate() {
            let color = palette(i);
            for run in clip_polyline(&p.points, &rect) {
                if run.len() > 1 {
                    ctx.draw_series(std::iter::once(PathElement::new(
                        run,
                        color.stroke_width(3),
                    )))
                    .map_err(pe)?;
                }
            }
            for (pt, label) in &p.marks {
                if finite2(*pt) && rect.contains(*pt) {
                    path_marks.push((ctx.backend_coord(pt), label.clone(), color));
                }
            }
        }

        // Pixel-sized decorations go last, on the root area, so they sit on
        // top of every shape and keep their size whatever the map scale.
        for ((x, y), label) in mover_labels {
            draw_note(root, &label, (x + 2, y - 2), MOVER_COLOR)?;
        }
        for ((x, y), label, color) in path_marks {
            root.draw(&Circle::new((x, y), 5, color.filled()))
                .map_err(pe)?;
            root.draw(&Circle::new((x, y), 5, WHITE.stroke_width(1)))
                .map_err(pe)?;
            draw_note(root, &label, (x + 7, y - 5), BLACK)?;
        }
        if finite2(self.start) && rect.contains(self.start) {
            draw_marker(root, ctx.backend_coord(&self.start), Marker::Start)?;
        }
        for (k, t) in self.targets.iter().enumerate() {
            if finite2(*t) && rect.contains(*t) {
                draw_marker(root, ctx.backend_coord(t), Marker::Target(k + 1))?;
            }
        }

        draw_legend(&legend_area, &entries, MARGIN as i32)
    }
}

// ---------------------------------------------------------------------------
// Categorical axis (heatmap cells, bars)
// ---------------------------------------------------------------------------

/// An axis over `n` slots centred on 0, 1, ..., n-1 (each one unit wide),
/// with exactly one tick per slot. Plotters' `with_key_points` would do, but
/// it loses the f64 tick formatter that custom labels are attached to.
#[derive(Debug, Clone, Copy)]
struct IndexAxis(usize);

impl IndexAxis {
    fn bounds(&self) -> (f64, f64) {
        (-0.5, self.0.max(1) as f64 - 0.5)
    }
}

impl Ranged for IndexAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let (lo, hi) = self.bounds();
        let t = (v - lo) / (hi - lo);
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Only "bold" points: light grid lines between categories mean nothing.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            (0..self.0).map(|i| i as f64).collect()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        let (lo, hi) = self.bounds();
        lo..hi
    }
}

// ---------------------------------------------------------------------------
// Heatmap
// ---------------------------------------------------------------------------

const COLORBAR_W: u32 = 150;
const HEAT_X_LABEL_AREA: u32 = 55;
const HEAT_Y_LABEL_AREA: u32 = 75;

/// Viridis sampled at nine evenly spaced stops; linear interpolation between
/// them is visually indistinguishable from the full table.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = t * (VIRIDIS.len() - 1) as f64;
    let i = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * f).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Black on light cells, white on dark ones (Rec. 709 luma).
fn contrast_text(c: RGBColor) -> RGBColor {
    let luma = 0.2126 * f64::from(c.0) + 0.7152 * f64::from(c.1) + 0.0722 * f64::from(c.2);
    if luma > 140.0 { BLACK } else { WHITE }
}

/// Tick label for the cell at (rounded) index `v`.
fn label_at(values: &[f64], v: f64) -> String {
    let i = v.round();
    if i >= 0.0 && (i as usize) < values.len() {
        fmt_num(values[i as usize])
    } else {
        String::new()
    }
}

impl Heatmap {
    fn value(&self, ix: usize, iy: usize) -> f64 {
        self.values
            .get(iy)
            .and_then(|row| row.get(ix))
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// The caller's range, or the data's if that one is unusable.
    fn scale(&self) -> (f64, f64) {
        user_range(Some(self.value_range))
            .unwrap_or_else(|| padded(extent(self.values.iter().flatten().copied()), 0.0))
    }
}

impl Figure for Heatmap {
    fn size(&self) -> (u32, u32) {
        (1000, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = draw_title(root, &self.title)?;
        let (w, _) = area.dim_in_pixel();
        let (main, bar_area) = area.split_horizontally(w.saturating_sub(COLORBAR_W));
        let (nx, ny) = (self.x_values.len(), self.y_values.len());
        // Index space: cell (ix, iy) spans ix±0.5, iy±0.5; ticks sit at the
        // cell centres and are labelled with the given axis values.
        let mut ctx = ChartBuilder::on(&main)
            .margin(MARGIN)
            .x_label_area_size(HEAT_X_LABEL_AREA)
            .y_label_area_size(HEAT_Y_LABEL_AREA)
            .build_cartesian_2d(IndexAxis(nx), IndexAxis(ny))
            .map_err(pe)?;
        let x_fmt = |v: &f64| label_at(&self.x_values, *v);
        let y_fmt = |v: &f64| label_at(&self.y_values, *v);
        let mut mesh = ctx.configure_mesh();
        mesh.disable_mesh()
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(font(TICK_FONT))
            .axis_desc_style(font(AXIS_FONT));
        if !self.x_label.is_empty() {
            mesh.x_desc(&self.x_label);
        }
        if !self.y_label.is_empty() {
            mesh.y_desc(&self.y_label);
        }
        mesh.draw().map_err(pe)?;

        let (vmin, vmax) = self.scale();
        let (pw, ph) = ctx.plotting_area().dim_in_pixel();
        let texts: Vec<Vec<Option<String>>> = (0..ny)
            .map(|iy| {
                (0..nx)
                    .map(|ix| {
                        let v = self.value(ix, iy);
                        v.is_finite().then(|| (self.cell_text)(v))
                    })
                    .collect()
            })
            .collect();
        let cell_w = f64::from(pw) / nx.max(1) as f64;
        let cell_h = f64::from(ph) / ny.max(1) as f64;
        let widest = texts
            .iter()
            .flatten()
            .map(|t| text_width(t.as_deref().unwrap_or("n/a"), 20.0))
            .max()
            .unwrap_or(1)
            .max(1);
        // Font size scaled so the widest label fills at most 80% of a cell.
        let text_size = (20.0 * cell_w * 0.8 / f64::from(widest))
            .min(cell_h * 0.4)
            .clamp(8.0, 22.0);

        for (iy, row) in texts.iter().enumerate() {
            for (ix, text) in row.iter().enumerate() {
                let v = self.value(ix, iy);
                let color = if v.is_finite() {
                    viridis((v - vmin) / (vmax - vmin))
                } else {
                    NO_DATA
                };
                let (x, y) = (ix as f64, iy as f64);
                let corners = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
                ctx.draw_series([
                    Rectangle::new(corners, color.filled()),
                    Rectangle::new(corners, WHITE.stroke_width(1)),
                ])
                .map_err(pe)?;
                let (label, text_color) = match text {
                    Some(t) => (t.clone(), contrast_text(color)),
                    None => ("n/a".to_string(), RGBColor(90, 90, 90)),
                };
                ctx.draw_series(std::iter::once(Text::new(
                    label,
                    (x, y),
                    font(text_size)
                        .color(&text_color)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                )))
                .map_err(pe)?;
            }
        }
        if nx == 0 || ny == 0 {
            let (x, y) = ((pw / 2) as i32, (ph / 2) as i32);
            ctx.plotting_area()
                .strip_coord_spec()
                .draw(&Text::new(
                    "no data",
                    (x, y),
                    font(AXIS_FONT).pos(Pos::new(HPos::Center, VPos::Center)),
                ))
                .map_err(pe)?;
        }

        // The colour bar's top and bottom margins match the heatmap's so that
        // both span the same pixel rows.
        let mut cbar = ChartBuilder::on(&bar_area)
            .margin_top(MARGIN)
            .margin_bottom(MARGIN + HEAT_X_LABEL_AREA)
            .margin_left(10)
            .margin_right(10)
            .set_label_area_size(LabelAreaPosition::Right, 80)
            .build_cartesian_2d(0.0..1.0, vmin..vmax)
            .map_err(pe)?;
        let tick_fmt = |v: &f64| fmt_tick(*v, (vmin, vmax));
        let mut mesh = cbar.configure_mesh();
        mesh.disable_mesh()
            .disable_x_axis()
            .y_label_formatter(&tick_fmt)
            .label_style(font(TICK_FONT))
            .axis_desc_style(font(AXIS_FONT));
        if !self.colorbar_label.is_empty() {
            mesh.y_desc(&self.colorbar_label);
        }
        mesh.draw().map_err(pe)?;
        const STEPS: usize = 128;
        let step = (vmax - vmin) / STEPS as f64;
        cbar.draw_series((0..STEPS).map(|k| {
            let lo = vmin + step * k as f64;
            Rectangle::new(
                [(0.0, lo), (1.0, lo + step)],
                viridis((k as f64 + 0.5) / STEPS as f64).filled(),
            )
        }))
        .map_err(pe)?;
        cbar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, vmin), (1.0, vmax)],
            BLACK.stroke_width(1),
        )))
        .map_err(pe)?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Bar chart
// ---------------------------------------------------------------------------

const BAR_HALF_W: f64 = 0.35;
const BAR_X_LABEL_AREA: u32 = 45;
const BAR_Y_LABEL_AREA: u32 = 80;

impl BarChart {
    /// Bars grow from zero, so zero is always included; the top gets room for
    /// the value labels.
    fn y_range(&self) -> (f64, f64) {
        if let Some(r) = user_range(self.y_range) {
            return r;
        }
        let mut ys = vec![0.0];
        for b in &self.bars {
            ys.push(b.value);
            if let Some((lo, hi)) = b.ci {
                ys.extend([lo, hi]);
            }
            ys.extend(b.reference);
        }
        let (lo, hi) = extent(ys).unwrap_or((0.0, 1.0));
        if hi - lo <= 0.0 {
            return padded(Some((lo, hi)), 0.0);
        }
        let span = hi - lo;
        let lo = if lo < 0.0 { lo - 0.08 * span } else { lo };
        let hi = if hi > 0.0 { hi + 0.12 * span } else { hi };
        (lo, hi)
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        let mut entries = Vec::new();
        if self.bars.iter().any(|b| b.ci.is_some()) {
            entries.push(LegendEntry {
                label: "95% interval".into(),
                swatch: Swatch::ErrorBar,
            });
        }
        if self.bars.iter().any(|b| b.reference.is_some()) {
            entries.push(LegendEntry {
                label: "paper".into(),
                swatch: Swatch::Marker(Marker::Diamond(REFERENCE_RED)),
            });
        }
        entries
    }
}

impl Figure for BarChart {
    fn size(&self) -> (u32, u32) {
        (1000, 650)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = draw_title(root, &self.title)?;
        let entries = self.legend_entries();
        let legend_w = legend_width(&entries);
        let (w, _) = area.dim_in_pixel();
        let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_w));
        let n = self.bars.len();
        let (y0, y1) = self.y_range();

        // Shrink the bar labels until the widest fits its slot, rather than
        // letting neighbours overlap.
        let plot_w = plot_area
            .dim_in_pixel()
            .0
            .saturating_sub(BAR_Y_LABEL_AREA + 3 * MARGIN);
        let slot = f64::from(plot_w) / n.max(1) as f64;
        let widest = self
            .bars
            .iter()
            .map(|b| text_width(&b.label, 16.0))
            .max()
            .unwrap_or(1)
            .max(1);
        let x_font = (16.0 * slot * 0.95 / f64::from(widest)).clamp(10.0, 16.0);

        let mut ctx = ChartBuilder::on(&plot_area)
            .margin(MARGIN)
            .margin_right(MARGIN * 2)
            .x_label_area_size(BAR_X_LABEL_AREA)
            .y_label_area_size(BAR_Y_LABEL_AREA)
            .build_cartesian_2d(IndexAxis(n), y0..y1)
            .map_err(pe)?;
        let labels: Vec<String> = self.bars.iter().map(|b| b.label.clone()).collect();
        let x_fmt = |v: &f64| {
            let i = v.round();
            if i >= 0.0 && (i as usize) < labels.len() {
                fit_text(&labels[i as usize], x_font, slot as u32)
            } else {
                String::new()
            }
        };
        let tick_fmt = |v: &f64| fmt_tick(*v, (y0, y1));
        let mut mesh = ctx.configure_mesh();
        mesh.disable_x_mesh()
            .x_label_formatter(&x_fmt)
            .x_label_style(font(x_font))
            .y_label_style(font(TICK_FONT))
            .y_label_formatter(&tick_fmt)
            .axis_desc_style(font(AXIS_FONT))
            .max_light_lines(LIGHT_LINES)
            .light_line_style(GRID_LIGHT)
            .bold_line_style(GRID_BOLD);
        if !self.y_label.is_empty() {
            mesh.y_desc(&self.y_label);
        }
        mesh.draw().map_err(pe)?;

        let clamp = |v: f64| v.clamp(y0, y1);
        let inside = |v: f64| v.is_finite() && v >= y0 && v <= y1;
        let mut diamonds = Vec::new();
        let mut value_labels = Vec::new();
        for (i, b) in self.bars.iter().enumerate() {
            let x = i as f64;
            if b.value.is_finite() {
                let (lo, hi) = (clamp(0.0_f64.min(b.value)), clamp(0.0_f64.max(b.value)));
                if hi > lo {
                    let corners = [(x - BAR_HALF_W, lo), (x + BAR_HALF_W, hi)];
                    ctx.draw_series([
                        Rectangle::new(corners, palette(i).filled()),
                        Rectangle::new(corners, BLACK.mix(0.5).stroke_width(1)),
                    ])
                    .map_err(pe)?;
                }
            }
            // The value label goes above everything drawn for this bar.
            let mut label_y = b
                .value
                .max(b.reference.filter(|r| r.is_finite()).unwrap_or(b.value));
            if let Some((lo, hi)) = b.ci.filter(|c| c.0.is_finite() && c.1.is_finite()) {
                let (lo, hi) = (lo.min(hi), lo.max(hi));
                label_y = label_y.max(hi);
                let (clo, chi) = (clamp(lo), clamp(hi));
                let style = BLACK.stroke_width(2);
                let mut segs = vec![vec![(x, clo), (x, chi)]];
                for end in [lo, hi] {
                    if inside(end) {
                        segs.push(vec![(x - 0.08, end), (x + 0.08, end)]);
                    }
                }
                ctx.draw_series(segs.into_iter().map(|s| PathElement::new(s, style)))
                    .map_err(pe)?;
            }
            if let Some(r) = b.reference.filter(|r| inside(*r)) {
                let right = x + BAR_HALF_W + 0.07;
                ctx.draw_series(std::iter::once(PathElement::new(
                    vec![(x - BAR_HALF_W - 0.07, r), (right, r)],
                    REFERENCE_RED.stroke_width(3),
                )))
                .map_err(pe)?;
                diamonds.push(ctx.backend_coord(&(right, r)));
            }
            if b.value.is_finite() {
                // Above the bar (or its interval) for positive values, below for negative.
                let (at, vpos, dy) = if b.value >= 0.0 {
                    (label_y.max(0.0), VPos::Bottom, -6)
                } else {
                    let below = b.ci.map_or(b.value, |c| c.0.min(c.1));
                    let below = below.min(b.reference.unwrap_or(below));
                    (b.value.min(below), VPos::Top, 6)
                };
                let at = clamp(at);
                let (px, py) = ctx.backend_coord(&(x, at));
                value_labels.push(((px, py + dy), fmt_sig3(b.value), vpos));
            }
        }
        for d in diamonds {
            draw_marker(root, d, Marker::Diamond(REFERENCE_RED))?;
        }
        for (pos, text, vpos) in value_labels {
            root.draw(&Text::new(
                text,
                pos,
                font(LEGEND_FONT).pos(Pos::new(HPos::Center, vpos)),
            ))
            .map_err(pe)?;
        }
        draw_legend(&legend_area, &entries, MARGIN as i32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_outputs(stem: &Path, title: &str) {
        let png = std::fs::read(with_suffix(stem, "png")).expect("png written");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
        let svg = std::fs::read_to_string(with_suffix(stem, "svg")).expect("svg written");
        assert!(svg.contains("<svg"), "not an SVG");
        assert!(svg.contains(title), "SVG lacks the title {title:?}");
    }

    fn example_line() -> LineChart {
        let t: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.05).collect();
        LineChart {
            title: "Success rate during training".into(),
            x_label: "environment steps [M]".into(),
            y_label: "success rate".into(),
            series: vec![
                Series {
                    name: "SAC (ours)".into(),
                    points: t
                        .iter()
                        .map(|&x| (x, 0.9 * (1.0 - (-x / 3.0).exp())))
                        .collect(),
                    band: t
                        .iter()
                        .map(|&x| {
                            let m = 0.9 * (1.0 - (-x / 3.0).exp());
                            (x, m - 0.05, m + 0.05)
                        })
                        .collect(),
                },
                Series {
                    name: "baseline".into(),
                    points: t
                        .iter()
                        .map(|&x| {
                            (
                                x,
                                if (4.0..4.5).contains(&x) {
                                    f64::NAN
                                } else {
                                    0.5 * (1.0 - (-x / 2.0).exp())
                                },
                            )
                        })
                        .collect(),
                    band: vec![],
                },
            ],
            y_range: Some((0.0, 1.0)),
            hlines: vec![("paper: 0.85".into(), 0.85)],
        }
    }

    fn example_map() -> MapChart {
        MapChart {
            title: "Scenario 3: dynamic corridor".into(),
            bounds: ((0.0, 0.0), (12.0, 6.0)),
            statics: vec![
                MapShape::Polygon(vec![(3.0, 0.0), (4.0, 0.0), (4.0, 3.5), (3.0, 3.5)]),
                MapShape::Circle {
                    center: (8.0, 4.5),
                    radius: 0.8,
                },
            ],
            movers: vec![MoverDraw {
                segment: ((6.0, 0.5), (6.0, 5.5)),
                radius: 0.4,
                snapshots: vec![
                    ((6.0, 1.5), Some("t=4s".into())),
                    ((6.0, 4.0), Some("t=9s".into())),
                ],
            }],
            paths: vec![
                PathDraw {
                    name: "agent".into(),
                    points: (0..=50)
                        .map(|i| {
                            let s = f64::from(i) / 50.0;
                            (1.0 + 10.0 * s, 1.0 + 4.0 * s * s.sqrt())
                        })
                        .collect(),
                    marks: vec![((3.5, 4.3), "t=5s".into())],
                },
                PathDraw {
                    name: "DWA baseline".into(),
                    points: vec![(1.0, 1.0), (2.5, 4.5), (10.0, 5.3), (11.0, 5.0)],
                    marks: vec![],
                },
            ],
            start: (1.0, 1.0),
            targets: vec![(11.0, 5.0), (10.0, 1.0)],
        }
    }

    fn pct(v: f64) -> String {
        format!("{:.0}%", v * 100.0)
    }

    fn example_heatmap() -> Heatmap {
        let xs: Vec<f64> = (1..=9).map(|i| f64::from(i) * 0.05).collect();
        let ys: Vec<f64> = (2..=9).map(|i| f64::from(i) * 0.1).collect();
        let values = ys
            .iter()
            .map(|&mu| {
                xs.iter()
                    .map(|&tau| {
                        if tau > 0.4 && mu > 0.8 {
                            f64::NAN
                        } else {
                            (mu * (1.0 - tau)).clamp(0.0, 1.0)
                        }
                    })
                    .collect()
            })
            .collect();
        Heatmap {
            title: "Success rate over friction and delay".into(),
            x_label: "tau [s]".into(),
            y_label: "mu".into(),
            x_values: xs,
            y_values: ys,
            values,
            value_range: (0.0, 1.0),
            cell_text: pct,
            colorbar_label: "success rate".into(),
        }
    }

    fn example_bars() -> BarChart {
        BarChart {
            title: "Final success rate".into(),
            y_label: "success rate".into(),
            bars: vec![
                Bar {
                    label: "SAC (ours)".into(),
                    value: 0.87,
                    ci: Some((0.82, 0.91)),
                    reference: Some(0.9),
                },
                Bar {
                    label: "PPO".into(),
                    value: 0.74,
                    ci: Some((0.69, 0.79)),
                    reference: Some(0.7),
                },
                Bar {
                    label: "DWA".into(),
                    value: 0.52,
                    ci: None,
                    reference: None,
                },
            ],
            y_range: None,
        }
    }

    #[test]
    fn line_chart_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("nested/dir/line");
        line_chart(&stem, &example_line()).unwrap();
        check_outputs(&stem, "Success rate during training");
    }

    #[test]
    fn stacked_charts_write_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("stacked");
        let mut a = example_line();
        a.title = "vx".into();
        let mut b = example_line();
        b.title = "omega".into();
        stacked_line_charts(&stem, "Commanded vs actual", &[a, b]).unwrap();
        check_outputs(&stem, "Commanded vs actual");
    }

    #[test]
    fn map_chart_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("map");
        map_chart(&stem, &example_map()).unwrap();
        check_outputs(&stem, "Scenario 3: dynamic corridor");
    }

    #[test]
    fn heatmap_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("heat");
        heatmap(&stem, &example_heatmap()).unwrap();
        check_outputs(&stem, "Success rate over friction and delay");
    }

    #[test]
    fn bar_chart_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("bars");
        bar_chart(&stem, &example_bars()).unwrap();
        check_outputs(&stem, "Final success rate");
    }

    #[test]
    fn suffix_keeps_dots_in_stem() {
        assert_eq!(
            with_suffix(Path::new("a/tau0.05"), "png"),
            PathBuf::from("a/tau0.05.png")
        );
    }

    #[test]
    fn degenerate_inputs_do_not_fail() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let nan = f64::NAN;

        line_chart(&d.join("empty"), &LineChart::default()).unwrap();
        let nan_series = LineChart {
            title: "nan".into(),
            series: vec![Series {
                name: "all nan".into(),
                points: vec![(nan, nan), (1.0, nan), (nan, 2.0)],
                band: vec![(nan, nan, nan)],
            }],
            y_range: Some((nan, f64::INFINITY)),
            hlines: vec![("nan ref".into(), nan)],
            ..Default::default()
        };
        line_chart(&d.join("nan"), &nan_series).unwrap();
        let constant = LineChart {
            title: "const".into(),
            series: vec![Series {
                name: "flat".into(),
                points: vec![(2.0, 5.0), (2.0, 5.0)],
                band: vec![],
            }],
            y_range: Some((3.0, 3.0)),
            ..Default::default()
        };
        line_chart(&d.join("const"), &constant).unwrap();
        stacked_line_charts(&d.join("stack_empty"), "", &[]).unwrap();
        stacked_line_charts(&d.join("stack_nan"), "t", &[nan_series, constant]).unwrap();

        map_chart(&d.join("map_empty"), &MapChart::default()).unwrap();
        let nan_map = MapChart {
            bounds: ((nan, 0.0), (1.0, nan)),
            statics: vec![
                MapShape::Polygon(vec![(nan, nan)]),
                MapShape::Circle {
                    center: (nan, 1.0),
                    radius: -1.0,
                },
            ],
            movers: vec![MoverDraw {
                segment: ((nan, nan), (1.0, 1.0)),
                radius: nan,
                snapshots: vec![((nan, 0.0), Some("x".into()))],
            }],
            paths: vec![PathDraw {
                name: "p".into(),
                points: vec![(nan, nan)],
                marks: vec![((nan, nan), "m".into())],
            }],
            start: (nan, nan),
            targets: vec![(nan, 1.0)],
            ..Default::default()
        };
        map_chart(&d.join("map_nan"), &nan_map).unwrap();
        let sliver = MapChart {
            bounds: ((0.0, 0.0), (100.0, 1.0)),
            ..Default::default()
        };
        map_chart(&d.join("map_sliver"), &sliver).unwrap();

        let empty_heat = Heatmap {
            x_values: vec![],
            y_values: vec![],
            values: vec![],
            value_range: (nan, nan),
            ..example_heatmap()
        };
        heatmap(&d.join("heat_empty"), &empty_heat).unwrap();
        let flat_heat = Heatmap {
            x_values: vec![1.0],
            y_values: vec![1.0, 2.0],
            values: vec![vec![nan], vec![0.5, 7.0]],
            value_range: (0.5, 0.5),
            ..example_heatmap()
        };
        heatmap(&d.join("heat_flat"), &flat_heat).unwrap();

        bar_chart(&d.join("bars_empty"), &BarChart::default()).unwrap();
        let odd_bars = BarChart {
            bars: vec![
                Bar {
                    label: "nan".into(),
                    value: nan,
                    ci: Some((nan, 1.0)),
                    reference: Some(nan),
                },
                Bar {
                    label: "neg".into(),
                    value: -2.0,
                    ci: Some((-3.0, -1.0)),
                    reference: Some(-2.5),
                },
            ],
            y_range: Some((1.0, 1.0)),
            ..Default::default()
        };
        bar_chart(&d.join("bars_odd"), &odd_bars).unwrap();
        let zero_bars = BarChart {
            bars: vec![Bar {
                label: "zero".into(),
                ..Default::default()
            }],
            ..Default::default()
        };
        bar_chart(&d.join("bars_zero"), &zero_bars).unwrap();
    }

    #[test]
    fn ranges_are_never_degenerate() {
        assert_eq!(padded(None, 0.1), (0.0, 1.0));
        assert_eq!(padded(Some((0.0, 0.0)), 0.1), (-1.0, 1.0));
        let (lo, hi) = padded(Some((5.0, 5.0)), 0.0);
        assert!(lo < 5.0 && hi > 5.0);
        assert_eq!(user_range(Some((2.0, 1.0))), Some((1.0, 2.0)));
        assert_eq!(user_range(Some((f64::NAN, 1.0))), None);
        assert_eq!(
            extent([f64::NAN, 3.0, -1.0, f64::INFINITY]),
            Some((-1.0, 3.0))
        );
    }

    #[test]
    fn polyline_clipping_splits_at_gaps_and_edges() {
        let r = Rect::new((0.0, 10.0), (0.0, 1.0));
        let runs = clip_polyline(
            &[
                (0.0, 0.5),
                (1.0, 0.5),
                (2.0, 2.0),
                (3.0, 0.5),
                (f64::NAN, 0.0),
                (5.0, 0.5),
                (6.0, 0.5),
            ],
            &r,
        );
        assert_eq!(runs.len(), 3);
        assert_eq!(runs[0].first(), Some(&(0.0, 0.5)));
        assert!((runs[0].last().unwrap().1 - 1.0).abs() < 1e-12);
        assert_eq!(runs[2], vec![(5.0, 0.5), (6.0, 0.5)]);
    }

    #[test]
    fn polygon_clipping_cuts_to_the_rectangle() {
        let r = Rect::new((0.0, 1.0), (0.0, 1.0));
        let square = [(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)];
        let clipped = clip_polygon(&square, &r);
        assert_eq!(clipped.len(), 4);
        assert!(clipped.iter().all(|p| r.contains(*p)));
        assert!(clip_polygon(&[(5.0, 5.0), (6.0, 5.0), (6.0, 6.0)], &r).is_empty());
    }

    #[test]
    fn map_ranges_match_pixel_aspect() {
        let (x, y) = fit_aspect((0.0, 12.0), (0.0, 6.0), 800, 300);
        let mx = (x.1 - x.0) / 800.0;
        let my = (y.1 - y.0) / 300.0;
        assert!((mx - my).abs() < 1e-12);
        assert!(x.0 <= 0.0 && x.1 >= 12.0 && y.0 <= 0.0 && y.1 >= 6.0);
    }

    #[test]
    fn viridis_and_contrast() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(contrast_text(viridis(0.0)), WHITE);
        assert_eq!(contrast_text(viridis(1.0)), BLACK);
    }

    #[test]
    fn number_formatting() {
        assert_eq!(fmt_num(0.15000000000000002), "0.15");
        assert_eq!(fmt_num(2.0), "2");
        assert_eq!(fmt_num(-0.0), "0");
        assert_eq!(fmt_tick(5.55e-17, (-0.3, 0.3)), "0");
        assert_eq!(fmt_tick(0.1, (-0.3, 0.3)), "0.1");
        assert_eq!(fmt_sig3(0.8734), "0.873");
        assert_eq!(fmt_sig3(87.34), "87.3");
        assert_eq!(fmt_sig3(0.87), "0.87");
        assert_eq!(fmt_sig3(120.0), "120");
    }
}
