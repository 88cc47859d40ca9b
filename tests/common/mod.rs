//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glam::Vec2;
use omninav::env::{Env, GoToGoal, OmniWheel, OmniWheelConfig, ScenarioSource, StepInfo};
use omninav::kinematics::Pose;
use omninav::world::{Bounds, MoverSpec, Scenario, ShapeSpec};

/// A fixed scenario on a 50 × 50 m map centred on the origin.
pub fn scenario(start: Pose, targets: &[(f32, f32)]) -> Scenario {
    Scenario {
        name: "test".into(),
        bounds: Bounds::centred(50.0, 50.0),
        start,
        targets: targets.iter().map(|(x, y)| Vec2::new(*x, *y)).collect(),
        static_obstacles: vec![],
        moving_obstacles: vec![],
    }
}

pub fn with_disc(mut s: Scenario, x: f32, y: f32, r: f32) -> Scenario {
    s.static_obstacles.push(ShapeSpec::Disc {
        center: Vec2::new(x, y),
        radius: r,
    });
    s
}

pub fn with_mover(mut s: Scenario, m: MoverSpec) -> Scenario {
    s.moving_obstacles.push(m);
    s
}

pub fn env_for(s: Scenario) -> OmniWheel {
    OmniWheel::new(OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s))).unwrap()
}

/// Runs the scripted controller until the episode ends; returns every step's info.
pub fn drive_to_goal(env: &mut OmniWheel, seed: u64) -> Vec<(StepInfo, bool, bool)> {
    let ctl = GoToGoal::new(env.config().robot.limits);
    let (mut obs, _) = env.reset(Some(seed)).unwrap();
    let mut out = Vec::new();
    loop {
        let s = env.step(&ctl.action(&obs)).unwrap();
        out.push((s.info, s.terminated, s.truncated));
        if s.terminated || s.truncated {
            return out;
        }
        obs = s.observation;
    }
}

/// Steps `a` and `b` (one restored from the other's snapshot) with `act(t)` for `steps`,
/// `t` from `from`, until an episode ends; their observations and rewards must be equal.
pub fn assert_same_future(
    a: &mut OmniWheel,
    b: &mut OmniWheel,
    act: impl Fn(usize) -> [f32; 3],
    steps: std::ops::Range<usize>,
) {
    for t in steps {
        let (sa, sb) = (a.step(&act(t)).unwrap(), b.step(&act(t)).unwrap());
        assert_eq!(sa.observation, sb.observation, "step {t}");
        assert_eq!(sa.reward, sb.reward, "step {t}");
        if sa.terminated || sa.truncated {
            break;
        }
    }
}
