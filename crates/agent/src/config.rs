//! Agent configuration: the policy architecture, PPO's hyper-parameters (Table 4 and
//! SPEC §7), and the training run. All RON, all with the paper's defaults.

use crate::prior::ActionPrior;
use omninav_env::config::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which actor-critic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PolicyKind {
    /// Separate actor and critic MLPs (the paper's PPO).
    Mlp,
    /// One shared GRU feeding actor and critic heads (the paper's PPO-GRU, Fig. 8).
    Gru,
    /// One shared LSTM feeding actor and critic heads (issue 16's PPO-LSTM, not in the
    /// paper): the GRU's architecture with the other cell.
    Lstm,
}

/// Hidden-layer activation of the MLPs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Activation {
    Tanh,
    Relu,
}

/// The network. Defaults: the paper's sizes (3 × 512 MLPs; GRU hidden 512; the LSTM
/// ours at the GRU's size), tanh,
/// orthogonal init with CleanRL's gains (√2 body, 0.01 policy head, 1.0 value head),
/// state-independent log-σ starting at 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PolicyConfig {
    pub kind: PolicyKind,
    /// MLP hidden layer widths (each of actor and critic).
    pub mlp_hidden: Vec<usize>,
    /// GRU hidden size.
    pub gru_hidden: usize,
    /// LSTM hidden size (its state holds `h` and `c`, twice this many values).
    pub lstm_hidden: usize,
    pub activation: Activation,
    pub body_gain: f64,
    pub policy_head_gain: f64,
    pub value_head_gain: f64,
    pub initial_log_std: f32,
    /// The policy sees its last `frame_stack` observations, oldest first (1: only the
    /// current one, as the paper's policies). With an MLP, issue 16's frame-stack baseline.
    pub frame_stack: usize,
    /// A fixed controller the action is added to ([`ActionPrior`], issue 31); none by
    /// default. Left out of the serialised form when none, so every existing config (and
    /// the fingerprint of every shipped policy) reads and writes as before.
    #[serde(skip_serializing_if = "ActionPrior::is_none")]
    pub prior: ActionPrior,
}

impl Default for PolicyConfig {
    fn default() -> Self {
        Self {
            kind: PolicyKind::Gru,
            mlp_hidden: vec![512, 512, 512],
            gru_hidden: 512,
            lstm_hidden: 512,
            activation: Activation::Tanh,
            body_gain: std::f64::consts::SQRT_2,
            policy_head_gain: 0.01,
            value_head_gain: 1.0,
            initial_log_std: 0.0,
            frame_stack: 1,
            prior: ActionPrior::None,
        }
    }
}

impl PolicyConfig {
    /// Whether the policy has no memory: an MLP that sees the current observation only
    /// (no recurrent state, no frame stack).
    pub fn is_memoryless(&self) -> bool {
        self.kind == PolicyKind::Mlp && self.frame_stack <= 1
    }

    /// The policy's name in reports: `PPO`, `PPO-GRU` or `PPO-LSTM`, with `-stack<k>` for a
    /// frame stack of `k > 1`.
    pub fn label(&self) -> String {
        let base = match self.kind {
            PolicyKind::Mlp => "PPO",
            PolicyKind::Gru => "PPO-GRU",
            PolicyKind::Lstm => "PPO-LSTM",
        };
        match self.frame_stack {
            1 => base.to_string(),
            k => format!("{base}-stack{k}"),
        }
    }
}

/// PPO. Defaults: Table 4 (lr 1e-4 actor / 2e-4 critic, 4096 steps per update from 20
/// envs, batch 2048, γ 0.99, λ 0.95, ε 0.1, c2 0.01) and SPEC §7's decisions (c1 0.5,
/// 10 epochs, global grad-norm clip 0.5, Adam ε 1e-5).
///
/// The learning rates apply by parameter: the critic head (and, for the MLP, the whole
/// critic network) uses `critic_lr`; everything else — the actor network or the shared
/// GRU, the actor head and log-σ — uses `actor_lr`. The shared GRU thus moves at the
/// actor's rate while receiving the gradients of the whole loss (our decision).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    pub actor_lr: f64,
    pub critic_lr: f64,
    pub num_envs: usize,
    /// Transitions per update (split evenly over the envs, rounded up).
    pub steps_per_update: usize,
    /// Transitions per minibatch; for the GRU, whole env sequences are grouped to about
    /// this many.
    pub minibatch_size: usize,
    pub epochs: usize,
    pub gamma: f32,
    pub gae_lambda: f32,
    pub clip_epsilon: f32,
    /// c1, value-loss weight (Eq. 19).
    pub value_coef: f32,
    /// c2, entropy bonus weight (Eq. 19).
    pub entropy_coef: f32,
    pub max_grad_norm: f32,
    pub adam_epsilon: f32,
    /// Stop an update's epochs once the approximate KL exceeds this.
    pub target_kl: Option<f32>,
    /// Linearly anneal both learning rates to 0 over the run.
    pub anneal_lr: bool,
    pub normalize_observations: bool,
    /// Divide rewards by the running std of the discounted return (SPEC §9: required).
    pub scale_rewards: bool,
    /// Clip for normalised observations and scaled rewards.
    pub clip_normalized: f32,
    /// How many pieces each minibatch (and each rollout step) is cut into, computed in
    /// parallel and summed in a fixed order. Results depend on this number, never on the
    /// thread count; more shards than cores buys nothing.
    pub shards: usize,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            actor_lr: 1e-4,
            critic_lr: 2e-4,
            num_envs: 20,
            steps_per_update: 4096,
            minibatch_size: 2048,
            epochs: 10,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_epsilon: 0.1,
            value_coef: 0.5,
            entropy_coef: 0.01,
            max_grad_norm: 0.5,
            adam_epsilon: 1e-5,
            target_kl: None,
            anneal_lr: false,
            normalize_observations: true,
            scale_rewards: true,
            clip_normalized: 10.0,
            shards: 2,
        }
    }
}

