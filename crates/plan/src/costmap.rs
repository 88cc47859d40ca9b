//! A distance field of the static map: for every cell of a fine grid, the distance (m)
//! to the nearest static obstacle or map wall. The global planner inflates and costs the
//! grid from it, MPPI reads its obstacle critic from it, and the mover tracker asks it
//! which scan points the static map does not explain.

use glam::Vec2;
use omninav_world::{Bounds, Part, ShapeSpec};

/// Distances on a grid: cell (i, j) has its centre at `origin + (i + ½, j + ½)·res`.
#[derive(Clone, Debug, PartialEq)]
pub struct DistanceMap {
    pub width: usize,
    pub height: usize,
    pub origin: Vec2,
    pub resolution: f32,
    pub bounds: Bounds,
    /// Row-major (j · width + i), metres; 0 inside an obstacle.
    pub dist: Vec<f32>,
}

/// Stands for "no obstacle in this row or column": finite, so that the envelope's
/// intersections stay numbers, and far beyond any map.
const FAR: f64 = 1e30;

/// One-dimensional squared distance transform (Felzenszwalb and Huttenlocher 2012):
/// `out[q] = min_p (q − p)² + f[p]`, through the lower envelope of the parabolas rooted
/// at every `p`. `v` and `z` are scratch space of `f.len()` and `f.len() + 1`.
fn edt_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let sq = |q: usize| (q * q) as f64;
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s;
        loop {
            let p = v[k];
            s = ((f[q] + sq(q)) - (f[p] + sq(p))) / (2.0 * (q - p) as f64);
            if s <= z[k] && k > 0 {
                k -= 1;
            } else {
                break;
            }
        }
        if s <= z[k] {
            // k = 0 and q's parabola lies under p's everywhere.
            v[0] = q;
            z[1] = f64::INFINITY;
        } else {
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
    }
    let mut k = 0usize;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = d * d + f[v[k]];
    }
}

/// Squared distance (in cells²) from every cell of a `w × h` grid to the nearest
/// `occupied` cell, exact (Felzenszwalb and Huttenlocher's two passes).
fn squared_cell_distances(occupied: &[bool], w: usize, h: usize) -> Vec<f64> {
    let mut sq: Vec<f64> = occupied
        .iter()
        .map(|&o| if o { 0.0 } else { FAR })
        .collect();
    let n = w.max(h);
    let (mut f, mut out, mut v, mut z) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0usize; n],
        vec![0.0f64; n + 1],
    );
    for i in 0..w {
        for j in 0..h {
            f[j] = sq[j * w + i];
        }
        edt_1d(&f[..h], &mut out[..h], &mut v, &mut z);
        for j in 0..h {
            sq[j * w + i] = out[j];
        }
    }
    for j in 0..h {
        f[..w].copy_from_slice(&sq[j * w..(j + 1) * w]);
        edt_1d(&f[..w], &mut out[..w], &mut v, &mut z);
        sq[j * w..(j + 1) * w].copy_from_slice(&out[..w]);
    }
    sq
}

impl DistanceMap {
    /// The distance from every cell centre of `like`'s grid to the nearest of `points`
    /// (a path sampled finer than a cell), to within half a cell: what MPPI's path
    /// critics read instead of searching the path.
    pub fn to_points(like: &DistanceMap, points: &[Vec2]) -> DistanceMap {
        let (w, h) = (like.width, like.height);
        let mut occupied = vec![false; w * h];
        for p in points {
            if let Some((i, j)) = like.cell_of(*p) {
                occupied[j * w + i] = true;
            }
        }
        let sq = squared_cell_distances(&occupied, w, h);
        DistanceMap {
            dist: sq
                .iter()
                .map(|d| (d.sqrt() as f32 * like.resolution).min(1e6))
                .collect(),
            ..like.clone()
        }
    }

