//! The training engine against burn: the same minibatch's loss and gradients, computed by
//! the hand-written forward and backward passes and by burn's autodiff of the
//! step-by-step networks (episode resets at random places, random shard counts).

use burn::module::{ModuleMapper, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use omninav_agent::ppo::{self, Batch, Minibatch};
use omninav_agent::reference;
use omninav_agent::{
    ActorCritic, Backend, BuildPolicy, GruActorCritic, LstmActorCritic, MlpActorCritic,
    PolicyConfig, PolicyKind, PpoConfig,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A module whose parameters are `grads`' gradients of the original's, so that
/// `host_params` lays burn's gradients out as the engine does.
struct GradsAsParams(GradientsParams);

impl ModuleMapper for GradsAsParams {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let id = param.id;
        let g = self.0.get::<D>(id);
        param.map(|t| g.unwrap_or_else(|| t.zeros_like()))
    }
}

/// A random rollout: `envs` sequences of `steps`, starts with probability 0.2 (always at
/// the first step of some envs), advantages and returns of both signs.
fn batch(
    envs: usize,
    steps: usize,
    d: usize,
    a: usize,
    hidden: usize,
    rng: &mut ChaCha8Rng,
) -> Batch {
    let n = envs * steps;
    let mut g = |k: usize, s: f32| {
        (0..k)
            .map(|_| rng.random_range(-s..s))
            .collect::<Vec<f32>>()
    };
    let observations = g(n * d, 2.0);
    let actions = g(n * a, 1.5);
    let log_probs = g(n, 1.0).iter().map(|x| x - 3.0).collect();
    let values = g(n, 1.0);
    let advantages = g(n, 2.0);
    let returns = g(n, 3.0);
    let initial_hidden = g(envs * hidden, 0.9);
    let starts = g(n, 1.0)
        .iter()
        .map(|x| if *x > 0.6 { 1.0 } else { 0.0 })
        .collect();
    Batch {
        steps,
        envs,
        obs_dim: d,
        act_dim: a,
        observations,
        actions,
        log_probs,
        values,
        advantages,
        returns,
        starts,
        initial_hidden,
        hidden,
    }
}

fn rel_err(x: &[f32], y: &[f32]) -> f64 {
    let num: f64 = x.iter().zip(y).map(|(a, b)| ((a - b) as f64).powi(2)).sum();
    let den: f64 = y.iter().map(|b| (*b as f64).powi(2)).sum();
    (num / den.max(1e-30)).sqrt()
}

/// Engine and burn on one minibatch; returns the worst relative error of any parameter
/// tensor's gradient, and checks the loss terms.
fn compare<P: BuildPolicy>(
    pcfg: &PolicyConfig,
    b: &Batch,
    mb: &Minibatch,
    shards: usize,
    seed: u64,
) -> f64 {
    let dev = Backend::default().device().autodiff();
    let cfg = PpoConfig {
        entropy_coef: 0.05,
        clip_epsilon: 0.2,
        ..Default::default()
    };
    let mut model = P::build(pcfg, b.obs_dim, b.act_dim, seed, &dev);
    // Move log σ and the heads off their initial values so every term matters.
    let net = model.host_net();
    let mut p = model.host_params();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xabc);
    for seg in &net.layout().segments {
        if seg.name.contains("head") || seg.name == "log_std" || seg.name.contains("b_") {
            for x in &mut p[seg.range()] {
                *x += rng.random_range(-0.3..0.3);
            }
        }
    }
    model = model.with_host_params(&p);

    let loss = reference::reference_loss(&model, b, mb, &cfg, &dev);
    let want = |t: Tensor<1>| t.into_scalar::<f32>();
    let (w_total, w_policy, w_value) = (
        want(loss.total.clone()),
        want(loss.policy.clone()),
        want(loss.value.clone()),
    );
    let (w_kl, w_clip) = (
        want(loss.approx_kl.clone()),
        want(loss.clip_fraction.clone()),
    );
    let grads = GradientsParams::from_grads(loss.total.backward(), &model);
    let burn_grad = model.clone().map(&mut GradsAsParams(grads)).host_params();

    let shard_data = ppo::shard_data(b, mb, shards);
    let got = net.minibatch_gradient(&p, &shard_data, &cfg);
    let t = got.terms;
    let close = |x: f32, y: f32, what: &str| {
        assert!(
            (x - y).abs() <= 1e-4 * (1.0 + y.abs()),
            "{what}: engine {x}, burn {y}"
        );
    };
    close(t.total, w_total, "total loss");
    close(t.policy, w_policy, "policy loss");
    close(t.value, w_value, "value loss");
    close(t.approx_kl, w_kl, "approx KL");
    close(t.clip_fraction, w_clip, "clip fraction");
    // A tensor's error is judged against its own gradient or, when that nearly cancels
    // (a bias whose per-sample terms sum to little), against a hundredth of the whole
    // gradient: f32 sums of many terms carry an error proportional to the terms, not to
    // their sum, and a scalar near zero fails on rounding alone (seed 130 of the GRU
    // case: a bias gradient 4,000 times smaller than the whole, off by 9e-8). A wrong
    // formula for such a tensor is still off by about its own size, far above 1e-4.
    let norm = |x: &[f32]| x.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
    let floor = 1e-2 * norm(&burn_grad);
    let mut worst = 0.0f64;
    for seg in &net.layout().segments {
        let r = seg.range();
        let (x, y) = (&got.grad[r.clone()], &burn_grad[r]);
        let diff: Vec<f32> = x.iter().zip(y).map(|(a, b)| a - b).collect();
        let e = norm(&diff) / norm(y).max(floor).max(1e-30);
        assert!(
            e <= 1e-4,
            "{}: relative error {e} (own norm {}, whole gradient {})",
            seg.name,
            norm(y),
            norm(&burn_grad)
        );
        worst = worst.max(e);
    }
    worst
}

