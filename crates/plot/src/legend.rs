//! Legends and markers, drawn in pixel coordinates so they keep their size
//! whatever the data scale.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::text::{fit_text, font, text_width};
use super::{GRID_BOLD, LEGEND_FONT, NOTE_FONT, pe};

#[derive(Debug, Clone, Copy)]
pub(super) enum Swatch {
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
pub(super) enum Marker {
    Start,
    Target(usize),
    Diamond(RGBColor),
}

pub(super) struct LegendEntry {
    pub(super) label: String,
    pub(super) swatch: Swatch,
}

const SWATCH_W: i32 = 34;
const LEGEND_ROW_H: i32 = 26;
const LEGEND_MAX_W: u32 = 300;

/// Width of the strip that holds the legend beside the plot; the legend
/// lives outside the plotting area so it can never hide data.
pub(super) fn legend_width(entries: &[LegendEntry]) -> u32 {
    let Some(text) = entries
        .iter()
        .map(|e| text_width(&e.label, LEGEND_FONT))
        .max()
    else {
        return 0;
    };
    (8 + 10 + SWATCH_W as u32 + 8 + text + 12 + 8).min(LEGEND_MAX_W)
}

pub(super) fn draw_legend<DB: DrawingBackend>(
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
pub(super) fn draw_note<DB: DrawingBackend>(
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
pub(super) fn draw_marker<DB: DrawingBackend>(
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
