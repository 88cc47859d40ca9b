//! The training loop: rollouts from the vectorised environment, GAE, PPO updates,
//! metrics, checkpoints and exact resume.

use crate::checkpoint::{
    ADAM_FILE, CheckpointState, MODEL_FILE, STATE_FILE, TrainError, checkpoint_to_read, ck_err,
    previous_dir, read_state_with, staging_dir,
};
use crate::config::TrainConfig;
use crate::gae::{self, GaeInput};
use crate::host::{Adam, HostNet};
use crate::imitation::{CloneEpoch, Demonstrations};
use crate::normalize::{ObsNormalizer, RewardScaler};
use crate::policy::BuildPolicy;
use crate::ppo::{self, Batch, UpdateStats};
use burn::tensor::Device;
use omninav_env::{Env, Snapshot, VecEnv, VecEnvState};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::Path;

/// The stream of `derive_seed(config seed, ·)` that shuffles the cloning's windows, apart
/// from PPO's (`1 << 32`).
const IMITATION_STREAM: u64 = 2 << 32;
/// The stream (plus the update's number) that draws the demonstrated windows beside PPO's
/// loss: one per update, so a resumed run draws what the unbroken one would.
const DEMO_STREAM: u64 = 3 << 32;

/// Whether a finished episode counts as a success, read from its last step's info.
pub trait EpisodeOutcome {
    fn success(&self) -> bool;
}

impl EpisodeOutcome for omninav_env::StepInfo {
    fn success(&self) -> bool {
        omninav_env::StepInfo::success(self)
    }
}

/// One line of the metrics log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateMetrics {
    pub update: usize,
    pub steps: u64,
    pub episodes: u64,
    /// Mean raw (unscaled) return of the last `stats_window` episodes.
    pub mean_return: f32,
    /// Success rate of the last `stats_window` episodes.
    pub success_rate: f32,
    pub steps_per_second: f32,
    pub actor_lr: f64,
    pub log_std_mean: f32,
    #[serde(flatten)]
    pub ppo: UpdateStats,
}

/// PPO training of policy `P` on environment `E`.
pub struct Trainer<P: BuildPolicy, E: Env + Snapshot + Send> {
    pub config: TrainConfig,
    /// The burn module, kept equal to `params` after every update (for checkpoints,
    /// controllers and [`Trainer::model`]).
    model: P,
    /// The engine's view of the network: training reads and writes `params`.
    net: HostNet,
    params: Vec<f32>,
    adam: Adam,
    envs: VecEnv<E>,
    obs_norm: ObsNormalizer,
    reward_scaler: RewardScaler,
    rng: ChaCha8Rng,
    hidden: Vec<f32>,
    starts: Vec<bool>,
    episode_returns: Vec<f64>,
    recent: VecDeque<(f32, bool)>,
    steps: u64,
    updates: usize,
    episodes: u64,
    device: Device,
    /// The demonstrations' episodes (by seed) the normaliser has seen, and the cloning
    /// passes run: both only before the first update, never saved.
    imitated: std::collections::BTreeSet<u64>,
    imitations: usize,
    /// The demonstrations beside PPO's loss (`imitation.ppo_coef` > 0): the last ones
    /// cloned, or on resume the ones [`Trainer::attach_demonstrations`] is given, which
    /// must match `demo_needed` (the checkpoint's).
    demo_term: Option<crate::imitation::DemoTerm>,
    demo_needed: Option<crate::checkpoint::DemoFingerprint>,
}

