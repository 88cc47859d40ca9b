//! Behaviour cloning before PPO (issue 31): a policy's actor fitted to a teacher's
//! commands on the teacher's own episodes, then handed to PPO as its starting point.
//!
//! Why: PPO from scratch, or from the go-to-waypoint prior, does not learn to give way
//! to movers in doorways within 2–3M steps, while MPPI with predicted movers drives the
//! same episodes at 93–99%. Cloning the planner first (Ross et al. 2011; the start of
//! Rajeswaran et al. 2018's DAPG) puts PPO's exploration where the planner drives.
//!
//! This crate owns the demonstrations' format ([`Demonstrations`]), the cloning loss
//! and its minibatch loop ([`clone_behaviour`]), and the config ([`ImitationConfig`]).
//! It does not own the teacher: which planner demonstrates, and driving it through the
//! harness to record its episodes, is the runner's (`omninav-lab`), which knows the
//! planners; the agent only reads `teacher` as a name.
//!
//! The loss is the mean squared error between the Gaussian's mean and the teacher's
//! command (normalised, clipped to the action box, less the action prior where the
//! policy has one): the maximum-likelihood fit of the mean under a fixed σ. log σ and
//! the critic are left as initialised; `critic_warmup` PPO updates then train the critic
//! with the actor held, so the first policy-gradient steps do not act on an untrained
//! value function.
//!
//! Each step may weigh more than 1 ([`Demonstration::weights`]): the runner gives the
//! steps near a tracked mover [`ImitationConfig::near_movers`]' weight, since the clones
//! fail by contacts with movers that few demonstrated steps come near.
//!
//! A recurrent policy is fitted on windows of `sequence_len` steps, each started from the
//! state the network reaches over its episode so far (recomputed at every epoch's start,
//! as PPO replays a rollout from the states it was collected with), so the layer learns
//! over whole episodes' contexts; `burn_in` more steps may be replayed before each
//! window's loss. [`CloneEpoch::replay_mse`] checks the fit as a controller runs it.
//!
//! What decides whether a clone drives is not the fit but what it fits: MPPI's command is
//! nearly the velocity the observation already holds (correlation 0.975 on its 157k
//! demonstrated steps), so copying it gives a per-dimension error of 0.012–0.013, and a
//! clone at 0.0146 drove fast and aimlessly (0 of 50 Table 6 episodes). Noise on the
//! executed commands with clean labels ([`ImitationConfig::noise`]) makes the copy
//! expensive; docs/REPRODUCING.md has the pilots.

use crate::checkpoint::{DemoFingerprint, FNV_OFFSET, fnv1a_extend};
use crate::config::PpoConfig;
pub use crate::config::{ImitationConfig, NearMovers};
use crate::host::{self, Adam, HostNet, ShardData};
use crate::ppo::NumericalFault;
use crate::prior::ActionPrior;
use rand::Rng;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One demonstrated episode: the observation the policy would have seen at each step
/// and the teacher's command there (normalised by the speed limits, as an action).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Demonstration {
    pub seed: u64,
    pub success: bool,
    pub observations: Vec<f32>,
    pub actions: Vec<f32>,
    /// Each step's weight in the loss ([`ImitationConfig::near_movers`]); empty: 1 each.
    /// Not saved: the runner gives them from the observations and the config.
    pub weights: Vec<f32>,
}

/// A teacher's episodes, with the recipe that made them (the runner's words, compared
/// as text so a changed teacher, environment or seed range is never mistaken for this).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Demonstrations {
    pub recipe: String,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub episodes: Vec<Demonstration>,
}

impl Demonstrations {
    pub fn steps(&self) -> usize {
        self.episodes
            .iter()
            .map(|e| e.actions.len() / self.act_dim.max(1))
            .sum()
    }

    const MAGIC: &'static [u8; 8] = b"OMNDEMO1";

