//! The map chart: a scenario seen from above at equal aspect, with static
//! and moving obstacles, driven paths, the start and the numbered targets.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::clip::{
    Rect, circle_polygon, clip_polygon, clip_polyline, clip_segment, extent, finite2, padded,
};
use super::legend::{
    LegendEntry, Marker, Swatch, draw_legend, draw_marker, draw_note, legend_width,
};
use super::text::{draw_title, fmt_tick, font, text_width};
use super::{
    AXIS_FONT, Figure, GRID_BOLD, GRID_LIGHT, LIGHT_LINES, MARGIN, MOVER_COLOR, MapChart, MapShape,
    STATIC_EDGE, STATIC_FILL, TICK_FONT, TITLE_FONT, TITLE_H, palette, pe,
};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::check_outputs;
    use crate::{MoverDraw, PathDraw, map_chart};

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

    #[test]
    fn map_chart_writes_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("map");
        map_chart(&stem, &example_map()).unwrap();
        check_outputs(&stem, "Scenario 3: dynamic corridor");
    }

    #[test]
    fn degenerate_inputs_do_not_fail() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let nan = f64::NAN;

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
    }

    #[test]
    fn map_ranges_match_pixel_aspect() {
        let (x, y) = fit_aspect((0.0, 12.0), (0.0, 6.0), 800, 300);
        let mx = (x.1 - x.0) / 800.0;
        let my = (y.1 - y.0) / 300.0;
        assert!((mx - my).abs() < 1e-12);
        assert!(x.0 <= 0.0 && x.1 >= 12.0 && y.0 <= 0.0 && y.1 >= 6.0);
    }
}
