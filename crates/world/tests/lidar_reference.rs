//! Every beam of a scan against an independent computation: analytic ray–circle and
//! ray–segment intersection over the scene's discs, box edges and map walls, written
//! here without any code from the crate's ray loop; clearances against parry2d's
//! generic distance query.

use glam::Vec2;
use omninav_kinematics::{Footprint, Pose};
use omninav_world::{
    Bounds, Lidar, LidarConfig, MoverSpec, ObstacleId, Scenario, ShapeSpec, World,
};
use parry2d::math::Pose as PPose;
use parry2d::query;
use parry2d::shape::{Ball, Cuboid};
use proptest::prelude::*;

/// Smallest t ≥ 0 with |p + t·d − c| = r, solved in f64.
fn ray_circle(p: Vec2, d: Vec2, c: Vec2, r: f32) -> Option<f64> {
    let (px, py, dx, dy) = (p.x as f64, p.y as f64, d.x as f64, d.y as f64);
    let (ox, oy) = (px - c.x as f64, py - c.y as f64);
    let a = dx * dx + dy * dy;
    let b = 2.0 * (ox * dx + oy * dy);
    let cc = ox * ox + oy * oy - (r as f64) * (r as f64);
    if cc <= 0.0 {
        return Some(0.0);
    }
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    (t >= 0.0).then_some(t)
}

/// Ray against segment [a, b] by solving p + t·d = a + s·(b − a).
fn ray_segment(p: Vec2, d: Vec2, a: Vec2, b: Vec2) -> Option<f64> {
    let (e_x, e_y) = ((b.x - a.x) as f64, (b.y - a.y) as f64);
    let (dx, dy) = (d.x as f64, d.y as f64);
    let den = dx * (-e_y) - dy * (-e_x);
    if den.abs() < 1e-12 {
        return None;
    }
    let (wx, wy) = ((a.x - p.x) as f64, (a.y - p.y) as f64);
    let t = (wx * (-e_y) - wy * (-e_x)) / den;
    let s = (dx * wy - dy * wx) / den;
    (t >= 0.0 && (-1e-9..=1.0 + 1e-9).contains(&s)).then_some(t)
}

fn box_corners(center: Vec2, half: Vec2, angle: f32) -> [Vec2; 4] {
    let (s, c) = angle.sin_cos();
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(sx, sy)| {
        let l = Vec2::new(sx * half.x, sy * half.y);
        center + Vec2::new(c * l.x - s * l.y, s * l.x + c * l.y)
    })
}

#[derive(Debug, Clone)]
struct Scene {
    discs: Vec<(Vec2, f32)>,
    boxes: Vec<(Vec2, Vec2, f32)>,
    movers: Vec<(Vec2, f32)>,
    pose: Pose,
}

fn scene() -> impl Strategy<Value = Scene> {
    let point = || (-14.0f32..14.0, -14.0f32..14.0).prop_map(|(x, y)| Vec2::new(x, y));
    (
        prop::collection::vec((point(), 0.3f32..3.0), 0..6),
        prop::collection::vec((point(), (0.2f32..3.0, 0.2f32..3.0), -3.2f32..3.2), 0..4),
        prop::collection::vec((point(), 0.5f32..2.5), 0..5),
        (-14.0f32..14.0, -14.0f32..14.0, -3.2f32..3.2),
    )
        .prop_map(|(discs, boxes, movers, (x, y, th))| Scene {
            discs,
            boxes: boxes
                .into_iter()
                .map(|(c, (hx, hy), a)| (c, Vec2::new(hx, hy), a))
                .collect(),
            movers,
            pose: Pose::new(x, y, th),
        })
}

fn build(s: &Scene) -> (Scenario, Bounds) {
    let bounds = Bounds::centred(30.0, 30.0);
    let mut statics: Vec<ShapeSpec> = s
        .discs
        .iter()
        .map(|(c, r)| ShapeSpec::Disc {
            center: *c,
            radius: *r,
        })
        .collect();
    statics.extend(s.boxes.iter().map(|(c, h, a)| ShapeSpec::Box {
        center: *c,
        half_extents: *h,
        angle: *a,
    }));
    let movers = s
        .movers
        .iter()
        .map(|(c, r)| MoverSpec {
            start: *c,
            end: *c,
            radius: *r,
            speed: 0.0,
            phase: 0.0,
        })
        .collect();
    (
        Scenario {
            name: "prop".into(),
            bounds,
            start: s.pose,
            targets: vec![Vec2::ZERO],
            static_obstacles: statics,
            moving_obstacles: movers,
        },
        bounds,
    )
}

