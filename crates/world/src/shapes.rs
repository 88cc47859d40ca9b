//! Static obstacle shapes: how a scenario describes them and the convex parts the
//! queries run on.

use crate::error::WorldError;
use glam::Vec2;
use parry2d::shape::ConvexPolygon;
use serde::{Deserialize, Serialize};

/// A static obstacle as written in a scenario file. Non-convex traps are unions of
/// convex parts (parry2d's queries need convex pieces).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeSpec {
    /// A solid disc.
    Disc { center: Vec2, radius: f32 },
    /// A solid rectangle rotated by `angle` (radians) about its centre.
    Box {
        center: Vec2,
        half_extents: Vec2,
        #[serde(default)]
        angle: f32,
    },
    /// A convex polygon, vertices in either winding order.
    Polygon { points: Vec<Vec2> },
    /// A U: a back wall and two arms. `base` is the outer midpoint of the back wall,
    /// `facing` the direction (radians) the opening looks toward, `inner_width` the gap
    /// between the arms and `depth` how far the arms reach from the back wall.
    UTrap {
        base: Vec2,
        facing: f32,
        inner_width: f32,
        depth: f32,
        thickness: f32,
    },
    /// An L: two arms of lengths `arm_a` (along `angle`) and `arm_b` (90° to the left of
    /// it) meeting at the outer `corner`.
    LTrap {
        corner: Vec2,
        angle: f32,
        arm_a: f32,
        arm_b: f32,
        thickness: f32,
    },
    /// A V: two arms of `arm_length` from `apex`, `opening` radians apart, symmetric
    /// about `facing` (the direction the mouth looks toward, seen from the apex).
    VTrap {
        apex: Vec2,
        facing: f32,
        opening: f32,
        arm_length: f32,
        thickness: f32,
    },
}

/// One convex piece of a static obstacle, in world coordinates.
#[derive(Clone, Debug)]
pub enum Part {
    Disc { center: Vec2, radius: f32 },
    Convex(ConvexPart),
}

impl Part {
    /// Distance (m) from `q` to the part: 0 or less inside (minus the depth).
    pub fn distance_to_point(&self, q: Vec2) -> f32 {
        match self {
            Part::Disc { center, radius } => (q - *center).length() - radius,
            Part::Convex(c) => {
                use parry2d::query::PointQuery;
                c.polygon.distance_to_local_point(q, false)
            }
        }
    }
}

/// A convex polygon with what the hot loops need: counter-clockwise vertices with
/// outward edge normals for the ray test, and a bounding circle for culling. The
/// parry2d polygon serves the distance queries.
#[derive(Clone, Debug)]
pub struct ConvexPart {
    pub polygon: ConvexPolygon,
    pub center: Vec2,
    pub bound_radius: f32,
    vertices: Vec<Vec2>,
    normals: Vec<Vec2>,
}

impl ConvexPart {
    /// A part from the vertices of a strictly convex polygon, in either winding order.
    pub fn new(points: Vec<Vec2>) -> Result<Self, WorldError> {
        let points = counter_clockwise_convex(points)?;
        let n = points.len();
        // For a counter-clockwise polygon the outside lies to the right of each edge.
        let normals = (0..n)
            .map(|i| {
                let e = points[(i + 1) % n] - points[i];
                Vec2::new(e.y, -e.x)
            })
            .collect();
        let vertices = points.clone();
        let center = points.iter().copied().sum::<Vec2>() / points.len() as f32;
        let bound_radius = points
            .iter()
            .map(|p| (*p - center).length())
            .fold(0.0, f32::max);
        let polygon = ConvexPolygon::from_convex_polyline_unmodified(points)
            .ok_or_else(|| WorldError::InvalidShape("degenerate polygon".into()))?;
        Ok(Self {
            polygon,
            center,
            bound_radius,
            vertices,
            normals,
        })
    }

    /// Counter-clockwise vertices.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Distance from `p` to the polygon (0 inside).
    pub fn distance_to_point(&self, p: Vec2) -> f32 {
        use parry2d::query::PointQuery;
        self.polygon.distance_to_local_point(p, true)
    }

    /// Whether `p` lies inside or on the boundary.
    pub fn contains(&self, p: Vec2) -> bool {
        self.vertices
            .iter()
            .zip(&self.normals)
            .all(|(v, n)| n.dot(p - *v) <= 0.0)
    }

