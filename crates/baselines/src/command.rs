//! What the potential field and the path follower share: a world-frame velocity and a
//! heading to face turned into the omnidirectional body twist that realises them.

use glam::Vec2;
use omninav_kinematics::BodyTwist;
use omninav_kinematics::Pose;

/// A world-frame velocity `v` and a desired heading turned into a body twist: the
/// translation goes where `v` points, the yaw turns toward `face` with gain `k`.
pub(crate) fn omni_command(pose: &Pose, v: Vec2, face: Vec2, k: f32, omega_max: f32) -> BodyTwist {
    let local = omninav_kinematics::world_to_body(pose.theta, v);
    let want = face.y.atan2(face.x);
    let err = omninav_kinematics::wrap_angle(want - pose.theta);
    let omega = if face.length_squared() > 1e-9 {
        (k * err).clamp(-omega_max, omega_max)
    } else {
        0.0
    };
    BodyTwist::new(local.x, local.y, omega)
}