fn gru_cfg(hidden: usize) -> PolicyConfig {
    PolicyConfig {
        kind: PolicyKind::Gru,
        gru_hidden: hidden,
        ..Default::default()
    }
}

fn lstm_cfg(hidden: usize) -> PolicyConfig {
    PolicyConfig {
        kind: PolicyKind::Lstm,
        lstm_hidden: hidden,
        ..Default::default()
    }
}

/// A rollout of random sequences and a minibatch of a random subset of its envs, in a
/// random order; `state` values of recurrent state per env (zero unless `from_start`).
fn sequences(
    rng: &mut ChaCha8Rng,
    envs: usize,
    steps: usize,
    state: usize,
    from_start: bool,
) -> (Batch, Minibatch) {
    let (d, a) = (5, 3);
    let mut b = batch(envs, steps, d, a, state, rng);
    if !from_start {
        b.initial_hidden.iter_mut().for_each(|h| *h = 0.0);
    }
    let mut order: Vec<usize> = (0..envs).collect();
    order.sort_by_key(|_| rng.random::<u32>());
    order.truncate(rng.random_range(1..=envs));
    let mb = Minibatch {
        sequences: order.iter().map(|e| (*e, 0)).collect(),
        len: steps,
        from_rollout_start: true,
    };
    (b, mb)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn gru_bptt_gradients_match_burns_autodiff(
        seed in 0u64..1000,
        envs in 1usize..5,
        steps in 1usize..10,
        hidden in 1usize..12,
        shards in 1usize..4,
        from_start in any::<bool>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (b, mb) = sequences(&mut rng, envs, steps, hidden, from_start);
        compare::<GruActorCritic>(&gru_cfg(hidden), &b, &mb, shards, seed);
    }

    #[test]
    fn lstm_bptt_gradients_match_burns_autodiff(
        seed in 0u64..1000,
        envs in 1usize..5,
        steps in 1usize..10,
        hidden in 1usize..12,
        shards in 1usize..4,
        from_start in any::<bool>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // The LSTM's state is h and c: twice its width.
        let (b, mb) = sequences(&mut rng, envs, steps, 2 * hidden, from_start);
        compare::<LstmActorCritic>(&lstm_cfg(hidden), &b, &mb, shards, seed);
    }

    #[test]
    fn mlp_gradients_match_burns_autodiff(
        seed in 0u64..1000,
        samples in 1usize..40,
        width in 1usize..12,
        depth in 0usize..3,
        relu in any::<bool>(),
        shards in 1usize..4,
    ) {
        let (d, a) = (4, 2);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let b = batch(8, 5, d, a, 0, &mut rng);
        let mb = Minibatch {
            sequences: (0..samples).map(|_| (rng.random_range(0..8), rng.random_range(0..5))).collect(),
            len: 1,
            from_rollout_start: false,
        };
        let cfg = PolicyConfig {
            kind: PolicyKind::Mlp,
            mlp_hidden: vec![width; depth],
            activation: if relu { omninav_agent::Activation::Relu } else { omninav_agent::Activation::Tanh },
            ..Default::default()
        };
        compare::<MlpActorCritic>(&cfg, &b, &mb, shards, seed);
    }
}

/// At the paper's size, where the products take gemm's blocked paths.
#[test]
fn gru_512_gradients_match_burns_autodiff() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let b = batch(3, 24, 41, 3, 512, &mut rng);
    let mb = Minibatch {
        sequences: vec![(2, 0), (0, 0), (1, 0)],
        len: 24,
        from_rollout_start: true,
    };
    let worst = compare::<GruActorCritic>(&gru_cfg(512), &b, &mb, 2, 5);
    assert!(worst < 1e-4);
}

/// The LSTM at the GRU's paper size, sequences long enough for the packed products.
#[test]
fn lstm_512_gradients_match_burns_autodiff() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let b = batch(3, 24, 41, 3, 2 * 512, &mut rng);
    let mb = Minibatch {
        sequences: vec![(1, 0), (2, 0), (0, 0)],
        len: 24,
        from_rollout_start: true,
    };
    let worst = compare::<LstmActorCritic>(&lstm_cfg(512), &b, &mb, 2, 6);
    assert!(worst < 1e-4);
}

#[test]
fn the_shard_count_changes_results_only_by_rounding_and_threads_not_at_all() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let b = batch(6, 30, 41, 3, 64, &mut rng);
    let mb = Minibatch {
        sequences: (0..6).map(|e| (e, 0)).collect(),
        len: 30,
        from_rollout_start: true,
    };
    let model = GruActorCritic::build(&gru_cfg(64), 41, 3, 1, &Backend::default().device());
    let (net, p) = (model.host_net(), model.host_params());
    let cfg = PpoConfig::default();
    let run = |shards: usize, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            net.minibatch_gradient(&p, &ppo::shard_data(&b, &mb, shards), &cfg)
                .grad
        })
    };
    let one = run(3, 1);
    assert_eq!(one, run(3, 2), "thread count changed the gradient");
    assert_eq!(one, run(3, 3));
    let two = run(2, 2);
    assert!(rel_err(&two, &one) < 1e-5);
}