    /// First hit of the unit ray `p + t·d`, `0 ≤ t ≤ max`, with the solid polygon
    /// (0 when `p` is inside). Cyrus–Beck clipping against each edge's half-plane:
    /// a handful of multiply-adds, several times cheaper than the generic parry2d
    /// query it is tested against.
    #[inline]
    pub fn cast_ray(&self, p: Vec2, d: Vec2, max: f32) -> Option<f32> {
        let (mut t_in, mut t_out) = (0.0f32, max);
        for (v, n) in self.vertices.iter().zip(&self.normals) {
            let denom = n.dot(d);
            let num = n.dot(*v - p);
            if denom < 0.0 {
                t_in = t_in.max(num / denom);
            } else if denom > 0.0 {
                t_out = t_out.min(num / denom);
            } else if num < 0.0 {
                return None;
            }
            if t_in > t_out {
                return None;
            }
        }
        Some(t_in)
    }
}

/// Checks that `points` form a strictly convex, simple polygon and returns them in
/// counter-clockwise order.
fn counter_clockwise_convex(mut points: Vec<Vec2>) -> Result<Vec<Vec2>, WorldError> {
    let n = points.len();
    if n < 3 {
        return Err(WorldError::InvalidShape(format!(
            "a polygon needs at least 3 points, got {n}"
        )));
    }
    if points.iter().any(|p| !p.is_finite()) {
        return Err(WorldError::InvalidShape(
            "polygon point is not finite".into(),
        ));
    }
    let area2: f32 = (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum();
    if area2.abs() < 1e-9 {
        return Err(WorldError::InvalidShape("polygon has zero area".into()));
    }
    if area2 < 0.0 {
        points.reverse();
    }
    // Every turn must be a left turn, and the edges must wind around once (a star
    // pentagon has only left turns but winds twice).
    let mut winding = 0.0f32;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        let c = points[(i + 2) % n];
        let (e1, e2) = (b - a, c - b);
        if e1.perp_dot(e2) <= 0.0 {
            return Err(WorldError::InvalidShape(format!(
                "polygon is not strictly convex at vertex {}",
                (i + 1) % n
            )));
        }
        winding += e1.angle_to(e2);
    }
    if (winding - std::f32::consts::TAU).abs() > 1e-2 {
        return Err(WorldError::InvalidShape(
            "polygon is self-intersecting".into(),
        ));
    }
    Ok(points)
}

fn rect_points(center: Vec2, half: Vec2, angle: f32) -> Vec<Vec2> {
    let r = Vec2::from_angle(angle);
    [
        Vec2::new(-half.x, -half.y),
        Vec2::new(half.x, -half.y),
        Vec2::new(half.x, half.y),
        Vec2::new(-half.x, half.y),
    ]
    .iter()
    .map(|c| center + r.rotate(*c))
    .collect()
}

fn positive(name: &str, v: f32) -> Result<(), WorldError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(WorldError::InvalidShape(format!(
            "{name} must be positive and finite, got {v}"
        )))
    }
}

/// A box in a local frame (origin `o`, x axis along `angle`), as world points.
fn local_box(o: Vec2, angle: f32, center: Vec2, half: Vec2) -> Vec<Vec2> {
    rect_points(o + Vec2::from_angle(angle).rotate(center), half, angle)
}