    /// Writes them exactly (raw little-endian `f32`), a few MB for a few hundred episodes.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let mut out = Vec::with_capacity(64 + 4 * self.steps() * (self.obs_dim + self.act_dim));
        out.extend_from_slice(Self::MAGIC);
        let u64s = |out: &mut Vec<u8>, v: u64| out.extend_from_slice(&v.to_le_bytes());
        u64s(&mut out, self.recipe.len() as u64);
        out.extend_from_slice(self.recipe.as_bytes());
        u64s(&mut out, self.obs_dim as u64);
        u64s(&mut out, self.act_dim as u64);
        u64s(&mut out, self.episodes.len() as u64);
        for e in &self.episodes {
            u64s(&mut out, e.seed);
            u64s(&mut out, e.success as u64);
            u64s(&mut out, (e.actions.len() / self.act_dim.max(1)) as u64);
            for x in e.observations.iter().chain(&e.actions) {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        std::fs::write(path, out)
    }

    /// Reads a file written by [`Demonstrations::save`]; a truncated or foreign one is an
    /// error.
    pub fn load(path: &Path) -> Result<Self, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let bad = |what: &str| format!("{}: not omninav demonstrations: {what}", path.display());
        if bytes.len() < 16 || &bytes[..8] != Self::MAGIC {
            return Err(bad("wrong header"));
        }
        let mut r = Reader {
            bytes: &bytes,
            at: 8,
        };
        let truncated = || bad("truncated");
        let recipe_len = r.u64().ok_or_else(truncated)? as usize;
        let recipe = String::from_utf8(r.take(recipe_len).ok_or_else(truncated)?.to_vec())
            .map_err(|_| bad("recipe is not UTF-8"))?;
        let mut dims = [0usize; 3];
        for x in &mut dims {
            *x = r.u64().ok_or_else(truncated)? as usize;
        }
        let [obs_dim, act_dim, n] = dims;
        let mut episodes = Vec::with_capacity(n.min(1 << 16));
        for _ in 0..n {
            let seed = r.u64().ok_or_else(truncated)?;
            let success = r.u64().ok_or_else(truncated)? != 0;
            let steps = r.u64().ok_or_else(truncated)? as usize;
            let observations = r.f32s(steps * obs_dim).ok_or_else(truncated)?;
            let actions = r.f32s(steps * act_dim).ok_or_else(truncated)?;
            episodes.push(Demonstration {
                seed,
                success,
                observations,
                actions,
                weights: Vec::new(),
            });
        }
        if r.at != bytes.len() {
            return Err(bad("trailing bytes"));
        }
        Ok(Self {
            recipe,
            obs_dim,
            act_dim,
            episodes,
        })
    }
}

/// A cursor over a file's bytes.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }

    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }

    fn f32s(&mut self, n: usize) -> Option<Vec<f32>> {
        let b = self.take(n.checked_mul(4)?)?;
        Some(
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect(),
        )
    }
}

/// One pass over the demonstrations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CloneEpoch {
    pub epoch: usize,
    /// Mean squared error per action dimension over the epoch's windows (before each
    /// minibatch's step), each step weighted as the loss weighs it.
    pub mse: f32,
    /// The same error after the epoch with each of the first [`REPLAYED`] episodes run
    /// whole from its start, as a controller runs it (no windows, no burn-in).
    pub replay_mse: f32,
    pub grad_norm: f32,
}

/// Episodes [`CloneEpoch::replay_mse`] is measured on.
pub const REPLAYED: usize = 32;

/// Mean squared error per action dimension of the first [`REPLAYED`] episodes, each
/// run whole from a zeroed state.
fn replay_mse(net: &HostNet, params: &[f32], data: &CloneData) -> f32 {
    let (d, a) = (net.obs_dim(), net.act_dim());
    let parts: Vec<(f64, usize)> = (0..data.targets.len().min(REPLAYED))
        .into_par_iter()
        .map(|e| {
            let steps = data.targets[e].len() / a;
            let mut starts = vec![0.0f32; steps];
            if let Some(s) = starts.first_mut() {
                *s = 1.0;
            }
            let s = ShardData {
                steps,
                batch: 1,
                obs: data.observations[e][..steps * d].to_vec(),
                starts,
                h0: vec![0.0; net.hidden()],
                ..Default::default()
            };
            let (mean, _) = net.evaluate(params, &s);
            let sq: f64 = mean
                .iter()
                .zip(&data.targets[e])
                .map(|(m, t)| ((m - t) as f64).powi(2))
                .sum();
            (sq, steps * a)
        })
        .collect();
    let (sq, n) = parts.iter().fold((0.0, 0), |(s, n), (x, k)| (s + x, n + k));
    (sq / n.max(1) as f64) as f32
}

