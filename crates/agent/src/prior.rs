//! A fixed controller a policy's action is added to (residual policy learning: Silver et
//! al. 2018, Johannink et al. 2019), for issue 31's navigator.
//!
//! With a prior the network's Gaussian is over a *correction*: the environment receives
//! `action + prior(observation)`. PPO's ratios, log-probabilities and entropy stay those
//! of the Gaussian, since the prior is a deterministic function of the observation and
//! so part of the environment as the policy sees it. What changes is where exploration
//! starts: a network whose head is initialised near zero drives the prior's way from its
//! first rollout, and standing still must be learned against it.
//!
//! The navigator needs it because its goal features point at a waypoint of the global
//! path: heading straight for that waypoint at about 1 m/s, blind to the LiDAR, finishes
//! 40 of 40 episodes of walls with doorways (`tests/guidance.rs`), while a policy trained
//! from scratch backs off the wall and stands (0 of 50). The prior reads only the
//! observation's two goal features, so a prior-driven policy stays a function of its
//! observation, as every policy here.
//!
//! The prior lives with the policy (its config is part of the checkpoint), not with the
//! environment: the harness drives classical planners through the same environment, and
//! they must not be pushed.

use omninav_env::ObservationLayout;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// The fixed part of a policy's action. `None` (the default and the paper's) adds nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ActionPrior {
    #[default]
    None,
    /// Translate toward the point the goal features give (the target, or the waypoint of
    /// a guided environment) at `speed` (normalised, a fraction of the linear limit), and
    /// turn toward it at `turn` × its bearing / π (normalised).
    GoalFollow { speed: f32, turn: f32 },
}

impl ActionPrior {
    pub fn is_none(&self) -> bool {
        *self == ActionPrior::None
    }

    pub fn validate(&self) -> Result<(), String> {
        match *self {
            ActionPrior::None => Ok(()),
            ActionPrior::GoalFollow { speed, turn } => {
                for (name, v) in [("speed", speed), ("turn", turn)] {
                    if !(0.0..=1.0).contains(&v) {
                        return Err(format!("{name} must lie in [0, 1], got {v}"));
                    }
                }
                Ok(())
            }
        }
    }

    /// The prior's action (normalised) for the environment's observation of one step
    /// (raw; for a frame stack, the newest frame: the last `frame` values).
    pub fn action(&self, observation: &[f32], frame: usize) -> [f32; 3] {
        match *self {
            ActionPrior::None => [0.0; 3],
            ActionPrior::GoalFollow { speed, turn } => {
                let now = &observation[observation.len() - frame..];
                let phi = now[ObservationLayout::GOAL_BEARING] * PI;
                [
                    speed * phi.cos(),
                    speed * phi.sin(),
                    turn * now[ObservationLayout::GOAL_BEARING],
                ]
            }
        }
    }

    /// Adds the prior to `actions`, `n` rows of `dim` actions for `n` rows of
    /// observations (each `observations.len() / n` long, of which the newest `frame`).
    pub fn add(&self, observations: &[f32], n: usize, frame: usize, actions: &mut [f32]) {
        if self.is_none() || n == 0 {
            return;
        }
        let (d, a) = (observations.len() / n, actions.len() / n);
        for i in 0..n {
            let p = self.action(&observations[i * d..(i + 1) * d], frame);
            for (x, q) in actions[i * a..(i + 1) * a].iter_mut().zip(p) {
                *x += q;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(bearing: f32) -> Vec<f32> {
        let mut o = vec![0.5; 41];
        o[ObservationLayout::GOAL_BEARING] = bearing;
        o
    }

    #[test]
    fn none_adds_nothing() {
        let mut a = vec![0.1, -0.2, 0.3];
        ActionPrior::None.add(&obs(0.25), 1, 41, &mut a);
        assert_eq!(a, vec![0.1, -0.2, 0.3]);
    }

    #[test]
    fn goal_follow_drives_toward_the_goal_bearing() {
        let p = ActionPrior::GoalFollow {
            speed: 0.4,
            turn: 0.5,
        };
        // Bearing π/2 (left): straight sideways, turning left.
        let a = p.action(&obs(0.5), 41);
        assert!(a[0].abs() < 1e-6 && (a[1] - 0.4).abs() < 1e-6, "{a:?}");
        assert!((a[2] - 0.25).abs() < 1e-6);
        // Dead ahead: forward only.
        assert_eq!(p.action(&obs(0.0), 41), [0.4, 0.0, 0.0]);
        // Two rows: each gets its own.
        let mut rows = [obs(0.0), obs(1.0)].concat();
        rows.truncate(82);
        let mut acts = vec![0.0; 6];
        p.add(&rows, 2, 41, &mut acts);
        assert!((acts[0] - 0.4).abs() < 1e-6 && (acts[3] + 0.4).abs() < 1e-6);
    }

    #[test]
    fn a_frame_stack_reads_the_newest_frame() {
        let p = ActionPrior::GoalFollow {
            speed: 1.0,
            turn: 0.0,
        };
        let stacked = [obs(0.5), obs(0.0)].concat();
        assert_eq!(p.action(&stacked, 41), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn a_training_config_reads_the_prior_and_names_a_bad_one() {
        use crate::config::TrainConfig;
        let dir = tempfile::tempdir().unwrap();
        let load = |text: &str| {
            let path = dir.path().join("train.ron");
            std::fs::write(&path, text).unwrap();
            TrainConfig::load(&path).map_err(|e| e.to_string())
        };
        let ok = load("(policy: (prior: GoalFollow(speed: 0.4, turn: 0.0)))").unwrap();
        assert_eq!(
            ok.policy.prior,
            ActionPrior::GoalFollow {
                speed: 0.4,
                turn: 0.0
            }
        );
        assert!(load("()").unwrap().policy.prior.is_none());
        let misspelt = load("(policy: (prior: GoalFollow(speed: 0.4, trun: 0.0)))").unwrap_err();
        assert!(misspelt.contains("trun"), "{misspelt}");
        let fast = load("(policy: (prior: GoalFollow(speed: 1.5, turn: 0.0)))").unwrap_err();
        assert!(
            fast.contains("policy.prior") && fast.contains("speed"),
            "{fast}"
        );
    }

    #[test]
    fn out_of_range_parameters_are_refused() {
        let bad = ActionPrior::GoalFollow {
            speed: 1.5,
            turn: 0.0,
        };
        assert!(bad.validate().unwrap_err().contains("speed"));
        assert!(ActionPrior::None.validate().is_ok());
    }
}
