//! X-configuration Mecanum kinematics for omninav.
//!
//! This crate owns the robot's motion model and nothing else:
//! - [`MecanumGeometry`]: the paper's 4×3 Jacobian `J` (Eq. 2, body twist → wheel
//!   speeds) and its pseudo-inverse (wheel speeds → body twist);
//! - [`Pose`] and the body ↔ world frame transforms (Eq. 1);
//! - exact integration of a constant body twist over one control period;
//! - [`SpeedLimits`] and the saturation that scales a command down by one factor so
//!   that no wheel exceeds its limit and the command keeps its direction.
//!
//! Architecture invariant: kinematics knows nothing of obstacles, sensors, rewards or
//! learning. It takes numbers and returns numbers; it never reads files.

use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Velocity of the robot expressed in its own (body) frame: `V_m = (v_x, v_y, v_ω)`.
///
/// `vx` points forward along the chassis length, `vy` to the left, `omega` is the yaw
/// rate (counter-clockwise positive). Units: m/s and rad/s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyTwist {
    pub vx: f32,
    pub vy: f32,
    pub omega: f32,
}

impl BodyTwist {
    pub const ZERO: BodyTwist = BodyTwist {
        vx: 0.0,
        vy: 0.0,
        omega: 0.0,
    };

    pub const fn new(vx: f32, vy: f32, omega: f32) -> Self {
        Self { vx, vy, omega }
    }

    pub fn from_array(a: [f32; 3]) -> Self {
        Self::new(a[0], a[1], a[2])
    }

    pub fn to_array(self) -> [f32; 3] {
        [self.vx, self.vy, self.omega]
    }

    /// The translational part `(v_x, v_y)`.
    pub fn linear(self) -> Vec2 {
        Vec2::new(self.vx, self.vy)
    }

    pub fn scaled(self, k: f32) -> Self {
        Self::new(self.vx * k, self.vy * k, self.omega * k)
    }

    /// Squared Euclidean norm over all three components in SI units, as used by the
    /// smoothness penalty (Eq. 12).
    pub fn norm_squared(self) -> f32 {
        self.vx * self.vx + self.vy * self.vy + self.omega * self.omega
    }

    pub fn is_finite(self) -> bool {
        self.vx.is_finite() && self.vy.is_finite() && self.omega.is_finite()
    }
}

impl std::ops::Sub for BodyTwist {
    type Output = BodyTwist;
    fn sub(self, o: BodyTwist) -> BodyTwist {
        BodyTwist::new(self.vx - o.vx, self.vy - o.vy, self.omega - o.omega)
    }
}

impl std::ops::Add for BodyTwist {
    type Output = BodyTwist;
    fn add(self, o: BodyTwist) -> BodyTwist {
        BodyTwist::new(self.vx + o.vx, self.vy + o.vy, self.omega + o.omega)
    }
}

/// Angular speeds of the four wheels in rad/s, in the order front-left, front-right,
/// rear-left, rear-right (the rows of the paper's `J`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelSpeeds(pub [f32; 4]);

impl WheelSpeeds {
    /// The largest absolute wheel speed.
    pub fn max_abs(self) -> f32 {
        self.0.iter().fold(0.0_f32, |m, w| m.max(w.abs()))
    }
}

/// Wheel radius and wheel placement of an X-configuration Mecanum chassis.
///
/// Defaults: `R = 0.076 m` (the paper's 0.152 m wheels); `L = 0.30 m`, `W = 0.26 m`
/// are our decision (SPEC §1: the paper does not give them).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MecanumGeometry {
    /// Wheel radius R in metres.
    pub wheel_radius: f32,
    /// Half wheelbase L: longitudinal distance from the centre to the wheel axles (m).
    pub half_wheelbase: f32,
    /// Half track W: lateral distance from the centre to the wheels (m).
    pub half_track: f32,
}

impl Default for MecanumGeometry {
    fn default() -> Self {
        Self {
            wheel_radius: 0.076,
            half_wheelbase: 0.30,
            half_track: 0.26,
        }
    }
}

