//! A trained policy as a controller: the mean action (default) or a seeded sample of the
//! policy's Gaussian, observation normaliser frozen, hidden state reset at each episode
//! start.
//!
//! It acts through the training engine's forward pass ([`crate::host`]), the code that
//! produced the rollouts the policy was trained on, and a few times faster than burn's
//! per-op path at batch 1.

use crate::checkpoint::{CheckpointState, MODEL_FILE, TrainError, read_state};
use crate::config::PolicyConfig;
use crate::host::HostNet;
use crate::normalize::ObsNormalizer;
use crate::policy::{ActorCritic, BuildPolicy};
use crate::prior::ActionPrior;
use burn::tensor::Device;
use omninav_env::FrameHistory;
use omninav_kinematics::SpeedLimits;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How a trained policy turns its Gaussian into a command when it is scored.
///
/// PPO trains a stochastic policy; the paper does not say which of the two it scored.
/// `Mean` is the usual deterministic protocol. `Sampled` draws `mean + σ·z` as in
/// training, from a generator seeded by the episode's seed alone, so a sampled score is
/// as reproducible as a mean one and does not depend on threads or episode order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ActionMode {
    /// The Gaussian's mean (deterministic).
    #[default]
    Mean,
    /// A sample of the Gaussian, seeded per episode.
    Sampled,
}

impl ActionMode {
    /// `"mean action"` or `"sampled actions"`, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            ActionMode::Mean => "mean action",
            ActionMode::Sampled => "sampled actions",
        }
    }
}

/// The stream of `derive_seed(episode seed, ·)` that sampled actions draw from: apart from
/// the environment's own streams, so sampling never changes the scenario.
const SAMPLING_STREAM: u64 = 0x5A3F_1E00;

pub struct PolicyController<P: ActorCritic> {
    model: P,
    net: HostNet,
    params: Vec<f32>,
    obs_norm: ObsNormalizer,
    /// The recurrent state `[1, H]` (empty for an MLP).
    hidden: Vec<f32>,
    /// Linear and angular limits, to turn normalised actions into a body twist when
    /// driven by the harness.
    limits: SpeedLimits,
    name: String,
    actions: ActionMode,
    rng: ChaCha8Rng,
    /// The last observations, for a policy trained on a frame stack; `fresh` until the
    /// episode's first observation fills it.
    frames: Option<FrameHistory>,
    fresh: bool,
    /// Added to the network's action, as in training.
    prior: ActionPrior,
}

impl<P: ActorCritic> PolicyController<P> {
    /// `model` on the plain (non-autodiff) device it was built on.
    pub fn new(model: P, obs_norm: ObsNormalizer, _device: Device) -> Self {
        let net = model.host_net();
        let params = model.host_params();
        let hidden = vec![0.0; net.hidden()];
        Self {
            model,
            net,
            params,
            obs_norm,
            hidden,
            limits: SpeedLimits::default(),
            name: "PPO policy".into(),
            actions: ActionMode::Mean,
            rng: ChaCha8Rng::seed_from_u64(0),
            frames: None,
            fresh: true,
            prior: ActionPrior::None,
        }
    }

    /// Acts on the last `k` observations stacked, as a policy trained with
    /// `policy.frame_stack = k` (the environment's own observations, `1/k` of the
    /// network's input). `k = 1` is the plain policy.
    pub fn with_frame_stack(mut self, k: usize) -> Self {
        self.frames = (k > 1).then(|| FrameHistory::new(k, self.net.obs_dim() / k));
        self
    }

    /// Adds `prior` to every action, as a policy trained with `policy.prior` (the
    /// checkpoint's config sets it when loaded).
    pub fn with_prior(mut self, prior: ActionPrior) -> Self {
        self.prior = prior;
        self
    }

    /// Scores with `mode` instead of the mean action.
    pub fn with_actions(mut self, mode: ActionMode) -> Self {
        self.actions = mode;
        self
    }

    pub fn actions(&self) -> ActionMode {
        self.actions
    }

    /// Re-seeds the generator of sampled actions (the harness does it at each episode
    /// start from the episode's seed).
    pub fn seed_sampling(&mut self, episode_seed: u64) {
        self.rng =
            ChaCha8Rng::seed_from_u64(omninav_env::derive_seed(episode_seed, SAMPLING_STREAM));
    }

    /// The policy's action σ (in normalised action units), one per action dimension.
    pub fn action_std(&self) -> Vec<f32> {
        self.params[self.net.log_std_range()]
            .iter()
            .map(|s| s.exp())
            .collect()
    }

    /// Names the controller in evaluation summaries.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Call at the start of every episode.
    pub fn reset(&mut self) {
        self.hidden.fill(0.0);
        self.fresh = true;
    }

