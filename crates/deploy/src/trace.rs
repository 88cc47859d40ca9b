//! The engine's own rollout of a policy, written down so that any runtime can be held
//! against it: every observation the policy saw on seeded harness episodes and the
//! action mean the engine answered. A runtime fed the same observations, with its state
//! zeroed at each episode's first step, must answer the same actions.

use crate::runtime::OnnxPolicy;
use omninav_agent::AnyController;
use omninav_agent::controller::twist_of;
use omninav_env::harness::{Controller, EpisodeBrief, EpisodeRecord, Percept, evaluate};
use omninav_env::{EnvError, OmniWheelConfig};
use omninav_kinematics::{BodyTwist, SpeedLimits};
use serde::{Deserialize, Serialize};

/// One episode's observations and actions, step by step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceEpisode {
    pub seed: u64,
    pub obs: Vec<Vec<f32>>,
    pub actions: Vec<Vec<f32>>,
    pub record: EpisodeRecord,
}

/// Whole episodes of seeds `first_seed, first_seed + 1, …` until at least `steps` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// The policy's [`crate::Contract::model_hash`].
    pub model_hash: String,
    pub env: String,
    pub episodes: Vec<TraceEpisode>,
}

impl Trace {
    pub fn steps(&self) -> usize {
        self.episodes.iter().map(|e| e.obs.len()).sum()
    }

    /// The largest |engine − runtime| over every action component, the runtime's state
    /// zeroed at each episode's first step and carried otherwise.
    pub fn max_difference(&self, onnx: &mut OnnxPolicy) -> f32 {
        let mut worst = 0.0f32;
        for e in &self.episodes {
            onnx.reset();
            for (obs, want) in e.obs.iter().zip(&e.actions) {
                let got = onnx.step(obs).actions;
                for (g, w) in got.iter().zip(want) {
                    worst = worst.max((g - w).abs());
                }
            }
        }
        worst
    }

    /// Rolls `policy` (its mean action) out on `env`'s harness episodes.
    pub fn record(
        policy: AnyController,
        env: &OmniWheelConfig,
        env_name: &str,
        model_hash: &str,
        first_seed: u64,
        steps: usize,
    ) -> Result<Self, EnvError> {
        let mut rec = Recorder {
            policy: policy.with_actions(omninav_agent::ActionMode::Mean),
            limits: SpeedLimits::default(),
            obs: vec![],
            actions: vec![],
        };
        let mut episodes = Vec::new();
        let mut total = 0;
        let mut seed = first_seed;
        while total < steps {
            let e = evaluate(&mut rec, env, &[seed], false)?;
            let record = e.records.into_iter().next().expect("one seed, one record");
            total += rec.obs.len();
            episodes.push(TraceEpisode {
                seed,
                obs: std::mem::take(&mut rec.obs),
                actions: std::mem::take(&mut rec.actions),
                record,
            });
            seed += 1;
        }
        Ok(Self {
            model_hash: model_hash.into(),
            env: env_name.into(),
            episodes,
        })
    }
}

/// The checkpoint's controller, noting what it saw and answered.
struct Recorder {
    policy: AnyController,
    limits: SpeedLimits,
    obs: Vec<Vec<f32>>,
    actions: Vec<Vec<f32>>,
}

impl Controller for Recorder {
    fn name(&self) -> String {
        Controller::name(&self.policy)
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.limits = brief.limits;
        Controller::reset(&mut self.policy, brief)
    }

    fn act(&mut self, percept: &Percept) -> BodyTwist {
        let a = self.policy.act(percept.observation);
        self.obs.push(percept.observation.to_vec());
        let twist = twist_of(&a, self.limits);
        self.actions.push(a);
        twist
    }
}