/// The sign pattern of the X-configuration Jacobian (SPEC §1), before scaling by 1/R and
/// the lever arm L+W in the third column.
const J_SIGNS: [[f32; 3]; 4] = [
    [1.0, -1.0, -1.0],
    [1.0, 1.0, 1.0],
    [1.0, 1.0, -1.0],
    [1.0, -1.0, 1.0],
];

impl MecanumGeometry {
    /// The lever arm `L + W` that couples yaw rate into wheel speed.
    pub fn lever_arm(&self) -> f32 {
        self.half_wheelbase + self.half_track
    }

    /// The 4×3 inverse-kinematics Jacobian `J` of Eq. 2: `θ̇ = J · V_m`.
    pub fn jacobian(&self) -> [[f32; 3]; 4] {
        let k = self.lever_arm();
        let r = self.wheel_radius;
        J_SIGNS.map(|row| [row[0] / r, row[1] / r, row[2] * k / r])
    }

    /// Inverse kinematics: body twist → wheel speeds (Eq. 2).
    pub fn inverse(&self, t: BodyTwist) -> WheelSpeeds {
        let j = self.jacobian();
        WheelSpeeds(j.map(|row| row[0] * t.vx + row[1] * t.vy + row[2] * t.omega))
    }

    /// Forward kinematics: wheel speeds → body twist, the least-squares solution
    /// `V_m = J⁺ θ̇`. The columns of `J` are mutually orthogonal, so `J⁺` has the
    /// closed form `(R/4)·[[1,1,1,1],[−1,1,1,−1],[−1,1,−1,1]/(L+W)]`.
    pub fn forward(&self, w: WheelSpeeds) -> BodyTwist {
        let [w1, w2, w3, w4] = w.0;
        let q = self.wheel_radius / 4.0;
        BodyTwist::new(
            q * (w1 + w2 + w3 + w4),
            q * (-w1 + w2 + w3 - w4),
            q * (-w1 + w2 - w3 + w4) / self.lever_arm(),
        )
    }

    /// Scales `t` down by one factor so that no wheel exceeds `max_wheel_speed` (rad/s);
    /// a command already within the limit is returned unchanged. Returns the command
    /// and the factor applied (1 when untouched).
    pub fn saturate_wheels(&self, t: BodyTwist, max_wheel_speed: f32) -> (BodyTwist, f32) {
        let peak = self.inverse(t).max_abs();
        if peak <= max_wheel_speed || peak == 0.0 {
            (t, 1.0)
        } else {
            let k = max_wheel_speed / peak;
            (t.scaled(k), k)
        }
    }
}

/// Speed limits of the robot.
///
/// Defaults (SPEC §1): 3.26 m/s linear and 2.0 rad/s yaw in the environment (our
/// reading of "maximum speed set in the environment"), and the hardware top speed of
/// 3.8 m/s at the wheel rim.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedLimits {
    /// Largest linear speed ‖(v_x, v_y)‖ in m/s.
    pub linear: f32,
    /// Largest |v_ω| in rad/s.
    pub angular: f32,
    /// Largest rim speed of any wheel in m/s (hardware top speed).
    pub wheel_rim: f32,
}

impl Default for SpeedLimits {
    fn default() -> Self {
        Self {
            linear: 3.26,
            angular: 2.0,
            wheel_rim: 3.8,
        }
    }
}

/// The outcome of [`saturate`]: the command that will be executed and what was done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturated {
    pub twist: BodyTwist,
    /// The single factor applied by the wheel-speed saturation (1 when untouched).
    pub wheel_scale: f32,
    /// Whether the linear or angular limit clamped the command.
    pub clamped: bool,
}

/// Applies the environment's limits to a body-velocity command: the linear part is
/// clamped to `limits.linear` keeping its direction, the yaw rate to ±`limits.angular`;
/// then, if any wheel would exceed its rim speed, the whole command is scaled down by
/// one factor ([`MecanumGeometry::saturate_wheels`]).
pub fn saturate(geometry: &MecanumGeometry, limits: &SpeedLimits, cmd: BodyTwist) -> Saturated {
    let mut lin = cmd.linear();
    let mut clamped = false;
    let speed = lin.length();
    if speed > limits.linear {
        lin *= limits.linear / speed;
        clamped = true;
    }
    let omega = cmd.omega.clamp(-limits.angular, limits.angular);
    clamped |= omega != cmd.omega;
    let max_wheel = limits.wheel_rim / geometry.wheel_radius;
    let (twist, wheel_scale) =
        geometry.saturate_wheels(BodyTwist::new(lin.x, lin.y, omega), max_wheel);
    Saturated {
        twist,
        wheel_scale,
        clamped,
    }
}

