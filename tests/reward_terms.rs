//! Each reward term in a constructed situation has the sign and the magnitude its
//! equation gives (Eq. 4–12, Table 5).

mod common;

use common::*;
use glam::Vec2;
use omninav::env::{Env, OmniWheel, OmniWheelConfig, ScenarioSource, StepInfo};
use omninav::kinematics::Pose;
use omninav::world::{MoverSpec, Scenario};

const HALF_LENGTH: f32 = 0.383;

fn step_once(s: Scenario, action: [f32; 3]) -> StepInfo {
    let mut env = env_for(s);
    env.reset(Some(0)).unwrap();
    env.step(&action).unwrap().info
}

fn assert_close(got: f32, want: f32, what: &str) {
    assert!((got - want).abs() < 1e-4, "{what}: got {got}, want {want}");
}

#[test]
fn driving_straight_at_the_goal() {
    let info = step_once(scenario(Pose::default(), &[(10.0, 0.0)]), [1.0, 0.0, 0.0]);
    let t = info.terms;
    assert_close(
        t.attraction,
        0.326,
        "Eq. 4: ω_dist·(d_prev − d_now) at 3.26 m/s for 0.1 s",
    );
    assert_close(t.heading, 1.0, "Eq. 11 facing the goal");
    assert_close(t.smoothness, -0.05 * 3.26 * 3.26, "Eq. 12 from rest");
    assert_close(t.yaw, 0.0, "no yaw");
    assert_close(t.time, -0.5, "time cost");
    assert_close(t.repulsion, 0.0, "walls are 24 m away");
    assert_close(t.dynamic, 0.0, "no movers");
    assert_close(t.event, 0.0, "no event");
    let sum: f32 = t.values().iter().sum();
    assert_close(t.total(), sum, "total is the sum");
}

#[test]
fn driving_away_from_the_goal_is_penalised() {
    let info = step_once(
        scenario(Pose::new(0.0, 0.0, std::f32::consts::PI), &[(10.0, 0.0)]),
        [1.0, 0.0, 0.0],
    );
    assert_close(info.terms.attraction, -0.326, "moving away");
    assert_close(info.terms.heading, -1.0, "facing away");
}

#[test]
fn static_repulsion_in_each_zone() {
    // A disc of radius 1 ahead at clearance d from the footprint front; the robot stays.
    let cases = [
        (4.0, 0.0),
        (2.0, -4.0 * (1.0f32 - 2.0 / 3.5).powi(2)),
        (
            0.5,
            -4.0 * (1.0f32 - 0.5 / 3.5).powi(2) - 30.0 * 0.5f32.powi(3),
        ),
        (
            0.2,
            -4.0 * (1.0f32 - 0.2 / 3.5).powi(2) - 30.0 * 0.8f32.powi(3) - 150.0,
        ),
    ];
    for (d, want) in cases {
        let s = with_disc(
            scenario(Pose::default(), &[(-10.0, 0.0)]),
            HALF_LENGTH + d + 1.0,
            0.0,
            1.0,
        );
        let info = step_once(s, [0.0, 0.0, 0.0]);
        assert_close(info.clearance, d, "clearance");
        assert_close(info.terms.repulsion, want, &format!("Eq. 5–7 at d = {d}"));
        assert!(info.terms.repulsion <= 0.0);
    }
}

#[test]
fn dynamic_repulsion_penalises_approach_speed_above_the_limit() {
    let still = |x: f32| MoverSpec {
        start: Vec2::new(x, 0.0),
        end: Vec2::new(x, 0.0),
        radius: 1.0,
        speed: 0.0,
        phase: 0.0,
    };
    let s = with_mover(
        scenario(Pose::default(), &[(-10.0, 10.0)]),
        still(HALF_LENGTH + 1.0 + 3.0),
    );
    // Full speed toward it: v_proj = 3.26 m/s, limit 1.0 → −20·2.26.
    let toward = step_once(s.clone(), [1.0, 0.0, 0.0]);
    assert_close(
        toward.terms.dynamic,
        -20.0 * (3.26 - 1.0),
        "Eq. 10 approaching",
    );
    // Sideways: no approach component.
    let sideways = step_once(s.clone(), [0.0, 1.0, 0.0]);
    assert!(
        sideways.terms.dynamic.abs() < 0.5,
        "{}",
        sideways.terms.dynamic
    );
    // Slowly toward it: below the limit.
    let slow = step_once(s, [0.25, 0.0, 0.0]);
    assert_close(slow.terms.dynamic, 0.0, "0.815 m/s is under v_limit");
    // Out of the caution zone nothing counts, however fast.
    let far = with_mover(
        scenario(Pose::default(), &[(-10.0, 10.0)]),
        still(HALF_LENGTH + 1.0 + 6.0),
    );
    assert_close(
        step_once(far, [1.0, 0.0, 0.0]).terms.dynamic,
        0.0,
        "outside 3.5 m",
    );
}

#[test]
fn smoothness_and_yaw_follow_the_command_change() {
    let mut env = env_for(scenario(Pose::default(), &[(10.0, 10.0)]));
    env.reset(Some(0)).unwrap();
    env.step(&[1.0, 0.0, 0.0]).unwrap();
    let t = env.step(&[0.0, 1.0, 0.0]).unwrap().info.terms;
    assert_close(
        t.smoothness,
        -0.05 * 2.0 * 3.26 * 3.26,
        "Eq. 12 between steps",
    );
    // (0, 1.63 m/s, 2 rad/s) stays under the 3.8 m/s rim limit, so it is not scaled.
    let t = env.step(&[0.0, 0.5, 1.0]).unwrap().info.terms;
    assert_close(t.yaw, -0.01 * 4.0, "yaw damping at 2 rad/s");
    assert_close(
        t.smoothness,
        -0.05 * (1.63 * 1.63 + 4.0),
        "Δv_y = −1.63, Δω = 2",
    );
    // (0, 3.26, 2) would need 4.38 m/s at the rim: scaled by 3.8/4.38, ω with it.
    let info = env.step(&[0.0, 1.0, 1.0]).unwrap().info;
    assert_close(info.wheel_scale, 3.8 / 4.38, "one saturation factor");
    assert_close(
        info.terms.yaw,
        -0.01 * (2.0f32 * 3.8 / 4.38).powi(2),
        "yaw of the scaled command",
    );
}

#[test]
fn target_events_pay_intermediate_then_final() {
    let mut env = env_for(scenario(Pose::default(), &[(0.5, 0.0), (0.9, 0.3)]));
    env.reset(Some(0)).unwrap();
    let first = env.step(&[0.0, 0.0, 0.0]).unwrap();
    assert_eq!(first.info.events.target_reached, Some(0));
    assert_close(first.info.terms.event, 400.0, "intermediate target");
    assert!(!first.terminated);
    let second = env.step(&[0.0, 0.0, 0.0]).unwrap();
    assert_eq!(second.info.events.target_reached, Some(1));
    assert_close(second.info.terms.event, 1000.0, "final target");
    assert!(second.terminated && second.info.events.all_targets_reached);
}

#[test]
fn weights_come_from_the_config() {
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(scenario(
        Pose::default(),
        &[(10.0, 0.0)],
    )));
    cfg.reward.w_dist = 10.0;
    cfg.reward.time_cost = 2.0;
    let mut env = OmniWheel::new(cfg).unwrap();
    env.reset(Some(0)).unwrap();
    let t = env.step(&[1.0, 0.0, 0.0]).unwrap().info.terms;
    assert_close(t.attraction, 3.26, "ω_dist = 10");
    assert_close(t.time, -2.0, "time cost 2");
}