impl PpoConfig {
    /// Steps each env takes per rollout.
    pub fn rollout_len(&self) -> usize {
        self.steps_per_update.div_ceil(self.num_envs)
    }

    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let pos = |name: &str, v: f64| positive(file, name, v);
        pos("actor_lr", self.actor_lr)?;
        pos("critic_lr", self.critic_lr)?;
        pos("clip_epsilon", self.clip_epsilon as f64)?;
        pos("max_grad_norm", self.max_grad_norm as f64)?;
        pos("adam_epsilon", self.adam_epsilon as f64)?;
        pos("clip_normalized", self.clip_normalized as f64)?;
        for (name, v) in [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::invalid(
                    file,
                    name,
                    format!("must lie in [0, 1], got {v}"),
                ));
            }
        }
        not_negative(file, "value_coef", self.value_coef)?;
        not_negative(file, "entropy_coef", self.entropy_coef)?;
        at_least_one(
            file,
            "",
            &[
                ("num_envs", self.num_envs),
                ("steps_per_update", self.steps_per_update),
                ("minibatch_size", self.minibatch_size),
                ("epochs", self.epochs),
                ("shards", self.shards),
            ],
        )
    }
}

/// Fails with a field-named error unless `v` is finite and positive.
fn positive<T: Copy + Into<f64> + std::fmt::Display>(
    file: &Path,
    field: &str,
    v: T,
) -> Result<(), ConfigError> {
    let x: f64 = v.into();
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            file,
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
}

/// Fails with a field-named error unless `v` is finite and not negative.
fn not_negative<T: Copy + Into<f64> + std::fmt::Display>(
    file: &Path,
    field: &str,
    v: T,
) -> Result<(), ConfigError> {
    let x: f64 = v.into();
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            file,
            field,
            format!("must be finite and not negative, got {v}"),
        ))
    }
}

/// The first of `fields` (named `prefix` + name) that is 0, as the error.
fn at_least_one(file: &Path, prefix: &str, fields: &[(&str, usize)]) -> Result<(), ConfigError> {
    match fields.iter().find(|(_, v)| *v == 0) {
        Some((name, _)) => Err(ConfigError::invalid(
            file,
            format!("{prefix}{name}"),
            "must be at least 1",
        )),
        None => Ok(()),
    }
}