/// Wraps an angle to `(−π, π]`.
pub fn wrap_angle(a: f32) -> f32 {
    let mut w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        w += 2.0 * PI;
    }
    w
}

/// Rotates a body-frame vector into the world frame (Eq. 1, translational part).
pub fn body_to_world(theta: f32, v: Vec2) -> Vec2 {
    Vec2::from_angle(theta).rotate(v)
}

/// Rotates a world-frame vector into the body frame of a robot with heading `theta`.
pub fn world_to_body(theta: f32, v: Vec2) -> Vec2 {
    Vec2::from_angle(-theta).rotate(v)
}

/// Pose `q = (x, y, θ)` of the robot centre in the world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub x: f32,
    pub y: f32,
    /// Heading in radians, counter-clockwise from the world x axis.
    pub theta: f32,
}

impl Pose {
    pub const fn new(x: f32, y: f32, theta: f32) -> Self {
        Self { x, y, theta }
    }

    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// A world point expressed in this pose's body frame.
    pub fn to_body(&self, p: Vec2) -> Vec2 {
        world_to_body(self.theta, p - self.position())
    }

    /// A body-frame point expressed in the world frame.
    pub fn to_world(&self, p: Vec2) -> Vec2 {
        self.position() + body_to_world(self.theta, p)
    }

    /// World-frame velocity of the centre for a body twist at this pose (Eq. 1).
    pub fn world_velocity(&self, t: BodyTwist) -> Vec2 {
        body_to_world(self.theta, t.linear())
    }

    /// The pose after holding body twist `t` for `dt` seconds, integrated exactly:
    /// the robot moves on a circular arc (or a straight line when `ω = 0`), which is
    /// the SE(2) exponential of the twist.
    pub fn integrate(&self, t: BodyTwist, dt: f32) -> Pose {
        let phi = t.omega * dt;
        // (sin φ)/φ and (1 − cos φ)/φ, with series near 0 to avoid 0/0.
        let (a, b) = if phi.abs() < 1e-3 {
            let p2 = phi * phi;
            (1.0 - p2 / 6.0, phi * (0.5 - p2 / 24.0))
        } else {
            (phi.sin() / phi, (1.0 - phi.cos()) / phi)
        };
        let local = Vec2::new(a * t.vx - b * t.vy, b * t.vx + a * t.vy) * dt;
        let p = self.position() + body_to_world(self.theta, local);
        Pose::new(p.x, p.y, wrap_angle(self.theta + phi))
    }

    /// Forward-Euler integration (the literal reading of Eq. 1 over one step), kept for
    /// comparison with the exact [`Pose::integrate`].
    pub fn integrate_euler(&self, t: BodyTwist, dt: f32) -> Pose {
        let p = self.position() + self.world_velocity(t) * dt;
        Pose::new(p.x, p.y, wrap_angle(self.theta + t.omega * dt))
    }
}

/// The robot's rectangular footprint (SPEC §1: 0.766 m × 0.632 m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Footprint {
    /// Extent along the body x axis (m).
    pub length: f32,
    /// Extent along the body y axis (m).
    pub width: f32,
}

impl Default for Footprint {
    fn default() -> Self {
        Self {
            length: 0.766,
            width: 0.632,
        }
    }
}

impl Footprint {
    pub fn half_extents(&self) -> Vec2 {
        Vec2::new(self.length * 0.5, self.width * 0.5)
    }

    /// Radius of the circle that circumscribes the footprint.
    pub fn circumradius(&self) -> f32 {
        self.half_extents().length()
    }

