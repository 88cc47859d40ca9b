//! Axis ranges and clipping in data coordinates.
//!
//! Ranges are made drawable (never empty, never degenerate). Clipping exists
//! because plotters does not clip elements to the plotting area (plotters-rs/plotters#429
//! and #622, open in 0.3.7): without it a caller's `y_range` would let lines and shapes
//! spill over the axis labels.

pub(super) fn finite2(p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// Min and max of the finite values, if any.
pub(super) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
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
pub(super) fn padded(ext: Option<(f64, f64)>, frac: f64) -> (f64, f64) {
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
pub(super) fn user_range(r: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (a, b) = r?;
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    Some(padded(Some((a.min(b), a.max(b))), 0.0))
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Rect {
    pub(super) fn new(x: (f64, f64), y: (f64, f64)) -> Self {
        Rect {
            x0: x.0,
            x1: x.1,
            y0: y.0,
            y1: y.1,
        }
    }

    pub(super) fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang–Barsky clipping of one segment.
pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    r: &Rect,
) -> Option<((f64, f64), (f64, f64))> {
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
pub(super) fn clip_polyline(points: &[(f64, f64)], r: &Rect) -> Vec<Vec<(f64, f64)>> {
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
pub(super) fn clip_polygon(poly: &[(f64, f64)], r: &Rect) -> Vec<(f64, f64)> {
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
pub(super) fn circle_polygon(c: (f64, f64), radius: f64) -> Vec<(f64, f64)> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