/// Cloning a teacher before PPO. Not in the paper; off unless a config names it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImitationConfig {
    /// The teacher, by the name `cargo xtask evaluate --planner` takes (`mppi`, `dwa`, …),
    /// driven with its shipped parameters (`configs/baselines/<name>.ron`).
    pub teacher: String,
    /// Demonstration episodes, seeds `seed..seed + episodes` of the training environment.
    pub episodes: usize,
    pub seed: u64,
    /// Keep only the teacher's successful episodes.
    pub successes_only: bool,
    /// Noise injected into the commands the teacher's demonstrations execute: Gaussian,
    /// this standard deviation per action dimension (normalised units), drawn afresh each
    /// step from a stream of the episode's seed; the label stays the teacher's clean
    /// command (DART, Laskey et al. 2017). 0 (the default): none. Why: without it the
    /// commands of a smooth teacher are nearly its current velocity, which the observation
    /// holds, and a clone learns to copy its own velocity (the "copycat" of de Haan et al.
    /// 2019); see docs/AGENT.md.
    pub noise: f32,
    /// Passes over the demonstrations.
    pub epochs: usize,
    /// Steps per window in the loss, and the steps replayed before each from the stored
    /// state (recurrent only).
    pub sequence_len: usize,
    pub burn_in: usize,
    /// Windows per minibatch.
    pub minibatch_sequences: usize,
    /// Adam's learning rate for the cloning (every parameter).
    pub lr: f64,
    /// DAgger rounds after the first cloning (Ross et al. 2011): the clone drives
    /// `dagger_episodes` new episodes (seeds after the demonstrations'), the teacher labels
    /// every step it sees, and the clone is fitted again for `dagger_epochs` on everything
    /// gathered so far. 0 (the default): plain behaviour cloning.
    pub dagger_rounds: usize,
    pub dagger_episodes: usize,
    pub dagger_epochs: usize,
    /// DAgger episodes are cut after this many steps (none: the environment's limit): a
    /// clone that has lost its way teaches little after its first minutes.
    pub dagger_max_steps: Option<u32>,
    /// DAgger episodes go on after a contact, as evaluation episodes do (the move into the
    /// obstacle is undone and the robot stops), so the teacher labels the steps in and
    /// after contact too. False (the default): they end at the first contact, as training
    /// episodes do. Why: a clone that touched a wall in a room stayed there, commanding
    /// into it, to the time limit, and no round had ever labelled a step in contact or
    /// the rest of such an episode (docs/REPRODUCING.md, "imitation pilots").
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub dagger_through_contacts: bool,
    /// PPO updates after the cloning in which the actor (the shared recurrent layer,
    /// actor head and log σ) is held and only the critic learns.
    pub critic_warmup: usize,
    /// Weight of the demonstrations' loss beside PPO's once the actor learns (Rajeswaran
    /// et al. 2018's DAPG, with the cloning's squared error for its log-likelihood): at
    /// every PPO minibatch, `ppo_coef · ppo_coef_decay^update` times the squared error
    /// between the mean and the teacher's commands (summed over action dimensions,
    /// averaged over `ppo_sequences` demonstrated windows) joins the loss. 0 (the
    /// default): PPO alone after the cloning. Why: plain PPO from a clone forgets it
    /// (docs/REPRODUCING.md, "imitation pilots").
    pub ppo_coef: f64,
    pub ppo_coef_decay: f64,
    /// Demonstrated windows (`sequence_len` steps; single steps times `sequence_len` for
    /// a feed-forward policy) per PPO minibatch.
    pub ppo_sequences: usize,
    /// Steps near a tracked mover weigh more in the cloning's loss (and in the
    /// demonstrations' term beside PPO's): a step whose nearest tracked mover's edge lies
    /// within `within` metres counts `weight` times. None (the default): every step counts
    /// once. Why: the clones' failures are contacts with movers, but only 2.6% of MPPI's
    /// demonstrated steps have a mover within 2 m (docs/REPRODUCING.md, "imitation
    /// pilots"), so the mean squared error is mostly free driving. Needs the environment's
    /// `observation.movers`, whose slots it reads.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near_movers: Option<NearMovers>,
    /// Steps near anything the scan shows weigh more, as [`Self::near_movers`] does for
    /// the tracked movers: a step whose nearest LiDAR return (the smallest sector range,
    /// from the sensor at the robot's centre) lies within `within` metres counts `weight`
    /// times; with `near_movers` too a step counts the larger of its two weights. None
    /// (the default): every step counts once. Why: the clones' failures in rooms are wall
    /// contacts, most of them before the first target, while MPPI's demonstrations drive
    /// within 0.3 m of a wall or mover on only 7% of their steps (docs/REPRODUCING.md,
    /// "imitation pilots").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near_walls: Option<NearMovers>,
}

/// How [`ImitationConfig::near_movers`] (and [`ImitationConfig::near_walls`]) weighs a
/// step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearMovers {
    /// Metres from the robot's centre to the nearest tracked mover's edge (for
    /// `near_walls`, to the nearest LiDAR return).
    pub within: f32,
    pub weight: f32,
}

impl NearMovers {
    /// The loss weight of a step whose nearest tracked mover's edge is `edge` metres
    /// away (None: no mover tracked).
    pub fn weight_at(&self, edge: Option<f32>) -> f32 {
        match edge {
            Some(e) if e <= self.within => self.weight,
            _ => 1.0,
        }
    }
}

impl Default for ImitationConfig {
    fn default() -> Self {
        Self {
            teacher: "mppi".into(),
            episodes: 400,
            seed: 1 << 20,
            successes_only: true,
            noise: 0.0,
            epochs: 20,
            sequence_len: 64,
            burn_in: 0,
            minibatch_sequences: 32,
            lr: 3e-4,
            dagger_rounds: 0,
            dagger_episodes: 200,
            dagger_epochs: 10,
            dagger_max_steps: None,
            dagger_through_contacts: false,
            critic_warmup: 10,
            ppo_coef: 0.0,
            ppo_coef_decay: 1.0,
            ppo_sequences: 8,
            near_movers: None,
            near_walls: None,
        }
    }
}

