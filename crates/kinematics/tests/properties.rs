//! Property tests for the Mecanum model, frames and pose integration.

use glam::Vec2;
use omninav_kinematics::{
    BodyTwist, MecanumGeometry, Pose, SpeedLimits, body_to_world, saturate, world_to_body,
    wrap_angle,
};
use proptest::prelude::*;

fn geometry() -> impl Strategy<Value = MecanumGeometry> {
    (0.02f32..0.3, 0.05f32..1.0, 0.05f32..1.0).prop_map(|(r, l, w)| MecanumGeometry {
        wheel_radius: r,
        half_wheelbase: l,
        half_track: w,
    })
}

fn twist(scale: f32) -> impl Strategy<Value = BodyTwist> {
    (-scale..scale, -scale..scale, -scale..scale).prop_map(|(a, b, c)| BodyTwist::new(a, b, c))
}

fn approx(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Least squares by the normal equations, computed independently of `forward`:
/// `(JᵀJ) x = Jᵀ w`, solved with Cramer's rule in f64.
fn least_squares(j: [[f32; 3]; 4], w: [f32; 4]) -> [f64; 3] {
    let mut a = [[0f64; 3]; 3];
    let mut b = [0f64; 3];
    for r in 0..4 {
        for i in 0..3 {
            b[i] += j[r][i] as f64 * w[r] as f64;
            for k in 0..3 {
                a[i][k] += j[r][i] as f64 * j[r][k] as f64;
            }
        }
    }
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let mut x = [0f64; 3];
    for c in 0..3 {
        let mut m = a;
        for r in 0..3 {
            m[r][c] = b[r];
        }
        x[c] = det(m) / d;
    }
    x
}

proptest! {
    #[test]
    fn forward_after_inverse_is_identity(g in geometry(), t in twist(5.0)) {
        let back = g.forward(g.inverse(t));
        prop_assert!(approx(back.vx, t.vx, 1e-4), "{back:?} vs {t:?}");
        prop_assert!(approx(back.vy, t.vy, 1e-4), "{back:?} vs {t:?}");
        prop_assert!(approx(back.omega, t.omega, 1e-4), "{back:?} vs {t:?}");
    }

    #[test]
    fn forward_is_the_least_squares_solution(
        g in geometry(),
        w in prop::array::uniform4(-60.0f32..60.0),
    ) {
        let fwd = g.forward(omninav_kinematics::WheelSpeeds(w));
        let ls = least_squares(g.jacobian(), w);
        let tol = 1e-3 * (1.0 + ls.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        prop_assert!((fwd.vx as f64 - ls[0]).abs() < tol);
        prop_assert!((fwd.vy as f64 - ls[1]).abs() < tol);
        prop_assert!((fwd.omega as f64 - ls[2]).abs() < tol);
    }

    #[test]
    fn wheel_saturation_respects_the_limit_and_keeps_direction(
        g in geometry(),
        t in twist(10.0),
        limit in 1.0f32..80.0,
    ) {
        let (s, k) = g.saturate_wheels(t, limit);
        prop_assert!(g.inverse(s).max_abs() <= limit * (1.0 + 1e-5));
        prop_assert!(k > 0.0 && k <= 1.0);
        // Same direction: s is k·t component-wise.
        prop_assert!(approx(s.vx, k * t.vx, 1e-6));
        prop_assert!(approx(s.vy, k * t.vy, 1e-6));
        prop_assert!(approx(s.omega, k * t.omega, 1e-6));
        if g.inverse(t).max_abs() <= limit {
            prop_assert_eq!(s, t);
        }
    }

    #[test]
    fn environment_saturation_never_exceeds_any_limit(t in twist(10.0)) {
        let g = MecanumGeometry::default();
        let lim = SpeedLimits::default();
        let s = saturate(&g, &lim, t).twist;
        prop_assert!(s.linear().length() <= lim.linear * (1.0 + 1e-5));
        prop_assert!(s.omega.abs() <= lim.angular * (1.0 + 1e-6));
        prop_assert!(g.inverse(s).max_abs() * g.wheel_radius <= lim.wheel_rim * (1.0 + 1e-5));
    }

    #[test]
    fn world_body_round_trip(theta in -10.0f32..10.0, x in -50.0f32..50.0, y in -50.0f32..50.0) {
        let v = Vec2::new(x, y);
        let back = body_to_world(theta, world_to_body(theta, v));
        prop_assert!((back - v).length() <= 1e-4 * (1.0 + v.length()));
        let pose = Pose::new(3.0, -2.0, theta);
        let p = pose.to_world(pose.to_body(v));
        prop_assert!((p - v).length() <= 1e-4 * (1.0 + v.length()));
        // Rotation keeps length.
        prop_assert!(approx(world_to_body(theta, v).length(), v.length(), 1e-5));
    }

    #[test]
    fn pure_translation_matches_closed_form(
        theta in -3.1f32..3.1, vx in -4.0f32..4.0, vy in -4.0f32..4.0, dt in 0.0f32..2.0,
    ) {
        let start = Pose::new(1.0, 2.0, theta);
        let end = start.integrate(BodyTwist::new(vx, vy, 0.0), dt);
        let expect = start.position() + body_to_world(theta, Vec2::new(vx, vy)) * dt;
        prop_assert!((end.position() - expect).length() < 1e-4);
        prop_assert!(approx(end.theta, theta, 1e-6));
    }

    #[test]
    fn pure_rotation_turns_in_place(theta in -3.1f32..3.1, w in -3.0f32..3.0, dt in 0.0f32..1.0) {
        let start = Pose::new(-4.0, 7.0, theta);
        let end = start.integrate(BodyTwist::new(0.0, 0.0, w), dt);
        prop_assert!((end.position() - start.position()).length() < 1e-6);
        let d = wrap_angle(end.theta - (theta + w * dt));
        prop_assert!(d.abs() < 1e-5);
    }

    #[test]
    fn exact_integration_is_the_limit_of_fine_euler_steps(
        theta in -3.1f32..3.1, t in twist(3.0), dt in 0.01f32..0.5,
    ) {
        let start = Pose::new(0.0, 0.0, theta);
        let exact = start.integrate(t, dt);
        let n = 2000;
        let mut p = start;
        for _ in 0..n {
            p = p.integrate_euler(t, dt / n as f32);
        }
        prop_assert!((exact.position() - p.position()).length() < 2e-3, "{exact:?} vs {p:?}");
    }

    #[test]
    fn arc_stays_on_its_turning_circle(theta in -3.1f32..3.1, vx in 0.2f32..3.0, w in 0.2f32..2.0, dt in 0.01f32..3.0) {
        // For ω ≠ 0 the centre moves on a circle of radius |v|/|ω| about a fixed point.
        let start = Pose::new(0.0, 0.0, theta);
        let r = vx / w;
        let centre = start.to_world(Vec2::new(0.0, r));
        let end = start.integrate(BodyTwist::new(vx, 0.0, w), dt);
        prop_assert!(approx((end.position() - centre).length(), r, 1e-4));
    }
}