impl<P, E> Trainer<P, E>
where
    P: BuildPolicy,
    E: Env + Snapshot + Send,
    E::Info: EpisodeOutcome + Send,
{
    /// A fresh run: envs seeded from `config.seed`, network initialised from it.
    /// `device` is the plain (inference) device the module lives on; the updates run on
    /// the training engine ([`crate::host`]).
    pub fn new(config: TrainConfig, envs: Vec<E>, device: Device) -> Result<Self, TrainError> {
        let n = envs.len();
        let envs = VecEnv::new(envs, config.seed)?;
        let (obs_dim, act_dim) = (envs.observation_dim(), envs.action_dim());
        let model = P::build(&config.policy, obs_dim, act_dim, config.seed, &device);
        let h = model.hidden_size().unwrap_or(0);
        let ppo = &config.ppo;
        let net = model.host_net();
        let params = model.host_params();
        Ok(Self {
            adam: Adam::new(params.len(), ppo.adam_epsilon),
            net,
            params,
            obs_norm: ObsNormalizer::new(obs_dim, ppo.clip_normalized, ppo.normalize_observations),
            reward_scaler: RewardScaler::new(n, ppo.gamma, ppo.clip_normalized, ppo.scale_rewards),
            rng: ChaCha8Rng::seed_from_u64(omninav_env::derive_seed(config.seed, 1 << 32)),
            hidden: vec![0.0; n * h],
            starts: vec![true; n],
            episode_returns: vec![0.0; n],
            recent: VecDeque::new(),
            steps: 0,
            updates: 0,
            episodes: 0,
            model,
            envs,
            device,
            config,
            imitated: Default::default(),
            imitations: 0,
            demo_term: None,
            demo_needed: None,
        })
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn updates(&self) -> usize {
        self.updates
    }

    pub fn model(&self) -> &P {
        &self.model
    }

    pub fn obs_normalizer(&self) -> &ObsNormalizer {
        &self.obs_norm
    }

    /// Updates needed to reach `total_steps`.
    pub fn total_updates(&self) -> usize {
        let per = (self.config.ppo.rollout_len() * self.envs.len()) as u64;
        self.config.total_steps.div_ceil(per) as usize
    }

    pub fn is_done(&self) -> bool {
        self.updates >= self.total_updates()
    }

    /// Means and values of one step for all envs, `hidden` advanced in place. The envs are
    /// cut into `shards` groups run in parallel (fixed by config, so results do not depend
    /// on the thread count).
    fn policy_step(&self, obs: &[f32], hidden: &mut [f32]) -> (Vec<f32>, Vec<f32>) {
        let (n, a) = (self.envs.len(), self.envs.action_dim());
        let mut mean = vec![0.0f32; n * a];
        let mut value = vec![0.0f32; n];
        let shards = self.config.ppo.shards;
        self.net
            .step_sharded(&self.params, obs, hidden, n, shards, &mut mean, &mut value);
        (mean, value)
    }

    /// Collects one rollout with the current policy (sampling actions).
    pub fn collect(&mut self) -> Result<Batch, TrainError> {
        let (n, d, a) = (
            self.envs.len(),
            self.envs.observation_dim(),
            self.envs.action_dim(),
        );
        let h = self.net.hidden();
        let steps = self.config.ppo.rollout_len();
        let mut batch = Batch {
            steps,
            envs: n,
            obs_dim: d,
            act_dim: a,
            hidden: h,
            initial_hidden: self.hidden.clone(),
            ..Default::default()
        };
        let mut rewards = Vec::with_capacity(steps * n);
        let mut terminated = Vec::with_capacity(steps * n);
        let mut truncated = Vec::with_capacity(steps * n);
        let mut bootstrap = vec![0.0f32; steps * n];
        let ls = self.net.log_std_range();
        let log_std: Vec<f32> = self.params[ls].to_vec();
        let std: Vec<f32> = log_std.iter().map(|s| s.exp()).collect();
        let prior = self.config.policy.prior;
        let frame = d / self.config.policy.frame_stack.max(1);
        let mut commands = vec![0.0f32; n * a];
        for t in 0..steps {
            let mut obs = self.envs.observations().to_vec();
            if !prior.is_none() {
                // The environment gets the prior's action plus the sampled correction,
                // from the raw observation the prior reads; the batch keeps the sample.
                commands.fill(0.0);
                prior.add(&obs, n, frame, &mut commands);
            }
            self.obs_norm.update(&obs);
            self.obs_norm.normalize(&mut obs);
            let mut next_h = self.hidden.clone();
            let (mean_v, value) = self.policy_step(&obs, &mut next_h);
            let mut actions = Vec::with_capacity(n * a);
            for (k, m) in mean_v.iter().enumerate() {
                let z: f32 = StandardNormal.sample(&mut self.rng);
                actions.push(m + std[k % a] * z);
            }
            batch.observations.extend_from_slice(&obs);
            batch.actions.extend_from_slice(&actions);
            batch.log_probs.extend((0..n).map(|i| {
                crate::host::loss::gaussian_log_prob(
                    &mean_v[i * a..(i + 1) * a],
                    &log_std,
                    &actions[i * a..(i + 1) * a],
                )
            }));
            batch.values.extend(value);
            batch
                .starts
                .extend(self.starts.iter().map(|s| if *s { 1.0 } else { 0.0 }));
            self.hidden = next_h;

            if prior.is_none() {
                self.envs.step(&actions)?;
            } else {
                for (c, x) in commands.iter_mut().zip(&actions) {
                    *c += x;
                }
                self.envs.step(&commands)?;
            }
            let raw = self.envs.rewards();
            let done: Vec<bool> = (0..n)
                .map(|i| self.envs.terminated(i) || self.envs.truncated(i))
                .collect();
            rewards.extend(self.reward_scaler.scale(&raw, &done));
            for i in 0..n {
                terminated.push(self.envs.terminated(i));
                truncated.push(self.envs.truncated(i));
                self.episode_returns[i] += raw[i] as f64;
                if self.envs.truncated(i) && !self.envs.terminated(i) {
                    // Bootstrap the cut episode from its final observation, seen with
                    // the hidden state it would have had.
                    let mut fin = self.envs.final_observation(i).expect("ended").to_vec();
                    self.obs_norm.normalize(&mut fin);
                    let mut hi = self.hidden[i * h..(i + 1) * h].to_vec();
                    let (mut m, mut v) = (vec![0.0f32; a], vec![0.0f32; 1]);
                    self.net
                        .step(&self.params, &fin, &mut hi, 1, &mut m, &mut v);
                    bootstrap[t * n + i] = v[0];
                }
                if done[i] {
                    let success = self.envs.info(i).success();
                    self.recent
                        .push_back((self.episode_returns[i] as f32, success));
                    while self.recent.len() > self.config.stats_window.max(1) {
                        self.recent.pop_front();
                    }
                    self.episode_returns[i] = 0.0;
                    self.episodes += 1;
                    self.hidden[i * h..(i + 1) * h].fill(0.0);
                }
                self.starts[i] = done[i];
            }
        }
        let mut last = self.envs.observations().to_vec();
        self.obs_norm.normalize(&mut last);
        let mut h_last = self.hidden.clone();
        let (_, last_values) = self.policy_step(&last, &mut h_last);
        let (adv, ret) = gae::compute(
            &GaeInput {
                num_envs: n,
                rewards: &rewards,
                values: &batch.values,
                terminated: &terminated,
                truncated: &truncated,
                bootstrap: &bootstrap,
                last_values: &last_values,
            },
            self.config.ppo.gamma,
            self.config.ppo.gae_lambda,
        );
        batch.advantages = adv;
        batch.returns = ret;
        self.steps += (steps * n) as u64;
        Ok(batch)
    }

    /// One rollout and one PPO update; returns the update's metrics.
    pub fn train_update(&mut self) -> Result<UpdateMetrics, TrainError> {
        let start = std::time::Instant::now();
        let batch = self.collect()?;
        let lr_scale = self.lr_scale(self.updates);
        let stats = self.update_with(&batch)?;
        let cfg = &self.config.ppo;
        let secs = start.elapsed().as_secs_f32().max(1e-9);
        let k = self.recent.len().max(1) as f32;
        Ok(UpdateMetrics {
            update: self.updates,
            steps: self.steps,
            episodes: self.episodes,
            mean_return: self.recent.iter().map(|r| r.0).sum::<f32>() / k,
            success_rate: self.recent.iter().filter(|r| r.1).count() as f32 / k,
            steps_per_second: (batch.steps * batch.envs) as f32 / secs,
            actor_lr: cfg.actor_lr * lr_scale,
            log_std_mean: self.params[self.net.log_std_range()].iter().sum::<f32>()
                / self.envs.action_dim() as f32,
            ppo: stats,
        })
    }

    fn lr_scale(&self, update: usize) -> f64 {
        if self.config.ppo.anneal_lr {
            1.0 - update as f64 / self.total_updates().max(1) as f64
        } else {
            1.0
        }
    }

    /// Fits the actor to `demos` for `epochs` passes ([`crate::imitation`]): the
    /// observation normaliser first takes the statistics of the episodes it has not seen
    /// yet (when it normalises), then the mean is fitted to the teacher's commands less the
    /// action prior. Runs before the first update, once per DAgger round; PPO's own
    /// optimiser and generator are left as a fresh run has them.
    pub fn imitate(
        &mut self,
        demos: &Demonstrations,
        epochs: usize,
        on_epoch: impl FnMut(&CloneEpoch),
    ) -> Result<Vec<CloneEpoch>, TrainError> {
        let mut cfg =
            self.config.imitation.clone().ok_or_else(|| {
                TrainError::Imitation("the config has no imitation section".into())
            })?;
        cfg.epochs = epochs;
        let (d, a) = (self.envs.observation_dim(), self.envs.action_dim());
        if demos.obs_dim != d || demos.act_dim != a {
            return Err(TrainError::Imitation(format!(
                "demonstrations of {}-value observations and {}-value actions, but the \
                 environment has {d} and {a}",
                demos.obs_dim, demos.act_dim
            )));
        }
        if self.updates > 0 {
            return Err(TrainError::Imitation(
                "cloning runs before the first PPO update".into(),
            ));
        }
        for e in &demos.episodes {
            if self.imitated.insert(e.seed) {
                self.obs_norm.update(&e.observations);
            }
        }
        let prior = self.config.policy.prior;
        let (observations, targets): (Vec<Vec<f32>>, Vec<Vec<f32>>) = demos
            .episodes
            .iter()
            .map(|e| {
                let mut obs = e.observations.clone();
                self.obs_norm.normalize(&mut obs);
                (obs, crate::imitation::clone_targets(e, prior, d, a))
            })
            .unzip();
        let weights: Vec<Vec<f32>> = demos.episodes.iter().map(|e| e.weights.clone()).collect();
        // A stream per call, so each DAgger round shuffles afresh.
        let mut rng = ChaCha8Rng::seed_from_u64(omninav_env::derive_seed(
            self.config.seed,
            IMITATION_STREAM + self.imitations as u64,
        ));
        self.imitations += 1;
        let mut params = self.params.clone();
        let history = crate::imitation::clone_behaviour(
            &self.net,
            &mut params,
            &crate::imitation::CloneData {
                observations: &observations,
                targets: &targets,
                weights: &weights,
            },
            &cfg,
            &self.config.ppo,
            &mut rng,
            on_epoch,
        )
        .map_err(|f| TrainError::Numerical {
            update: 0,
            quantity: f.quantity,
            value: f.value,
            minibatch: f.minibatch,
        })?;
        self.params = params;
        self.model = self.model.clone().with_host_params(&self.params);
        if cfg.ppo_coef > 0.0 {
            self.demo_term = Some(crate::imitation::DemoTerm::new(
                demos,
                prior,
                &cfg,
                self.net.hidden() > 0,
            ));
        }
        Ok(history)
    }

    /// Whether the run's PPO loss holds demonstrations it has not been given: a resumed
    /// run of `imitation.ppo_coef` > 0 needs [`Trainer::attach_demonstrations`] before its
    /// next update.
    pub fn demonstrations_needed(&self) -> Option<crate::checkpoint::DemoFingerprint> {
        self.demo_needed
            .filter(|f| self.demo_term.as_ref().map(|t| t.fingerprint()) != Some(*f))
    }

    /// Gives a resumed run the demonstrations its PPO loss held: exactly those it was
    /// saved with (all cloned ones, DAgger's rounds included), or an error.
    pub fn attach_demonstrations(&mut self, demos: &Demonstrations) -> Result<(), TrainError> {
        let im =
            self.config.imitation.clone().ok_or_else(|| {
                TrainError::Imitation("the config has no imitation section".into())
            })?;
        let found = demos.fingerprint();
        if let Some(need) = self.demo_needed
            && need != found
        {
            return Err(TrainError::Imitation(format!(
                "the checkpoint's PPO loss held {} demonstrated episodes ({} steps, hash \
                 {:016x}), but these are {} ({} steps, hash {:016x})",
                need.episodes, need.steps, need.hash, found.episodes, found.steps, found.hash
            )));
        }
        self.demo_term = Some(crate::imitation::DemoTerm::new(
            demos,
            self.config.policy.prior,
            &im,
            self.net.hidden() > 0,
        ));
        self.demo_needed = Some(found);
        Ok(())
    }

    /// One PPO update (all epochs) on a collected batch. On a numerical fault the
    /// model and optimiser are left as they were before the update.
    pub fn update_with(&mut self, batch: &Batch) -> Result<UpdateStats, TrainError> {
        let mut cfg = self.config.ppo.clone();
        let warmup = self
            .config
            .imitation
            .as_ref()
            .map_or(0, |i| i.critic_warmup);
        if self.updates < warmup {
            // After cloning the critic knows nothing: hold the cloned actor until it does.
            cfg.actor_lr = 0.0;
        }
        let lr_scale = self.lr_scale(self.updates);
        let mut params = self.params.clone();
        let mut adam = self.adam.clone();
        let coef = self
            .config
            .imitation
            .as_ref()
            .filter(|_| self.updates >= warmup)
            .map_or(0.0, |i| {
                i.ppo_coef * i.ppo_coef_decay.powi(self.updates as i32)
            });
        let demos = if coef > 0.0 {
            let term = self.demo_term.as_ref().ok_or_else(|| {
                TrainError::Imitation(
                    "the PPO loss holds demonstrations (imitation.ppo_coef > 0) but the \
                     trainer was given none: attach them after resuming"
                        .into(),
                )
            })?;
            if self.demonstrations_needed().is_some() {
                return Err(TrainError::Imitation(
                    "the PPO loss holds other demonstrations than the checkpoint's".into(),
                ));
            }
            let mut rng = ChaCha8Rng::seed_from_u64(omninav_env::derive_seed(
                self.config.seed,
                DEMO_STREAM + self.updates as u64,
            ));
            let norm = &self.obs_norm;
            Some(term.draw(
                &self.net,
                &self.params,
                &|x: &mut [f32]| norm.normalize(x),
                ppo::minibatches_per_epoch(batch, &cfg, self.net.hidden() > 0),
                cfg.shards,
                &mut rng,
            ))
        } else {
            None
        };
        let net = &self.net;
        let mut demo_loss = |p: &[f32], index: usize| {
            demos
                .as_ref()
                .and_then(|d| d.gradient(net, p, index, coef as f32))
        };
        let result = ppo::update(
            &self.net,
            &mut params,
            &mut adam,
            batch,
            &cfg,
            lr_scale,
            &mut self.rng,
            if demos.is_some() {
                Some(&mut demo_loss)
            } else {
                None
            },
        );
        match result {
            Ok(stats) => {
                self.params = params;
                self.adam = adam;
                self.model = self.model.clone().with_host_params(&self.params);
                self.updates += 1;
                Ok(stats)
            }
            Err(f) => Err(TrainError::Numerical {
                update: self.updates + 1,
                quantity: f.quantity,
                value: f.value,
                minibatch: f.minibatch,
            }),
        }
    }

    /// Writes model, optimisers and the rest of the run's state as the folder `dir`.
    ///
    /// The files are written into a staging folder that then replaces `dir` by two
    /// renames (the old one moved aside first), so a kill at any moment leaves either
    /// the new checkpoint or the previous one whole; [`checkpoint_to_read`] finds it.
    pub fn save(&self, dir: &Path) -> Result<(), TrainError> {
        let staging = staging_dir(dir);
        let previous = previous_dir(dir);
        if staging.exists() {
            std::fs::remove_dir_all(&staging)?;
        }
        std::fs::create_dir_all(&staging)?;
        let model_path = staging.join(MODEL_FILE);
        self.model
            .clone()
            .save_file(&model_path)
            .map_err(|e| ck_err(&model_path, e))?;
        let adam_path = staging.join(ADAM_FILE);
        self.adam
            .save(&adam_path)
            .map_err(|e| ck_err(&adam_path, e))?;
        let state = CheckpointState {
            config: self.config.clone(),
            steps: self.steps,
            updates: self.updates,
            episodes: self.episodes,
            rng: self.rng.clone(),
            obs_norm: self.obs_norm.clone(),
            reward_scaler: self.reward_scaler.clone(),
            hidden: self.hidden.clone(),
            starts: self.starts.clone(),
            episode_returns: self.episode_returns.clone(),
            recent: self.recent.clone(),
            demonstrations: self
                .demo_term
                .as_ref()
                .map(|t| t.fingerprint())
                .or(self.demo_needed),
            envs: self.envs.snapshot(),
        };
        let state_path = staging.join(STATE_FILE);
        std::fs::write(
            &state_path,
            serde_json::to_vec(&state).map_err(|e| ck_err(&state_path, e))?,
        )?;
        if dir.exists() {
            if previous.exists() {
                std::fs::remove_dir_all(&previous)?;
            }
            std::fs::rename(dir, &previous)?;
        }
        std::fs::rename(&staging, dir)?;
        if previous.exists() {
            std::fs::remove_dir_all(&previous)?;
        }
        Ok(())
    }

    /// Continues a run saved by [`Trainer::save`]. `envs` must be built from the same
    /// environment config; their state is overwritten by the checkpoint's.
    pub fn resume(dir: &Path, envs: Vec<E>, device: Device) -> Result<Self, TrainError> {
        let dir = &checkpoint_to_read(dir);
        let state: CheckpointState<VecEnvState<E::State>> = read_state_with(dir)?;
        let mut t = Self::new(state.config.clone(), envs, device)?;
        let model_path = dir.join(MODEL_FILE);
        t.model = t
            .model
            .clone()
            .try_load_file(&model_path)
            .map_err(|e| ck_err(&model_path, e))?;
        t.params = t.model.host_params();
        let adam_path = dir.join(ADAM_FILE);
        t.adam = Adam::load(&adam_path).map_err(|e| ck_err(&adam_path, e))?;
        if t.adam.moment_1.len() != t.params.len() {
            return Err(ck_err(
                &adam_path,
                format!(
                    "optimiser state for {} parameters, but the network has {}",
                    t.adam.moment_1.len(),
                    t.params.len()
                ),
            ));
        }
        t.envs.restore(state.envs)?;
        t.steps = state.steps;
        t.updates = state.updates;
        t.episodes = state.episodes;
        t.rng = state.rng;
        t.obs_norm = state.obs_norm;
        t.reward_scaler = state.reward_scaler;
        t.hidden = state.hidden;
        t.starts = state.starts;
        t.episode_returns = state.episode_returns;
        t.recent = state.recent;
        t.demo_needed = state.demonstrations;
        Ok(t)
    }

    /// A deterministic controller from the current policy, normaliser frozen.
    pub fn controller(&self) -> crate::controller::PolicyController<P> {
        crate::controller::PolicyController::new(
            self.model.clone(),
            self.obs_norm.clone(),
            self.device.clone(),
        )
        .with_frame_stack(self.config.policy.frame_stack)
        .with_prior(self.config.policy.prior)
    }
}