/// The cloning data: per episode the network's inputs (normalised observations) and
/// targets (the outputs it must give: the teacher's action less any prior), row-major.
pub struct CloneData<'a> {
    pub observations: &'a [Vec<f32>],
    pub targets: &'a [Vec<f32>],
    /// Per episode each step's weight in the loss; an empty one weighs every step 1.
    pub weights: &'a [Vec<f32>],
}

/// One window: episode, first step in the loss, first step replayed.
#[derive(Clone, Copy, Debug)]
struct Window {
    episode: usize,
    start: usize,
    from: usize,
}

/// Fits the actor's mean to `data.targets` by minibatch Adam on the training engine:
/// `cfg.epochs` passes, windows shuffled by `rng`, each minibatch cut into `ppo.shards`
/// pieces summed in order (so the result does not depend on the thread count). The
/// gradient is clipped to `ppo.max_grad_norm`; Adam takes PPO's ε. On a fault the caller
/// must discard `params`.
pub fn clone_behaviour(
    net: &HostNet,
    params: &mut [f32],
    data: &CloneData,
    cfg: &ImitationConfig,
    ppo: &PpoConfig,
    rng: &mut impl Rng,
    mut on_epoch: impl FnMut(&CloneEpoch),
) -> Result<Vec<CloneEpoch>, NumericalFault> {
    let (d, a) = (net.obs_dim(), net.act_dim());
    let recurrent = net.hidden() > 0;
    let WindowShape {
        len,
        burn,
        per_minibatch,
    } = WindowShape::of(cfg, recurrent, cfg.minibatch_sequences);
    let windows = windows_of(data.targets, a, len, burn);
    let rows = len + burn;
    let mut adam = Adam::new(params.len(), ppo.adam_epsilon);
    let critic_start = net.layout().critic_start;
    let mut history = Vec::with_capacity(cfg.epochs);
    let mut step = 0usize;
    for epoch in 0..cfg.epochs {
        // Each window starts from the state the network reaches from its episode's start
        // (with the parameters the epoch starts with, as PPO replays its rollouts from the
        // states they were collected with), so the recurrent layer learns over whole
        // episodes' contexts, not only the window's.
        let h0 = stored_states(net, params, data, &windows);
        let mut order: Vec<usize> = (0..windows.len()).collect();
        order.shuffle(rng);
        let (mut sq, mut weight, mut norms, mut minibatches) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        for mb in order.chunks(per_minibatch) {
            let per = mb.len().div_ceil(ppo.shards.max(1)).max(1);
            let pieces: Vec<WindowShard> = mb
                .chunks(per)
                .map(|ws| gather(data, &windows, ws, &h0, rows, len, d, a, net.hidden()))
                .collect();
            let Some((mut grad, s, total)) = window_gradient(net, params, &pieces) else {
                continue;
            };
            step += 1;
            if !s.is_finite() {
                return Err(NumericalFault {
                    quantity: "loss",
                    value: s as f32,
                    minibatch: step,
                });
            }
            let norm = host::clip_global_norm(&mut grad, ppo.max_grad_norm);
            if !norm.is_finite() {
                return Err(NumericalFault {
                    quantity: "gradient norm",
                    value: norm,
                    minibatch: step,
                });
            }
            let lr = cfg.lr as f32;
            adam.step(params, &grad, critic_start, lr, lr);
            sq += s;
            weight += total;
            norms += norm as f64;
            minibatches += 1;
        }
        let e = CloneEpoch {
            epoch,
            mse: (sq / weight.max(1.0) / a as f64) as f32,
            replay_mse: replay_mse(net, params, data),
            grad_norm: (norms / minibatches.max(1) as f64) as f32,
        };
        on_epoch(&e);
        history.push(e);
    }
    Ok(history)
}

/// How the demonstrations are cut: steps per window in the loss and steps replayed
/// before it (a recurrent network's `sequence_len` and `burn_in`; single steps for a
/// feed-forward one), and windows per minibatch (`sequences`, or as many single steps as
/// that many windows hold).
struct WindowShape {
    len: usize,
    burn: usize,
    per_minibatch: usize,
}