/// Whether the sensor origin lies inside (or within `eps` of) any solid obstacle.
fn origin_inside(s: &Scene, eps: f32) -> bool {
    let p = s.pose.position();
    s.discs
        .iter()
        .chain(&s.movers)
        .any(|(c, r)| (p - *c).length() <= r + eps)
        || s.boxes.iter().any(|(c, h, a)| {
            let l = Vec2::from_angle(-*a).rotate(p - *c);
            l.x.abs() <= h.x + eps && l.y.abs() <= h.y + eps
        })
}

fn check_scan(s: &Scene, beams: usize, sectors: usize) -> Result<(), TestCaseError> {
    let (scenario, b) = build(s);
    let world = World::new(&scenario).unwrap();
    let lidar = Lidar::new(LidarConfig {
        beams,
        sectors,
        range: 20.0,
    })
    .unwrap();
    let mut scan = lidar.new_scan();
    world.scan(&lidar, &s.pose, &mut scan);
    let p = s.pose.position();
    let walls = [
        (b.min, Vec2::new(b.max.x, b.min.y)),
        (Vec2::new(b.max.x, b.min.y), b.max),
        (b.max, Vec2::new(b.min.x, b.max.y)),
        (Vec2::new(b.min.x, b.max.y), b.min),
    ];
    // The reference along beam i with every obstacle grown by `grow` metres.
    let reference = |d: Vec2, grow: f32| {
        let mut best = 20.0f64;
        for (c, r) in s.discs.iter().chain(&s.movers) {
            if let Some(t) = ray_circle(p, d, *c, (*r + grow).max(1e-4)) {
                best = best.min(t);
            }
        }
        for (c, h, ang) in &s.boxes {
            let k = box_corners(*c, (*h + Vec2::splat(grow)).max(Vec2::splat(1e-4)), *ang);
            for e in 0..4 {
                if let Some(t) = ray_segment(p, d, k[e], k[(e + 1) % 4]) {
                    best = best.min(t);
                }
            }
        }
        for (wa, wb) in walls {
            if let Some(t) = ray_segment(p, d, wa, wb) {
                best = best.min(t);
            }
        }
        best
    };
    let mut sector_min = vec![20.0f64; sectors];
    for i in 0..beams {
        let a = s.pose.theta as f64 - std::f64::consts::PI
            + i as f64 * std::f64::consts::TAU / beams as f64;
        let d = Vec2::new(a.cos() as f32, a.sin() as f32);
        let best = reference(d, 0.0);
        let got = scan.ranges[i] as f64;
        // A beam that grazes an obstacle is ill-conditioned: a 1e-7 rad change of
        // direction moves its hit by millimetres. The truth for any nearby ray lies
        // between the references for slightly grown and slightly shrunk obstacles.
        let (lo, hi) = (reference(d, 1e-3), reference(d, -1e-3));
        prop_assert!(
            got >= lo - 2e-3 && got <= hi + 2e-3,
            "beam {i}: scan {got} outside [{lo}, {hi}] in {s:?}"
        );
        if hi - lo < 1e-2 {
            prop_assert!(
                (got - best).abs() < 2e-3,
                "beam {i}: scan {got} vs reference {best} in {s:?}"
            );
        }
        let k = i * sectors / beams;
        sector_min[k] = sector_min[k].min(got);
    }
    // Sectors are the minima of their beams.
    for (got, want) in scan.sectors.iter().zip(&sector_min) {
        prop_assert_eq!(*got as f64, *want);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn scan_matches_analytic_reference(s in scene()) {
        // Inside a solid the crate reports 0 on every beam that starts in it; the
        // reference's boundary crossing differs there, so those scenes are left to
        // the unit tests.
        prop_assume!(!origin_inside(&s, 1e-2));
        check_scan(&s, 360, 36)?;
    }

    #[test]
    fn full_resolution_scan_matches_analytic_reference(s in scene()) {
        prop_assume!(!origin_inside(&s, 1e-2));
        check_scan(&s, 1636, 36)?;
    }

    #[test]
    fn disc_clearance_matches_parry(
        c in (-10.0f32..10.0, -10.0f32..10.0), r in 0.1f32..3.0, th in -3.2f32..3.2,
    ) {
        let center = Vec2::new(c.0, c.1);
        let f = Footprint::default();
        let pose = Pose::new(0.5, -0.2, th);
        let scenario = Scenario {
            name: String::new(),
            bounds: Bounds::centred(60.0, 60.0),
            start: pose,
            targets: vec![Vec2::ZERO],
            static_obstacles: vec![ShapeSpec::Disc { center, radius: r }],
            moving_obstacles: vec![],
        };
        let world = World::new(&scenario).unwrap();
        let ours = world.clearance_to(&f, &pose, ObstacleId::Static(0));
        let parry = query::distance(
            &PPose::new(pose.position(), th),
            &Cuboid::new(f.half_extents()),
            &PPose::translation(center.x, center.y),
            &Ball::new(r),
        )
        .unwrap()
        .distance;
        if parry > 0.0 {
            prop_assert!((ours - parry).abs() < 1e-3, "ours {ours} parry {parry}");
        } else {
            prop_assert!(ours <= 1e-4);
        }
        prop_assert_eq!(world.collides(&f, &pose), parry <= 0.0 && ours <= 0.0);
    }
}

proptest! {
    #[test]
    fn convex_ray_test_matches_parry(
        pts in prop::collection::vec((-3.0f32..3.0, -3.0f32..3.0), 3..10),
        origin in (-8.0f32..8.0, -8.0f32..8.0),
        angle in -3.2f32..3.2,
    ) {
        use parry2d::query::{Ray, RayCast};
        use parry2d::shape::ConvexPolygon;
        let pts: Vec<Vec2> = pts.into_iter().map(|(x, y)| Vec2::new(x, y)).collect();
        let Some(hull) = ConvexPolygon::from_convex_hull(&pts) else { return Ok(()) };
        let Ok(part) = omninav_world::ConvexPart::new(hull.points().to_vec()) else { return Ok(()) };
        let p = Vec2::new(origin.0, origin.1);
        let d = Vec2::from_angle(angle);
        let ours = part.cast_ray(p, d, 30.0);
        let theirs = hull.cast_local_ray(&Ray::new(p, d), 30.0, true);
        match (ours, theirs) {
            // parry's ray cast on a thin hull can be off by more than 1e-3 (6.17197 against
            // an exact 6.17343, in the regressions file): then the exact intersection in f64
            // decides, and ours must match it more tightly than parry is asked to.
            (Some(a), Some(b)) if (a - b).abs() >= 1e-3 => {
                let exact = exact_ray_polygon(part.vertices(), p, d)
                    .expect("both casts hit, so the exact one does");
                prop_assert!((a as f64 - exact).abs() < 1e-4, "ours {a} vs exact {exact}");
                prop_assert!((b as f64 - exact).abs() < 1e-2, "parry {b} vs exact {exact}");
            }
            (Some(_), Some(_)) => {}
            (None, None) => {}
            // A ray that only grazes a vertex may be called either way.
            (a, b) => {
                let t = a.or(b).unwrap();
                let hit = p + d * t;
                let near_vertex = part.vertices().iter().any(|v| (*v - hit).length() < 1e-2);
                prop_assert!(near_vertex, "ours {a:?} parry {b:?}");
            }
        }
    }
}

/// The first hit of the ray `p + t·d` on a convex polygon's edges, in f64.
fn exact_ray_polygon(vertices: &[Vec2], p: Vec2, d: Vec2) -> Option<f64> {
    let (px, py, dx, dy) = (p.x as f64, p.y as f64, d.x as f64, d.y as f64);
    let mut best: Option<f64> = None;
    for (i, a) in vertices.iter().enumerate() {
        let b = vertices[(i + 1) % vertices.len()];
        let (ax, ay) = (a.x as f64, a.y as f64);
        let (ex, ey) = (b.x as f64 - ax, b.y as f64 - ay);
        let den = dx * ey - dy * ex;
        if den.abs() < 1e-15 {
            continue;
        }
        let (wx, wy) = (ax - px, ay - py);
        let t = (wx * ey - wy * ex) / den;
        let u = (wx * dy - wy * dx) / den;
        if t >= 0.0 && (0.0..=1.0).contains(&u) {
            best = Some(best.map_or(t, |s| s.min(t)));
        }
    }
    best
}