    /// The four corners in the world frame for a robot at `pose`.
    pub fn corners(&self, pose: &Pose) -> [Vec2; 4] {
        let h = self.half_extents();
        [
            Vec2::new(h.x, h.y),
            Vec2::new(-h.x, h.y),
            Vec2::new(-h.x, -h.y),
            Vec2::new(h.x, -h.y),
        ]
        .map(|c| pose.to_world(c))
    }
}

/// Everything about the robot body that the simulation needs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    pub footprint: Footprint,
    pub geometry: MecanumGeometry,
    pub limits: SpeedLimits,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn jacobian_matches_the_paper_layout() {
        let g = MecanumGeometry::default();
        let j = g.jacobian();
        let r = 0.076;
        let k = 0.56;
        assert!(close(j[0][0], 1.0 / r, 1e-6));
        assert!(close(j[0][1], -1.0 / r, 1e-6));
        assert!(close(j[0][2], -k / r, 1e-6));
        assert!(close(j[3][2], k / r, 1e-6));
    }

    #[test]
    fn pure_forward_motion_spins_all_wheels_equally() {
        let g = MecanumGeometry::default();
        let w = g.inverse(BodyTwist::new(1.0, 0.0, 0.0));
        for s in w.0 {
            assert!(close(s, 1.0 / 0.076, 1e-6));
        }
    }

    #[test]
    fn strafing_left_counter_rotates_the_diagonals() {
        let g = MecanumGeometry::default();
        let w = g.inverse(BodyTwist::new(0.0, 1.0, 0.0)).0;
        assert!(w[0] < 0.0 && w[3] < 0.0 && w[1] > 0.0 && w[2] > 0.0);
    }

    #[test]
    fn saturation_scales_a_diagonal_full_speed_command() {
        let g = MecanumGeometry::default();
        let lim = SpeedLimits::default();
        let s = saturate(&g, &lim, BodyTwist::new(3.26, 3.26, 0.0));
        // Linear clamp to 3.26 m/s, then wheels: |vx|+|vy| = 4.61 m/s > 3.8 m/s rim.
        assert!(s.clamped);
        assert!(s.wheel_scale < 1.0);
        let peak = g.inverse(s.twist).max_abs();
        assert!(close(peak, 3.8 / 0.076, 1e-5));
        assert!(close(s.twist.vx, s.twist.vy, 1e-6));
    }

    #[test]
    fn a_command_within_limits_is_untouched() {
        let g = MecanumGeometry::default();
        let lim = SpeedLimits::default();
        let t = BodyTwist::new(1.0, -0.5, 0.3);
        let s = saturate(&g, &lim, t);
        assert_eq!(s.twist, t);
        assert_eq!(s.wheel_scale, 1.0);
        assert!(!s.clamped);
    }

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        for a in [-7.0, -PI, 0.0, PI, 3.5 * PI, 100.0] {
            let w = wrap_angle(a);
            assert!(w > -PI - 1e-6 && w <= PI + 1e-6, "{a} -> {w}");
            assert!(close(
                (a - w)
                    .rem_euclid(2.0 * PI)
                    .min(2.0 * PI - (a - w).rem_euclid(2.0 * PI)),
                0.0,
                1e-4
            ));
        }
    }

    #[test]
    fn quarter_turn_arc_ends_where_geometry_says() {
        // vx = 1 m/s, ω = π/2 rad/s for 1 s: a quarter circle of radius 2/π.
        let p = Pose::default().integrate(BodyTwist::new(1.0, 0.0, PI / 2.0), 1.0);
        let r = 2.0 / PI;
        assert!(close(p.x, r, 1e-5));
        assert!(close(p.y, r, 1e-5));
        assert!(close(p.theta, PI / 2.0, 1e-6));
    }

    #[test]
    fn footprint_corners_rotate_with_the_pose() {
        let f = Footprint::default();
        let c = f.corners(&Pose::new(1.0, 2.0, PI / 2.0));
        // Front-left corner (+0.383, +0.316) rotated by 90° → (−0.316, +0.383).
        assert!(close(c[0].x, 1.0 - 0.316, 1e-5));
        assert!(close(c[0].y, 2.0 + 0.383, 1e-5));
    }
}
