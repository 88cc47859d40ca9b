//! The bar chart: one bar per category from zero, with optional intervals,
//! the paper's reference values and each bar's value written above it.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::IndexAxis;
use super::clip::{extent, padded, user_range};
use super::legend::{LegendEntry, Marker, Swatch, draw_legend, draw_marker, legend_width};
use super::text::{draw_title, fit_text, fmt_sig3, fmt_tick, font, text_width};
use super::{
    AXIS_FONT, BarChart, Figure, GRID_BOLD, GRID_LIGHT, GroupedBarChart, LEGEND_FONT, LIGHT_LINES,
    MARGIN, REFERENCE_RED, TICK_FONT, palette, pe,
};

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

impl GroupedBarChart {
    fn y_range(&self) -> (f64, f64) {
        if let Some(r) = user_range(self.y_range) {
            return r;
        }
        let mut ys = vec![0.0];
        for b in self.bars.iter().flatten() {
            ys.push(b.value);
            if let Some((lo, hi)) = b.ci {
                ys.extend([lo, hi]);
            }
        }
        let (lo, hi) = extent(ys).unwrap_or((0.0, 1.0));
        if hi - lo <= 0.0 {
            return padded(Some((lo, hi)), 0.0);
        }
        let span = hi - lo;
        let lo = if lo < 0.0 { lo - 0.08 * span } else { lo };
        let hi = if hi > 0.0 { hi + 0.08 * span } else { hi };
        (lo, hi)
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        let mut entries: Vec<LegendEntry> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, name)| LegendEntry {
                label: name.clone(),
                swatch: Swatch::Patch {
                    fill: palette(i).to_rgba(),
                    stroke: BLACK,
                    round: false,
                },
            })
            .collect();
        if self.bars.iter().flatten().any(|b| b.ci.is_some()) {
            entries.push(LegendEntry {
                label: "95% interval".into(),
                swatch: Swatch::ErrorBar,
            });
        }
        entries
    }
}

impl Figure for GroupedBarChart {
    fn size(&self) -> (u32, u32) {
        (1100, 650)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = draw_title(root, &self.title)?;
        let entries = self.legend_entries();
        let legend_w = legend_width(&entries);
        let (w, _) = area.dim_in_pixel();
        let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_w));
        let n = self.groups.len();
        let (y0, y1) = self.y_range();
        let plot_w = plot_area
            .dim_in_pixel()
            .0
            .saturating_sub(BAR_Y_LABEL_AREA + 3 * MARGIN);
        let slot = f64::from(plot_w) / n.max(1) as f64;
        let widest = self
            .groups
            .iter()
            .map(|g| text_width(g, 16.0))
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
        let x_fmt = |v: &f64| {
            let i = v.round();
            if i >= 0.0 && (i as usize) < self.groups.len() {
                fit_text(&self.groups[i as usize], x_font, slot as u32)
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
        let k = self.series.len().max(1) as f64;
        let width = 2.0 * BAR_HALF_W * 1.15 / k;
        for (g, bars) in self.bars.iter().enumerate() {
            for (i, b) in bars.iter().enumerate() {
                let x = g as f64 - BAR_HALF_W * 1.15 + (i as f64 + 0.5) * width;
                let half = 0.45 * width;
                if b.value.is_finite() {
                    let (lo, hi) = (clamp(0.0_f64.min(b.value)), clamp(0.0_f64.max(b.value)));
                    if hi > lo {
                        let corners = [(x - half, lo), (x + half, hi)];
                        ctx.draw_series([
                            Rectangle::new(corners, palette(i).filled()),
                            Rectangle::new(corners, BLACK.mix(0.5).stroke_width(1)),
                        ])
                        .map_err(pe)?;
                    }
                }
                if let Some((lo, hi)) = b.ci.filter(|c| c.0.is_finite() && c.1.is_finite()) {
                    let (lo, hi) = (lo.min(hi), lo.max(hi));
                    let style = BLACK.stroke_width(2);
                    let mut segs = vec![vec![(x, clamp(lo)), (x, clamp(hi))]];
                    for end in [lo, hi] {
                        if inside(end) {
                            segs.push(vec![(x - 0.3 * half, end), (x + 0.3 * half, end)]);
                        }
                    }
                    ctx.draw_series(segs.into_iter().map(|s| PathElement::new(s, style)))
                        .map_err(pe)?;
                }
            }
        }
        draw_legend(&legend_area, &entries, MARGIN as i32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::check_outputs;
    use crate::{Bar, GroupedBarChart, bar_chart, grouped_bar_chart};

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
    fn bar_chart_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("bars");
        bar_chart(&stem, &example_bars()).unwrap();
        check_outputs(&stem, "Final success rate");
    }

    #[test]
    fn grouped_bar_chart_writes_both_files_and_survives_odd_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let bar = |v: f64| Bar {
            value: v,
            ci: Some((v - 5.0, v + 5.0)),
            ..Default::default()
        };
        let chart = GroupedBarChart {
            title: "Success per condition".into(),
            y_label: "success (%)".into(),
            groups: vec!["full".into(), "120° FoV".into()],
            series: vec!["PPO".into(), "PPO-GRU".into(), "PPO-stack4".into()],
            bars: vec![
                vec![bar(97.0), bar(96.0), bar(94.0)],
                vec![bar(90.0), bar(f64::NAN)],
            ],
            y_range: None,
        };
        let stem = dir.path().join("grouped");
        grouped_bar_chart(&stem, &chart).unwrap();
        check_outputs(&stem, "Success per condition");
        grouped_bar_chart(&dir.path().join("empty"), &GroupedBarChart::default()).unwrap();
    }

    #[test]
    fn degenerate_inputs_do_not_fail() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let nan = f64::NAN;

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
}
