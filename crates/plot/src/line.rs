//! Line charts: one panel with curves, shaded bands and reference lines, and
//! several panels stacked over a shared x range.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::clip::{Rect, clip_polygon, clip_polyline, extent, finite2, padded, user_range};
use super::legend::{LegendEntry, Swatch, draw_legend, legend_width};
use super::text::{draw_title, fmt_tick, font};
use super::{
    AXIS_FONT, Figure, GRID_BOLD, GRID_LIGHT, LIGHT_LINES, LineChart, MARGIN, PANEL_TITLE_FONT,
    REF_COLORS, TICK_FONT, TITLE_H, palette, pe,
};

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

pub(super) struct Stacked<'a> {
    pub(super) title: &'a str,
    pub(super) panels: &'a [LineChart],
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::check_outputs;
    use crate::{Series, line_chart, stacked_line_charts};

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
    }
}