impl WindowShape {
    fn of(cfg: &ImitationConfig, recurrent: bool, sequences: usize) -> Self {
        if recurrent {
            Self {
                len: cfg.sequence_len,
                burn: cfg.burn_in,
                per_minibatch: sequences,
            }
        } else {
            Self {
                len: 1,
                burn: 0,
                per_minibatch: sequences * cfg.sequence_len,
            }
        }
    }
}

/// Every episode cut into windows of `len` steps, each replayed from `burn` steps before.
fn windows_of(targets: &[Vec<f32>], a: usize, len: usize, burn: usize) -> Vec<Window> {
    let mut windows = Vec::new();
    for (e, t) in targets.iter().enumerate() {
        let steps = t.len() / a;
        for start in (0..steps).step_by(len) {
            windows.push(Window {
                episode: e,
                start,
                from: start.saturating_sub(burn),
            });
        }
    }
    windows
}

/// What the network is fitted to on a demonstrated episode: the teacher's commands
/// clipped to the action box, less the action prior's (which reads the raw observations,
/// `obs_dim` values a step).
pub(crate) fn clone_targets(
    e: &Demonstration,
    prior: ActionPrior,
    obs_dim: usize,
    act_dim: usize,
) -> Vec<f32> {
    let n = e.actions.len() / act_dim;
    let mut target: Vec<f32> = e.actions.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
    let mut prior_action = vec![0.0f32; n * act_dim];
    prior.add(&e.observations, n, obs_dim, &mut prior_action);
    for (t, p) in target.iter_mut().zip(&prior_action) {
        *t -= p;
    }
    target
}

impl Demonstrations {
    pub fn fingerprint(&self) -> DemoFingerprint {
        let mut h = FNV_OFFSET;
        for e in &self.episodes {
            h = fnv1a_extend(h, &e.seed.to_le_bytes());
            for x in e.observations.iter().chain(&e.actions) {
                h = fnv1a_extend(h, &x.to_le_bytes());
            }
        }
        DemoFingerprint {
            episodes: self.episodes.len(),
            steps: self.steps(),
            hash: h,
        }
    }
}

/// The demonstrations kept beside PPO's loss ([`ImitationConfig::ppo_coef`]): the raw
/// observations (normalised at each update by the normaliser PPO has then) and the
/// cloning's targets, cut into the cloning's windows.
pub struct DemoTerm {
    observations: Vec<Vec<f32>>,
    targets: Vec<Vec<f32>>,
    weights: Vec<Vec<f32>>,
    windows: Vec<Window>,
    fingerprint: DemoFingerprint,
    /// Rows per window in the loss (`sequence_len` for a recurrent network, else 1),
    /// windows per minibatch, and steps replayed before each window.
    len: usize,
    per_minibatch: usize,
    burn: usize,
}

/// A shard of windows as [`gather`] makes it: the rows, their targets and weights.
type WindowShard = (ShardData, Vec<f32>, Vec<f32>);

/// One update's demonstrated windows, per PPO minibatch (within an epoch), as shards.
pub struct DemoBatch {
    minibatches: Vec<Vec<WindowShard>>,
}

impl DemoTerm {
    pub fn new(
        demos: &Demonstrations,
        prior: ActionPrior,
        cfg: &ImitationConfig,
        recurrent: bool,
    ) -> Self {
        let (d, a) = (demos.obs_dim, demos.act_dim);
        let targets: Vec<Vec<f32>> = demos
            .episodes
            .iter()
            .map(|e| clone_targets(e, prior, d, a))
            .collect();
        let WindowShape {
            len,
            burn,
            per_minibatch,
        } = WindowShape::of(cfg, recurrent, cfg.ppo_sequences);
        Self {
            observations: demos
                .episodes
                .iter()
                .map(|e| e.observations.clone())
                .collect(),
            windows: windows_of(&targets, a, len, burn),
            targets,
            weights: demos.episodes.iter().map(|e| e.weights.clone()).collect(),
            fingerprint: demos.fingerprint(),
            len,
            per_minibatch,
            burn,
        }
    }

    pub fn fingerprint(&self) -> DemoFingerprint {
        self.fingerprint
    }