    /// The action for one observation (raw, as the environment gives it): the mean, or a
    /// sample when scoring with [`ActionMode::Sampled`]; plus the prior's action when the
    /// policy has one.
    pub fn act(&mut self, observation: &[f32]) -> Vec<f32> {
        let mut obs = match &mut self.frames {
            Some(h) => {
                // As in training: an episode's first observation fills every slot.
                if self.fresh {
                    h.reset(observation);
                } else {
                    h.push(observation);
                }
                h.stacked().to_vec()
            }
            None => observation.to_vec(),
        };
        self.fresh = false;
        self.obs_norm.normalize(&mut obs);
        assert_eq!(
            obs.len(),
            self.net.obs_dim(),
            "observation of {} values for a policy trained on {}",
            obs.len(),
            self.net.obs_dim()
        );
        let a = self.net.act_dim();
        let mut mean = vec![0.0f32; a];
        let mut value = [0.0f32];
        self.net.step(
            &self.params,
            &obs,
            &mut self.hidden,
            1,
            &mut mean,
            &mut value,
        );
        if self.actions == ActionMode::Sampled {
            // The training rollout's draw: one standard normal per dimension, in order.
            let log_std = &self.params[self.net.log_std_range()];
            for (m, s) in mean.iter_mut().zip(log_std) {
                let z: f32 = StandardNormal.sample(&mut self.rng);
                *m += s.exp() * z;
            }
        }
        let frame = observation.len();
        self.prior.add(observation, 1, frame, &mut mean);
        mean
    }

    pub fn model(&self) -> &P {
        &self.model
    }

    /// What the policy computes, as data: the engine's network, its flat parameters (in
    /// the network's [`crate::host::Layout`]) and the frozen observation normaliser. An
    /// exporter writes the same arithmetic from these.
    pub fn host(&self) -> HostView<'_> {
        HostView {
            net: &self.net,
            params: &self.params,
            obs_norm: &self.obs_norm,
        }
    }
}

/// A trained policy's arithmetic, borrowed from its controller ([`PolicyController::host`]).
#[derive(Clone, Copy, Debug)]
pub struct HostView<'a> {
    pub net: &'a HostNet,
    pub params: &'a [f32],
    pub obs_norm: &'a ObsNormalizer,
}

impl<P: BuildPolicy> PolicyController<P> {
    /// Loads the policy of a checkpoint folder written by `Trainer::save`; `obs_dim` is the
    /// environment's observation length (a frame-stacked network takes `frame_stack` of them).
    pub fn load(
        dir: &Path,
        obs_dim: usize,
        act_dim: usize,
        device: Device,
    ) -> Result<Self, TrainError> {
        Self::from_checkpoint(dir, read_state(dir)?, obs_dim, act_dim, device)
    }

    /// [`PolicyController::load`] with the folder's state already read.
    pub(crate) fn from_checkpoint(
        dir: &Path,
        state: CheckpointState,
        obs_dim: usize,
        act_dim: usize,
        device: Device,
    ) -> Result<Self, TrainError> {
        let policy: &PolicyConfig = &state.config.policy;
        let model_path = dir.join(MODEL_FILE);
        let model = P::build(policy, obs_dim * policy.frame_stack, act_dim, 0, &device)
            .try_load_file(&model_path)
            .map_err(|e| TrainError::Checkpoint {
                path: model_path.clone(),
                message: e.to_string(),
            })?;
        Ok(Self::new(model, state.obs_norm, device)
            .with_frame_stack(policy.frame_stack)
            .with_prior(policy.prior))
    }
}

/// The harness drives a policy like any planner: it sees the observation vector of the
/// percept and answers with its mean action scaled to the limits.
impl<P: ActorCritic> omninav_env::harness::Controller for PolicyController<P> {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self, brief: &omninav_env::harness::EpisodeBrief) -> Result<(), String> {
        self.limits = brief.limits;
        PolicyController::reset(self);
        self.seed_sampling(brief.seed);
        Ok(())
    }

    fn act(&mut self, percept: &omninav_env::harness::Percept) -> omninav_kinematics::BodyTwist {
        twist_of(
            &PolicyController::act(self, percept.observation),
            self.limits,
        )
    }
}

/// An action (normalised units) as the body twist the harness applies: each component
/// clipped to [−1, 1], as the environment clips actions, so the twist means the same,
/// and scaled to the limits. Every policy controller (and an exported policy's) answers
/// through it.
pub fn twist_of(a: &[f32], limits: SpeedLimits) -> omninav_kinematics::BodyTwist {
    let (lin, ang) = (limits.linear, limits.angular);
    let c = |x: f32| x.clamp(-1.0, 1.0);
    omninav_kinematics::BodyTwist::new(c(a[0]) * lin, c(a[1]) * lin, c(a[2]) * ang)
}
