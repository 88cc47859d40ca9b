//! The burn reference: PPO's loss and the networks' forward pass by burn's own ops, and a
//! rollout replayed through the engine's minibatch path. The engine's tests compare the
//! update against these (burn's autodiff of [`reference_loss`] gives the oracle
//! gradients); nothing here is on the training path.

use crate::config::PpoConfig;
use crate::policy::ActorCritic;
use crate::ppo::{Batch, Minibatch, gather_shard};
use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor, TensorData};

const LN_2PI: f32 = 1.837_877_1;

/// log N(a | μ, σ) summed over action dimensions: `[B, A]` → `[B]`.
pub fn gaussian_log_prob(mean: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> Tensor<1> {
    let [_, a] = mean.dims();
    let log_std = log_std.unsqueeze_dim::<2>(0);
    let z = (actions - mean) / log_std.clone().exp();
    let quad = z
        .powi_scalar(2)
        .sum_dim(1)
        .squeeze_dim::<1>(1)
        .mul_scalar(-0.5);
    quad - log_std.sum() - 0.5 * a as f32 * LN_2PI
}

/// Entropy of the diagonal Gaussian (independent of the state): `Σ log σ + A(1 + ln 2π)/2`.
pub fn gaussian_entropy(log_std: Tensor<1>) -> Tensor<1> {
    let a = log_std.dims()[0];
    log_std.sum().add_scalar(0.5 * a as f32 * (1.0 + LN_2PI))
}

/// The terms of Eq. 19 for one minibatch, each a one-element tensor.
pub struct Loss {
    /// `−L_CLIP + c1·L_VF − c2·S`.
    pub total: Tensor<1>,
    /// `−L_CLIP`: the negated clipped surrogate (Eq. 14–15).
    pub policy: Tensor<1>,
    /// `L_VF`: mean squared error of the value (Eq. 17).
    pub value: Tensor<1>,
    /// `S`: the policy entropy (Eq. 18).
    pub entropy: Tensor<1>,
    /// `mean((r − 1) − log r)`, an estimate of KL(old ‖ new).
    pub approx_kl: Tensor<1>,
    /// Fraction of samples whose ratio left `[1 − ε, 1 + ε]`.
    pub clip_fraction: Tensor<1>,
}

/// PPO's loss for one minibatch (Eq. 14–19, as listed at [`crate::ppo::update`]). Advantages are
/// normalised within the minibatch: `Â = (A − mean A) / (std A + 1e−8)`.
pub fn ppo_loss(
    new_log_prob: Tensor<1>,
    old_log_prob: Tensor<1>,
    advantages: Tensor<1>,
    values: Tensor<1>,
    returns: Tensor<1>,
    entropy: Tensor<1>,
    cfg: &PpoConfig,
) -> Loss {
    let n = advantages.dims()[0];
    let adv_mean = advantages.clone().mean();
    let centred = advantages - adv_mean.unsqueeze();
    let adv_std = if n > 1 {
        (centred.clone().powi_scalar(2).sum() / (n as f32 - 1.0)).sqrt()
    } else {
        Tensor::ones([1], &centred.device())
    };
    let adv = centred / adv_std.add_scalar(1e-8).unsqueeze();
    let log_ratio = new_log_prob - old_log_prob;
    let ratio = log_ratio.clone().exp();
    let eps = cfg.clip_epsilon;
    let unclipped = ratio.clone() * adv.clone();
    let clipped = ratio.clone().clamp(1.0 - eps, 1.0 + eps) * adv;
    let policy = unclipped.min_pair(clipped).mean().neg();
    let value = (values - returns).powi_scalar(2).mean();
    let total = policy.clone() + value.clone().mul_scalar(cfg.value_coef)
        - entropy.clone().mul_scalar(cfg.entropy_coef);
    let approx_kl = (ratio.clone().sub_scalar(1.0) - log_ratio).mean().detach();
    let clip_fraction = ratio
        .sub_scalar(1.0)
        .abs()
        .greater_elem(eps)
        .float()
        .mean()
        .detach();
    Loss {
        total,
        policy,
        value,
        entropy,
        approx_kl,
        clip_fraction,
    }
}

/// PPO's loss of one minibatch computed on burn tensors by burn's own ops, with
/// `model` on `device` (an autodiff device for gradients): the reference the training
/// engine is tested against.
pub fn reference_loss<P: ActorCritic>(
    model: &P,
    batch: &Batch,
    mb: &Minibatch,
    cfg: &PpoConfig,
    device: &Device,
) -> Loss {
    let t = gather(batch, mb, device);
    let (logp, value, entropy) = evaluate(model, &t);
    ppo_loss(
        logp,
        t.old_log_prob,
        t.advantages,
        value,
        t.returns,
        entropy,
        cfg,
    )
}

/// Replays a whole rollout through the training path (the engine, as the update runs
/// it): the log-probs and values the minibatches would see, in rollout order. For tests
/// and diagnostics.
pub fn replay<P: ActorCritic>(model: &P, batch: &Batch) -> (Vec<f32>, Vec<f32>) {
    let net = model.host_net();
    let params = model.host_params();
    let ls = net.log_std_range();
    let mb = whole(batch, model.hidden_size().is_some());
    let shard = gather_shard(batch, &mb.sequences, mb.len, mb.from_rollout_start);
    let (mean, value) = net.evaluate(&params, &shard);
    let a = batch.act_dim;
    let b = mb.sequences.len();
    let mut lp = vec![0.0; value.len()];
    let mut v = vec![0.0; value.len()];
    // Shard rows are time-major within the minibatch: row = s·B + j.
    for s in 0..mb.len {
        for (j, &(e, t0)) in mb.sequences.iter().enumerate() {
            let row = s * b + j;
            let k = (t0 + s) * batch.envs + e;
            lp[k] = crate::host::loss::gaussian_log_prob(
                &mean[row * a..(row + 1) * a],
                &params[ls.clone()],
                &batch.actions[k * a..(k + 1) * a],
            );
            v[k] = value[row];
        }
    }
    (lp, v)
}

/// The whole rollout as one minibatch: every env's sequence (recurrent) or every
/// transition in rollout order (feed-forward).
fn whole(batch: &Batch, recurrent: bool) -> Minibatch {
    if recurrent {
        Minibatch {
            sequences: (0..batch.envs).map(|e| (e, 0)).collect(),
            len: batch.steps,
            from_rollout_start: true,
        }
    } else {
        Minibatch {
            sequences: (0..batch.steps * batch.envs)
                .map(|k| (k % batch.envs, k / batch.envs))
                .collect(),
            len: 1,
            from_rollout_start: false,
        }
    }
}

/// The minibatch's data as tensors on `device`, sequence-major `[B, T, ·]`.
struct MinibatchTensors {
    obs: Tensor<3>,
    starts: Tensor<2>,
    h0: Option<Tensor<2>>,
    actions: Tensor<2>,
    old_log_prob: Tensor<1>,
    advantages: Tensor<1>,
    returns: Tensor<1>,
}

fn gather(batch: &Batch, mb: &Minibatch, device: &Device) -> MinibatchTensors {
    let (n, d, a) = (batch.envs, batch.obs_dim, batch.act_dim);
    let b = mb.sequences.len();
    let len = mb.len;
    let mut obs = Vec::with_capacity(b * len * d);
    let mut starts = Vec::with_capacity(b * len);
    let mut actions = Vec::with_capacity(b * len * a);
    let mut old = Vec::with_capacity(b * len);
    let mut adv = Vec::with_capacity(b * len);
    let mut ret = Vec::with_capacity(b * len);
    for &(e, t0) in &mb.sequences {
        for t in t0..t0 + len {
            let k = t * n + e;
            obs.extend_from_slice(&batch.observations[k * d..(k + 1) * d]);
            starts.push(batch.starts[k]);
            actions.extend_from_slice(&batch.actions[k * a..(k + 1) * a]);
            old.push(batch.log_probs[k]);
            adv.push(batch.advantages[k]);
            ret.push(batch.returns[k]);
        }
    }
    let h0 = (mb.from_rollout_start && batch.hidden > 0).then(|| {
        let h = batch.hidden;
        let mut v = Vec::with_capacity(b * h);
        for &(e, _) in &mb.sequences {
            v.extend_from_slice(&batch.initial_hidden[e * h..(e + 1) * h]);
        }
        tensor2(v, [b, h], device)
    });
    MinibatchTensors {
        obs: tensor3(obs, [b, len, d], device),
        starts: tensor2(starts, [b, len], device),
        h0,
        actions: tensor2(actions, [b * len, a], device),
        old_log_prob: tensor1(old, device),
        advantages: tensor1(adv, device),
        returns: tensor1(ret, device),
    }
}

/// Log-probs and values of a minibatch under `model`, flattened to `[B·T]`.
fn evaluate<P: ActorCritic>(model: &P, t: &MinibatchTensors) -> (Tensor<1>, Tensor<1>, Tensor<1>) {
    let (mean, value) = model.sequence(t.obs.clone(), t.starts.clone(), t.h0.clone());
    let [b, len, a] = mean.dims();
    let mean = mean.reshape([b * len, a]);
    let log_std = model.log_std();
    let logp = gaussian_log_prob(mean, log_std.clone(), t.actions.clone());
    (logp, value.reshape([b * len]), gaussian_entropy(log_std))
}

fn tensor3(data: Vec<f32>, shape: [usize; 3], device: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(data, shape), device)
}