    /// Draws the windows of one update, `per_minibatch` for each of `minibatches` (fewer
    /// when the demonstrations hold fewer), normalised by `normalize`, each starting from
    /// the state `params` reach over its episode (the update's start, as PPO's rollout).
    pub fn draw(
        &self,
        net: &HostNet,
        params: &[f32],
        normalize: &(dyn Fn(&mut [f32]) + Sync),
        minibatches: usize,
        shards: usize,
        rng: &mut impl Rng,
    ) -> DemoBatch {
        let (d, a) = (net.obs_dim(), net.act_dim());
        let count = (self.per_minibatch * minibatches).min(self.windows.len());
        let picked = rand::seq::index::sample(rng, self.windows.len(), count).into_vec();
        // Only the drawn windows' episodes are normalised and replayed.
        let mut local_of = std::collections::BTreeMap::new();
        let mut episodes = Vec::new();
        let windows: Vec<Window> = picked
            .iter()
            .map(|&k| {
                let w = self.windows[k];
                let local = *local_of.entry(w.episode).or_insert_with(|| {
                    episodes.push(w.episode);
                    episodes.len() - 1
                });
                Window {
                    episode: local,
                    ..w
                }
            })
            .collect();
        let observations: Vec<Vec<f32>> = episodes
            .iter()
            .map(|&e| {
                let mut o = self.observations[e].clone();
                normalize(&mut o);
                o
            })
            .collect();
        let targets: Vec<Vec<f32>> = episodes.iter().map(|&e| self.targets[e].clone()).collect();
        let weights: Vec<Vec<f32>> = episodes.iter().map(|&e| self.weights[e].clone()).collect();
        let data = CloneData {
            observations: &observations,
            targets: &targets,
            weights: &weights,
        };
        let h0 = stored_states(net, params, &data, &windows);
        let rows = self.len + self.burn;
        let order: Vec<usize> = (0..windows.len()).collect();
        let minibatches = order
            .chunks(self.per_minibatch.max(1))
            .map(|mb| {
                let per = mb.len().div_ceil(shards.max(1)).max(1);
                mb.chunks(per)
                    .map(|ws| gather(&data, &windows, ws, &h0, rows, self.len, d, a, net.hidden()))
                    .collect()
            })
            .collect();
        DemoBatch { minibatches }
    }
}

impl DemoBatch {
    /// `coef` times the gradient of minibatch `index`'s squared error (summed over action
    /// dimensions, averaged over its rows), and its error per dimension; `None` when the
    /// batch is empty.
    pub fn gradient(
        &self,
        net: &HostNet,
        params: &[f32],
        index: usize,
        coef: f32,
    ) -> Option<(Vec<f32>, f32)> {
        if self.minibatches.is_empty() {
            return None;
        }
        let pieces = &self.minibatches[index % self.minibatches.len()];
        let (mut grad, sq, total) = window_gradient(net, params, pieces)?;
        for g in &mut grad {
            *g *= coef;
        }
        Some((grad, (sq / total / net.act_dim() as f64) as f32))
    }
}

/// Gradient of `Σ w·|mean − target|² / Σ w` over `pieces` (a minibatch's shards, from
/// [`gather`]), summed in order, with the squared-error sum and the weight; `None` when
/// every row's weight is 0.
fn window_gradient(
    net: &HostNet,
    params: &[f32],
    pieces: &[WindowShard],
) -> Option<(Vec<f32>, f64, f64)> {
    let a = net.act_dim();
    let total: f64 = pieces
        .iter()
        .map(|p| p.2.iter().map(|w| *w as f64).sum::<f64>())
        .sum();
    if total == 0.0 {
        return None;
    }
    let inv = (1.0 / total) as f32;
    let parts: Vec<(Vec<f32>, f64)> = pieces
        .par_iter()
        .map(|(s, target, w)| {
            net.backprop(params, s, |mean, _value, d_mean, _d_value| {
                let mut sum = 0.0f64;
                for (r, &wr) in w.iter().enumerate() {
                    for i in r * a..(r + 1) * a {
                        let err = mean[i] - target[i];
                        sum += (wr * err * err) as f64;
                        d_mean[i] = 2.0 * wr * err * inv;
                    }
                }
                sum
            })
        })
        .collect();
    let mut parts = parts.into_iter();
    let (mut grad, mut s) = parts.next()?;
    for (g, x) in parts {
        for (a, b) in grad.iter_mut().zip(&g) {
            *a += b;
        }
        s += x;
    }
    Some((grad, s, total))
}