impl ImitationConfig {
    /// The seeds of DAgger round `round` (from 0), after the demonstrations' and the
    /// earlier rounds'.
    pub fn dagger_seeds(&self, round: usize) -> std::ops::Range<u64> {
        let first = self.seed + (self.episodes + round * self.dagger_episodes) as u64;
        first..first + self.dagger_episodes as u64
    }

    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let field = |f: &str| format!("imitation.{f}");
        if self.teacher.trim().is_empty() {
            return Err(ConfigError::invalid(
                file,
                field("teacher"),
                "names no planner",
            ));
        }
        at_least_one(
            file,
            "imitation.",
            &[
                ("episodes", self.episodes),
                ("sequence_len", self.sequence_len),
                ("minibatch_sequences", self.minibatch_sequences),
                ("dagger_episodes", self.dagger_episodes),
                ("ppo_sequences", self.ppo_sequences),
            ],
        )?;
        not_negative(file, &field("noise"), self.noise)?;
        if self.dagger_max_steps == Some(0) {
            return Err(ConfigError::invalid(
                file,
                field("dagger_max_steps"),
                "must be at least 1",
            ));
        }
        positive(file, &field("lr"), self.lr)?;
        not_negative(file, &field("ppo_coef"), self.ppo_coef)?;
        if !(self.ppo_coef_decay > 0.0 && self.ppo_coef_decay <= 1.0) {
            return Err(ConfigError::invalid(
                file,
                field("ppo_coef_decay"),
                format!("must be in (0, 1], got {}", self.ppo_coef_decay),
            ));
        }
        if let Some(n) = self.near_movers {
            positive(file, &field("near_movers.within"), n.within)?;
            positive(file, &field("near_movers.weight"), n.weight)?;
        }
        if let Some(n) = self.near_walls {
            positive(file, &field("near_walls.within"), n.within)?;
            positive(file, &field("near_walls.weight"), n.weight)?;
        }
        Ok(())
    }
}

/// One training run: which environment, which policy, how long, where to write.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Environment file, relative to this file.
    pub env: String,
    pub policy: PolicyConfig,
    pub ppo: PpoConfig,
    pub total_steps: u64,
    pub seed: u64,
    /// Save a checkpoint every this many updates (and always at the end).
    pub checkpoint_every: usize,
    /// Episodes averaged in the logged mean reward and success rate.
    pub stats_window: usize,
    /// Clone a teacher's commands before PPO ([`ImitationConfig`], issue 31); none by
    /// default, and left out of the serialised form when none, so every existing config
    /// and shipped fingerprint reads and writes as before.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationConfig>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            env: "env/train.ron".into(),
            policy: PolicyConfig::default(),
            ppo: PpoConfig::default(),
            total_steps: 2_000_000,
            seed: 0,
            checkpoint_every: 10,
            stats_window: 50,
            imitation: None,
        }
    }
}

impl TrainConfig {
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let cfg: TrainConfig = omninav_env::config::load_ron(path)?;
        cfg.ppo.validate(path)?;
        let p = &cfg.policy;
        if p.gru_hidden == 0 || p.lstm_hidden == 0 || p.mlp_hidden.contains(&0) {
            return Err(ConfigError::invalid(
                path,
                "policy",
                "layer sizes must be at least 1",
            ));
        }
        if cfg.policy.frame_stack == 0 {
            return Err(ConfigError::invalid(
                path,
                "policy.frame_stack",
                "must be at least 1",
            ));
        }
        p.prior
            .validate()
            .map_err(|e| ConfigError::invalid(path, "policy.prior", e))?;
        if let Some(im) = &cfg.imitation {
            im.validate(path)?;
            if p.frame_stack > 1 {
                // Demonstrations hold the environment's observations, one frame each.
                return Err(ConfigError::invalid(
                    path,
                    "imitation",
                    "needs policy.frame_stack 1",
                ));
            }
        }
        Ok(cfg)
    }

    /// The environment file this config names, resolved against the config's folder.
    pub fn env_path(&self, config_path: &Path) -> std::path::PathBuf {
        config_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&self.env)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reports and cached results carry these names.
    #[test]
    fn policy_labels() {
        let label = |kind, frame_stack| {
            PolicyConfig {
                kind,
                frame_stack,
                ..Default::default()
            }
            .label()
        };
        assert_eq!(label(PolicyKind::Mlp, 1), "PPO");
        assert_eq!(label(PolicyKind::Gru, 1), "PPO-GRU");
        assert_eq!(label(PolicyKind::Lstm, 1), "PPO-LSTM");
        assert_eq!(label(PolicyKind::Mlp, 4), "PPO-stack4");
        assert_eq!(label(PolicyKind::Gru, 2), "PPO-GRU-stack2");
        assert_eq!(label(PolicyKind::Lstm, 3), "PPO-LSTM-stack3");
    }
}