    /// This map with `discs` `(centre, radius)` added: each cell within `reach` of a
    /// disc's edge holds the lesser of its distance and the distance to the disc (exact
    /// for discs, as the map is for its own obstacles to within a cell).
    pub fn with_discs(&self, discs: &[(Vec2, f32)], reach: f32) -> DistanceMap {
        let mut out = self.clone();
        for &(c, r) in discs {
            let lo = (c - Vec2::splat(r + reach) - self.origin) / self.resolution;
            let hi = (c + Vec2::splat(r + reach) - self.origin) / self.resolution;
            let (i0, j0) = (lo.x.max(0.0) as usize, lo.y.max(0.0) as usize);
            let i1 = (hi.x.max(0.0) as usize).min(self.width.saturating_sub(1));
            let j1 = (hi.y.max(0.0) as usize).min(self.height.saturating_sub(1));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let d = ((self.centre(i, j) - c).length() - r).max(0.0);
                    let k = j * self.width + i;
                    if d < out.dist[k] {
                        out.dist[k] = d;
                    }
                }
            }
        }
        out
    }

    /// The static map rasterised at `resolution` and transformed: a cell whose centre
    /// lies inside an obstacle is occupied; every other cell holds the distance from its
    /// centre to the nearest occupied centre less half a cell (the obstacle's edge lies
    /// between the two centres), or to the map wall if that is nearer (exact).
    pub fn new(bounds: &Bounds, shapes: &[ShapeSpec], resolution: f32) -> Result<Self, String> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(format!("resolution must be positive, got {resolution}"));
        }
        let size = bounds.size();
        let w = (size.x / resolution).ceil().max(1.0) as usize;
        let h = (size.y / resolution).ceil().max(1.0) as usize;
        let mut occupied = vec![false; w * h];
        let centre =
            |i: usize, j: usize| bounds.min + (Vec2::new(i as f32, j as f32) + 0.5) * resolution;
        let mut parts = Vec::new();
        for s in shapes {
            parts.extend(s.parts().map_err(|e| e.to_string())?);
        }
        for part in &parts {
            let (c, r) = match part {
                Part::Disc { center, radius } => (*center, *radius),
                Part::Convex(cp) => (cp.center, cp.bound_radius),
            };
            let cell = |v: f32, lo: f32, n: usize| {
                (((v - lo) / resolution).floor().max(0.0) as usize).min(n.saturating_sub(1))
            };
            let (i0, i1) = (
                cell(c.x - r, bounds.min.x, w),
                cell(c.x + r, bounds.min.x, w),
            );
            let (j0, j1) = (
                cell(c.y - r, bounds.min.y, h),
                cell(c.y + r, bounds.min.y, h),
            );
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let p = centre(i, j);
                    let inside = match part {
                        Part::Disc { center, radius } => {
                            (p - *center).length_squared() <= radius * radius
                        }
                        Part::Convex(cp) => cp.contains(p),
                    };
                    if inside {
                        occupied[j * w + i] = true;
                    }
                }
            }
        }
        let sq = squared_cell_distances(&occupied, w, h);
        let dist = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                let p = centre(i, j);
                let wall = (p.x - bounds.min.x)
                    .min(bounds.max.x - p.x)
                    .min(p.y - bounds.min.y)
                    .min(bounds.max.y - p.y)
                    .max(0.0);
                if occupied[k] {
                    0.0
                } else {
                    ((sq[k].sqrt() as f32) * resolution - 0.5 * resolution)
                        .max(0.0)
                        .min(wall)
                }
            })
            .collect();
        Ok(Self {
            width: w,
            height: h,
            origin: bounds.min,
            resolution,
            bounds: *bounds,
            dist,
        })
    }

    pub fn centre(&self, i: usize, j: usize) -> Vec2 {
        self.origin + (Vec2::new(i as f32, j as f32) + 0.5) * self.resolution
    }

    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let q = (p - self.origin) / self.resolution;
        (q.x >= 0.0 && q.y >= 0.0 && (q.x as usize) < self.width && (q.y as usize) < self.height)
            .then_some((q.x as usize, q.y as usize))
    }

    pub fn at(&self, i: usize, j: usize) -> f32 {
        self.dist[j * self.width + i]
    }

    /// The distance at `p`, bilinear between the four nearest cell centres; 0 outside
    /// the map.
    #[inline]
    pub fn distance(&self, p: Vec2) -> f32 {
        self.corners(p).map_or(0.0, |c| c.read(&self.dist))
    }

    /// The distances at `p` in this map and in `other`, a map on the same grid (one of
    /// [`DistanceMap::to_points`] of it): one index computation for both, what MPPI
    /// reads at every point of every rollout.
    #[inline]
    pub fn distance_pair(&self, other: &DistanceMap, p: Vec2) -> (f32, f32) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        self.corners(p)
            .map_or((0.0, 0.0), |c| (c.read(&self.dist), c.read(&other.dist)))
    }

    /// The four cell centres around `p` and its weights between them.
    #[inline(always)]
    fn corners(&self, p: Vec2) -> Option<Corners> {
        let q = (p - self.origin) / self.resolution - 0.5;
        if !(q.x > -0.5 && q.y > -0.5)
            || q.x >= self.width as f32 - 0.5
            || q.y >= self.height as f32 - 0.5
        {
            return None;
        }
        // Truncation is floor for q ≥ 0 and gives 0 on (−0.5, 0), the edge cells' half
        // (`f32::floor` is a libm call on the baseline x86-64 target: a fifth of MPPI's
        // time went there).
        let (i0, j0) = (q.x.max(0.0) as usize, q.y.max(0.0) as usize);
        let (i1, j1) = ((i0 + 1).min(self.width - 1), (j0 + 1).min(self.height - 1));
        let tx = (q.x - i0 as f32).clamp(0.0, 1.0);
        let ty = (q.y - j0 as f32).clamp(0.0, 1.0);
        Some(Corners {
            a: j0 * self.width + i0,
            b: j0 * self.width + i1,
            c: j1 * self.width + i0,
            d: j1 * self.width + i1,
            tx,
            ty,
        })
    }
}