/// The states windows `ws` replay from: per window, the network's state entering step
/// `from` of its episode (empty for a feed-forward network).
fn stored_states(net: &HostNet, params: &[f32], data: &CloneData, windows: &[Window]) -> Vec<f32> {
    let HostNet::Recurrent(rnn) = net else {
        return Vec::new();
    };
    let (d, a, h) = (net.obs_dim(), net.act_dim(), net.hidden());
    let per_episode: Vec<Vec<f32>> = (0..data.targets.len())
        .into_par_iter()
        .map(|e| {
            let steps = data.targets[e].len() / a;
            let mut starts = vec![0.0f32; steps];
            if let Some(s) = starts.first_mut() {
                *s = 1.0;
            }
            let obs = &data.observations[e][..steps * d];
            rnn.states(params, obs, &starts, &vec![0.0; h], steps, 1, a)
        })
        .collect();
    let mut out = Vec::with_capacity(windows.len() * h);
    for w in windows {
        out.extend_from_slice(&per_episode[w.episode][w.from * h..(w.from + 1) * h]);
    }
    out
}

/// The windows `ws` (indices into `windows`) as rows time-major, each window replayed
/// from `from` (from its stored state `h0`, or a zeroed one at its episode's start) and in
/// the loss from `start` for `len` steps (`row = t·batch + b`), their targets, and their weights
/// (the step's inside the loss, 1 unless `data.weights` says; 0 in the burn-in and in the
/// padding past an episode's end).
#[allow(clippy::too_many_arguments)]
fn gather(
    data: &CloneData,
    windows: &[Window],
    ws: &[usize],
    h0: &[f32],
    rows: usize,
    len: usize,
    d: usize,
    a: usize,
    hidden: usize,
) -> WindowShard {
    let b = ws.len();
    let mut s = ShardData {
        steps: rows,
        batch: b,
        obs: vec![0.0; rows * b * d],
        starts: vec![1.0; rows * b],
        h0: vec![0.0; b * hidden],
        ..Default::default()
    };
    if hidden > 0 {
        for (j, &w) in ws.iter().enumerate() {
            s.h0[j * hidden..(j + 1) * hidden].copy_from_slice(&h0[w * hidden..(w + 1) * hidden]);
        }
    }
    let mut target = vec![0.0f32; rows * b * a];
    let mut weight = vec![0.0f32; rows * b];
    for (j, w) in ws.iter().map(|&w| windows[w]).enumerate() {
        let (obs, tgt) = (&data.observations[w.episode], &data.targets[w.episode]);
        let steps = tgt.len() / a;
        for t in 0..rows {
            let k = w.from + t;
            if k >= steps || k >= w.start + len {
                break;
            }
            let r = t * b + j;
            s.obs[r * d..(r + 1) * d].copy_from_slice(&obs[k * d..(k + 1) * d]);
            // Only an episode's first step resets; a later window goes on from its state.
            s.starts[r] = if k == 0 { 1.0 } else { 0.0 };
            target[r * a..(r + 1) * a].copy_from_slice(&tgt[k * a..(k + 1) * a]);
            weight[r] = if k < w.start {
                0.0
            } else {
                data.weights
                    .get(w.episode)
                    .and_then(|ws| ws.get(k))
                    .copied()
                    .unwrap_or(1.0)
            };
        }
    }
    (s, target, weight)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demos() -> Demonstrations {
        Demonstrations {
            recipe: "teacher: test".into(),
            obs_dim: 2,
            act_dim: 3,
            episodes: vec![
                Demonstration {
                    seed: 7,
                    success: true,
                    observations: vec![0.5, -1.0, 2.0, 3.0],
                    actions: vec![0.1, 0.2, 0.3, -0.1, -0.2, -0.3],
                    weights: vec![],
                },
                Demonstration {
                    seed: 9,
                    success: false,
                    observations: vec![],
                    actions: vec![],
                    weights: vec![],
                },
            ],
        }
    }

    #[test]
    fn demonstrations_round_trip_and_refuse_a_cut_file() {
        let dir = std::env::temp_dir().join(format!("omninav-demos-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("d.bin");
        let d = demos();
        d.save(&path).unwrap();
        assert_eq!(Demonstrations::load(&path).unwrap(), d);
        assert_eq!(d.steps(), 2);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(
            Demonstrations::load(&path)
                .unwrap_err()
                .contains("truncated")
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
