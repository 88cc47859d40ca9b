//! The realism filters seen through the environment: first-order lag, μg limit, slip.

mod common;

use common::*;
use omninav::env::{Env, LagModel, OmniWheel, OmniWheelConfig, RealismConfig, ScenarioSource};
use omninav::kinematics::Pose;

fn env_with(realism: RealismConfig) -> OmniWheel {
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(scenario(
        Pose::default(),
        &[(20.0, 0.0)],
    )));
    cfg.realism = realism;
    OmniWheel::new(cfg).unwrap()
}

#[test]
fn a_step_command_gives_the_first_order_lag() {
    let tau = 0.3;
    let mut env = env_with(RealismConfig {
        enabled: true,
        tau_linear: tau,
        tau_angular: tau,
        mu: 10.0, // grip never binds: a pure lag
        ..Default::default()
    });
    env.reset(Some(0)).unwrap();
    for k in 1..=20 {
        let info = env.step(&[0.5, 0.0, 0.5]).unwrap().info;
        let expect = 1.0 - (-(k as f32) * 0.1 / tau).exp();
        assert!(
            (info.velocity.vx - 1.63 * expect).abs() < 1e-4,
            "step {k}: vx {}",
            info.velocity.vx
        );
        assert!((info.velocity.omega - 1.0 * expect).abs() < 1e-4);
        assert!(
            (info.command.vx - 1.63).abs() < 1e-5,
            "the command itself is not lagged"
        );
        assert_eq!(info.slip, 0.0);
    }
}

#[test]
fn translational_acceleration_is_capped_at_mu_g() {
    let mu = 0.7;
    let mut env = env_with(RealismConfig {
        enabled: true,
        mu,
        slip_sigma: [0.0; 3],
        ..Default::default()
    });
    env.reset(Some(0)).unwrap();
    let a_max = mu * 9.81;
    let mut v_prev = 0.0;
    let mut limited_steps = 0;
    for _ in 0..10 {
        let info = env.step(&[1.0, 0.0, 0.0]).unwrap().info;
        let dv = info.velocity.vx - v_prev;
        assert!(dv <= a_max * 0.1 + 1e-4, "Δv {dv} exceeds μg·dt");
        if (dv - a_max * 0.1).abs() < 1e-4 {
            limited_steps += 1;
            assert!(info.slip > 0.0);
        }
        v_prev = info.velocity.vx;
    }
    // From rest to 3.26 m/s at 0.687 m/s per step: the first steps are friction-bound.
    assert!(limited_steps >= 3, "{limited_steps}");
    assert!(v_prev > 3.0);
}

#[test]
fn slip_noise_has_the_spread_of_eq_26() {
    let realism = RealismConfig {
        enabled: true,
        ..Default::default()
    };
    let mut env = env_with(realism);
    // One step from rest toward 3.26 m/s: a_des = 3.26·(1 − e^{−1})/0.1, S = 1 − μg/|a_des|.
    let a_des = 3.26 * (1.0 - (-1.0f32).exp()) / 0.1;
    let s = 1.0 - 0.7 * 9.81 / a_des;
    let n = 4000;
    let mut ys = Vec::with_capacity(n);
    env.reset(Some(9)).unwrap();
    for _ in 0..n {
        let info = env.step(&[1.0, 0.0, 0.0]).unwrap().info;
        assert!((info.slip - s).abs() < 1e-4);
        ys.push(info.velocity.vy as f64);
        env.reset(None).unwrap();
    }
    let mean = ys.iter().sum::<f64>() / n as f64;
    let sd = (ys.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let want = 0.3 * (s as f64).sqrt();
    assert!(mean.abs() < 0.02, "mean {mean}");
    assert!((sd - want).abs() < 0.05 * want, "sd {sd} vs {want}");
}

#[test]
fn euler_lag_is_available_and_differs() {
    let mut env = env_with(RealismConfig {
        enabled: true,
        mu: 10.0,
        tau_linear: 0.2,
        lag: LagModel::Euler,
        ..Default::default()
    });
    env.reset(Some(0)).unwrap();
    let info = env.step(&[0.5, 0.0, 0.0]).unwrap().info;
    assert!((info.velocity.vx - 1.63 * 0.5).abs() < 1e-5);
}