/// Indices of the four cells around a point and the bilinear weights.
struct Corners {
    a: usize,
    b: usize,
    c: usize,
    d: usize,
    tx: f32,
    ty: f32,
}

impl Corners {
    #[inline(always)]
    fn read(&self, grid: &[f32]) -> f32 {
        let top = grid[self.a] + (grid[self.b] - grid[self.a]) * self.tx;
        let bottom = grid[self.c] + (grid[self.d] - grid[self.c]) * self.tx;
        top + (bottom - top) * self.ty
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn exact(bounds: &Bounds, shapes: &[ShapeSpec], p: Vec2) -> f32 {
        let wall = (p.x - bounds.min.x)
            .min(bounds.max.x - p.x)
            .min(p.y - bounds.min.y)
            .min(bounds.max.y - p.y);
        shapes
            .iter()
            .flat_map(|s| s.parts().unwrap())
            .map(|part| part.distance_to_point(p).max(0.0))
            .fold(wall, f32::min)
    }

    proptest! {
        /// Within a cell of the exact distance (the raster's own error), anywhere.
        #[test]
        fn distances_match_the_exact_ones_within_a_cell(
            cx in -6.0f32..6.0, cy in -6.0f32..6.0, r in 0.3f32..2.0,
            bx in -6.0f32..6.0, by in -6.0f32..6.0, hx in 0.2f32..2.0, hy in 0.2f32..2.0, a in 0.0f32..3.0,
            px in -7.9f32..7.9, py in -7.9f32..7.9,
        ) {
            let bounds = Bounds::centred(16.0, 16.0);
            let shapes = vec![
                ShapeSpec::Disc { center: Vec2::new(cx, cy), radius: r },
                ShapeSpec::Box { center: Vec2::new(bx, by), half_extents: Vec2::new(hx, hy), angle: a },
            ];
            let res = 0.1;
            let m = DistanceMap::new(&bounds, &shapes, res).unwrap();
            let p = Vec2::new(px, py);
            let (got, want) = (m.distance(p), exact(&bounds, &shapes, p));
            prop_assert!((got - want).abs() <= 1.5 * res, "at {p}: {got} vs {want}");
        }
    }

    #[test]
    fn an_empty_map_measures_to_the_walls() {
        let bounds = Bounds::centred(10.0, 4.0);
        let m = DistanceMap::new(&bounds, &[], 0.25).unwrap();
        // Between cell centres the field is interpolated: half a cell low at a ridge.
        assert!((m.distance(Vec2::new(0.0, 0.0)) - 2.0).abs() <= 0.125 + 1e-4);
        assert!((m.distance(Vec2::new(4.0, 0.0)) - 1.0).abs() < 1e-3);
        assert_eq!(m.distance(Vec2::new(6.0, 0.0)), 0.0);
    }
}
