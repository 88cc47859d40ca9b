//! The categorical axis shared by heatmap cells and bars: one slot, one tick
//! and one label per category.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;

/// An axis over `n` slots centred on 0, 1, ..., n-1 (each one unit wide),
/// with exactly one tick per slot. Plotters' `with_key_points` would do, but
/// it loses the f64 tick formatter that custom labels are attached to.
#[derive(Debug, Clone, Copy)]
pub(super) struct IndexAxis(pub(super) usize);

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
