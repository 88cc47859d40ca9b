//! Report charts written as both PNG (for quick viewing) and SVG (for papers).
//!
//! It owns the figures' look (palette, fonts, axes, legends) and nothing of the
//! project's science: callers hand it plain series, shapes and grids. It knows no
//! other omninav crate; the experiments library (`omninav-lab`) draws through it.
//!
//! Each chart is drawn by one generic routine over [`DrawingBackend`] that runs
//! once per backend, so the PNG and the SVG cannot drift apart. Text uses the
//! bundled DejaVu Sans through plotters' `ab_glyph` feature, so rendering works
//! on machines without fontconfig or any system font.
//!
//! Plotters does not clip elements to the plotting area, so everything drawn in
//! data coordinates is clipped first (in `clip.rs`); otherwise a user-given
//! `y_range` would let lines spill over the axis labels.
//!
//! This file holds the public data types and entry points, the shared style
//! and the rendering to both backends; each chart kind lives in its own file.

mod axis;
mod bar;
mod clip;
mod heatmap;
mod legend;
mod line;
mod map;
mod text;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use line::Stacked;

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

/// Grouped bars from zero: one group per category on the x axis, one bar per series in
/// each group (one colour per series, named in the legend), optional intervals.
#[derive(Debug, Clone, Default)]
pub struct GroupedBarChart {
    pub title: String,
    pub y_label: String,
    pub groups: Vec<String>,
    pub series: Vec<String>,
    /// `bars[group][series]`; a group may hold fewer bars than there are series. Only
    /// `value` and `ci` are drawn (the label is the series').
    pub bars: Vec<Vec<Bar>>,
    /// Fixed y range; `None` fits zero, the values and intervals.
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

/// Writes `<stem>.png` and `<stem>.svg` with one grouped bar chart.
pub fn grouped_bar_chart(stem: &Path, chart: &GroupedBarChart) -> Result<()> {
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

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn check_outputs(stem: &Path, title: &str) {
        let png = std::fs::read(with_suffix(stem, "png")).expect("png written");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
        let svg = std::fs::read_to_string(with_suffix(stem, "svg")).expect("svg written");
        assert!(svg.contains("<svg"), "not an SVG");
        assert!(svg.contains(title), "SVG lacks the title {title:?}");
    }

    #[test]
    fn suffix_keeps_dots_in_stem() {
        assert_eq!(
            with_suffix(Path::new("a/tau0.05"), "png"),
            PathBuf::from("a/tau0.05.png")
        );
    }
}
