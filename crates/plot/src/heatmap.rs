//! The heatmap: an evenly spaced grid of values coloured on viridis, each
//! cell's value written in it, with a colour bar.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
// plotters 0.3.7 builds its `colormaps` feature only with `full_palette` on
// too (plotters-rs/plotters#687), so Cargo.toml enables both.
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::IndexAxis;
use super::clip::{extent, padded, user_range};
use super::text::{draw_title, fmt_num, fmt_tick, font, text_width};
use super::{AXIS_FONT, Figure, Heatmap, MARGIN, NO_DATA, TICK_FONT, pe};

const COLORBAR_W: u32 = 150;
const HEAT_X_LABEL_AREA: u32 = 55;
const HEAT_Y_LABEL_AREA: u32 = 75;

/// Maps `t` in [0, 1] onto viridis. Non-finite values get the bottom colour
/// rather than reaching plotters, whose map panics on NaN (it turns the
/// interpolation position into a `usize`).
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    ViridisRGB::get_color(t)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heatmap;
    use crate::tests::check_outputs;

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

    #[test]
    fn heatmap_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("heat");
        heatmap(&stem, &example_heatmap()).unwrap();
        check_outputs(&stem, "Success rate over friction and delay");
    }

    #[test]
    fn degenerate_inputs_do_not_fail() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let nan = f64::NAN;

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
    }

    #[test]
    fn viridis_and_contrast() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(254, 232, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(contrast_text(viridis(0.0)), WHITE);
        assert_eq!(contrast_text(viridis(1.0)), BLACK);
    }
}