impl ShapeSpec {
    /// The convex parts this shape is made of.
    pub fn parts(&self) -> Result<Vec<Part>, WorldError> {
        match *self {
            ShapeSpec::Disc { center, radius } => {
                positive("disc radius", radius)?;
                Ok(vec![Part::Disc { center, radius }])
            }
            ShapeSpec::Box {
                center,
                half_extents,
                angle,
            } => {
                positive("box half extent x", half_extents.x)?;
                positive("box half extent y", half_extents.y)?;
                Ok(vec![Part::Convex(ConvexPart::new(rect_points(
                    center,
                    half_extents,
                    angle,
                ))?)])
            }
            ShapeSpec::Polygon { ref points } => {
                Ok(vec![Part::Convex(ConvexPart::new(points.clone())?)])
            }
            ShapeSpec::UTrap {
                base,
                facing,
                inner_width,
                depth,
                thickness: t,
            } => {
                positive("U inner_width", inner_width)?;
                positive("U depth", depth)?;
                positive("U thickness", t)?;
                let arm_y = inner_width / 2.0 + t / 2.0;
                let boxes = [
                    (
                        Vec2::new(t / 2.0, 0.0),
                        Vec2::new(t / 2.0, inner_width / 2.0 + t),
                    ),
                    (
                        Vec2::new(t + depth / 2.0, arm_y),
                        Vec2::new(depth / 2.0, t / 2.0),
                    ),
                    (
                        Vec2::new(t + depth / 2.0, -arm_y),
                        Vec2::new(depth / 2.0, t / 2.0),
                    ),
                ];
                boxes
                    .iter()
                    .map(|(c, h)| {
                        Ok(Part::Convex(ConvexPart::new(local_box(
                            base, facing, *c, *h,
                        ))?))
                    })
                    .collect()
            }
            ShapeSpec::LTrap {
                corner,
                angle,
                arm_a,
                arm_b,
                thickness: t,
            } => {
                positive("L arm_a", arm_a)?;
                positive("L arm_b", arm_b)?;
                positive("L thickness", t)?;
                let boxes = [
                    (
                        Vec2::new(arm_a / 2.0, t / 2.0),
                        Vec2::new(arm_a / 2.0, t / 2.0),
                    ),
                    (
                        Vec2::new(t / 2.0, arm_b / 2.0),
                        Vec2::new(t / 2.0, arm_b / 2.0),
                    ),
                ];
                boxes
                    .iter()
                    .map(|(c, h)| {
                        Ok(Part::Convex(ConvexPart::new(local_box(
                            corner, angle, *c, *h,
                        ))?))
                    })
                    .collect()
            }
            ShapeSpec::VTrap {
                apex,
                facing,
                opening,
                arm_length,
                thickness: t,
            } => {
                positive("V arm_length", arm_length)?;
                positive("V thickness", t)?;
                if !(opening > 0.0 && opening < std::f32::consts::PI) {
                    return Err(WorldError::InvalidShape(format!(
                        "V opening must lie in (0, π), got {opening}"
                    )));
                }
                [facing + opening / 2.0, facing - opening / 2.0]
                    .iter()
                    .map(|a| {
                        let c = Vec2::new(arm_length / 2.0, 0.0);
                        let h = Vec2::new(arm_length / 2.0, t / 2.0);
                        Ok(Part::Convex(ConvexPart::new(local_box(apex, *a, c, h))?))
                    })
                    .collect()
            }
        }
    }

    /// A point and radius whose circle contains the whole shape.
    pub fn bounding_circle(&self) -> Result<(Vec2, f32), WorldError> {
        let parts = self.parts()?;
        let circles: Vec<(Vec2, f32)> = parts
            .iter()
            .map(|p| match p {
                Part::Disc { center, radius } => (*center, *radius),
                Part::Convex(c) => (c.center, c.bound_radius),
            })
            .collect();
        let center = circles.iter().map(|c| c.0).sum::<Vec2>() / circles.len() as f32;
        let radius = circles
            .iter()
            .map(|(c, r)| (*c - center).length() + r)
            .fold(0.0, f32::max);
        Ok((center, radius))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u_trap_has_three_parts_and_opens_toward_facing() {
        let u = ShapeSpec::UTrap {
            base: Vec2::new(9.5, 10.0),
            facing: std::f32::consts::PI,
            inner_width: 6.0,
            depth: 5.0,
            thickness: 0.5,
        };
        let parts = u.parts().unwrap();
        assert_eq!(parts.len(), 3);
        // The inside of the U, (6.5, 10), is free; the back wall at (9.25, 10) is not.
        let inside = |p: Vec2| {
            parts.iter().any(|part| match part {
                Part::Convex(c) => {
                    use parry2d::query::PointQuery;
                    c.polygon.contains_local_point(p)
                }
                Part::Disc { .. } => false,
            })
        };
        assert!(!inside(Vec2::new(6.5, 10.0)));
        assert!(inside(Vec2::new(9.25, 10.0)));
        assert!(inside(Vec2::new(6.0, 13.25)));
        assert!(inside(Vec2::new(6.0, 6.75)));
        assert!(!inside(Vec2::new(3.5, 13.25)));
    }

    #[test]
    fn non_convex_and_self_intersecting_polygons_are_rejected() {
        let dart = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(0.0, 2.0),
            Vec2::new(0.5, 1.0),
        ];
        assert!(ShapeSpec::Polygon { points: dart }.parts().is_err());
        let star: Vec<Vec2> = (0..5)
            .map(|k| Vec2::from_angle(k as f32 * 4.0 * std::f32::consts::PI / 5.0))
            .collect();
        assert!(ShapeSpec::Polygon { points: star }.parts().is_err());
        let cw = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 0.0),
        ];
        assert!(ShapeSpec::Polygon { points: cw }.parts().is_ok());
    }

    #[test]
    fn non_positive_sizes_are_rejected() {
        let d = ShapeSpec::Disc {
            center: Vec2::ZERO,
            radius: 0.0,
        };
        assert!(d.parts().is_err());
        let b = ShapeSpec::Box {
            center: Vec2::ZERO,
            half_extents: Vec2::new(1.0, f32::NAN),
            angle: 0.0,
        };
        assert!(b.parts().is_err());
    }
}