fn tensor2(data: Vec<f32>, shape: [usize; 2], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data, shape), device)
}

fn tensor1(data: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = data.len();
    Tensor::from_data(TensorData::new(data, [n]), device)
}

/// L2 norm over every parameter of `model`.
pub fn parameter_norm<M: Module>(model: &M) -> f32 {
    struct Sum(Option<Tensor<1>>);
    impl ModuleVisitor for Sum {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let s = param.val().powi_scalar(2).sum();
            self.0 = Some(match self.0.take() {
                Some(t) => t + s,
                None => s,
            });
        }
    }
    let mut v = Sum(None);
    model.visit(&mut v);
    v.0.map(|t| t.into_scalar::<f32>().sqrt()).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dev() -> Device {
        crate::backend::Backend::default().device()
    }

    #[test]
    fn gaussian_log_prob_by_hand() {
        let d = dev();
        let mean = tensor2(vec![0.0, 1.0], [1, 2], &d);
        let log_std = tensor1(vec![0.0, (2.0f32).ln()], &d);
        let a = tensor2(vec![1.0, 2.0], [1, 2], &d);
        let lp: f32 = gaussian_log_prob(mean, log_std.clone(), a).into_scalar::<f32>();
        // −½(1² + (1/2)²) − ln 2 − ln(2π)
        let want = -0.5 * (1.0 + 0.25) - (2.0f32).ln() - LN_2PI;
        assert!((lp - want).abs() < 1e-5, "{lp} vs {want}");
        let h: f32 = gaussian_entropy(log_std).into_scalar::<f32>();
        assert!((h - ((2.0f32).ln() + (1.0 + LN_2PI))).abs() < 1e-5);
    }

    /// Two samples, worked by hand: ε = 0.2, c1 = 0.5, c2 = 0.01.
    #[test]
    fn ppo_loss_terms_by_hand() {
        let d = dev();
        let cfg = PpoConfig {
            clip_epsilon: 0.2,
            value_coef: 0.5,
            entropy_coef: 0.01,
            ..Default::default()
        };
        // ratios e^{0.5} = 1.6487 and e^{−0.1} = 0.9048.
        let new = tensor1(vec![0.5, -0.1], &d);
        let old = tensor1(vec![0.0, 0.0], &d);
        // Advantages (3, 1): mean 2, sample std √2 → normalised (1/√2, −1/√2).
        let adv = tensor1(vec![3.0, 1.0], &d);
        let values = tensor1(vec![1.0, 0.0], &d);
        let returns = tensor1(vec![2.0, 2.0], &d);
        let entropy = tensor1(vec![1.5], &d);
        let l = ppo_loss(new, old, adv, values, returns, entropy, &cfg);
        let s = |t: Tensor<1>| t.into_scalar::<f32>();
        let a = std::f32::consts::FRAC_1_SQRT_2;
        // Sample 1: min(1.6487·a, 1.2·a) = 1.2a. Sample 2: min(0.9048·(−a), 0.9048·(−a)).
        let surrogate = (1.2 * a + 0.904_837_4 * -a) / 2.0;
        assert!((s(l.policy) + surrogate).abs() < 1e-5);
        assert!((s(l.value) - (1.0 + 4.0) / 2.0).abs() < 1e-6);
        let total = -surrogate + 0.5 * 2.5 - 0.01 * 1.5;
        assert!((s(l.total) - total).abs() < 1e-5);
        // approx KL: ((e^0.5 − 1 − 0.5) + (e^−0.1 − 1 + 0.1)) / 2.
        let kl = ((0.5f32.exp() - 1.5) + ((-0.1f32).exp() - 0.9)) / 2.0;
        assert!((s(l.approx_kl) - kl).abs() < 1e-5);
        assert!((s(l.clip_fraction) - 0.5).abs() < 1e-6);
    }
}
