//! The recurrent path: our masked GRU and LSTM loops against burn's `Gru` and `Lstm`,
//! and replaying a recorded rollout through the minibatch path.

use burn::nn::LstmState;
use burn::tensor::{Distribution, Tensor};
use omninav_agent::policy::RecurrentCell;
use omninav_agent::reference::replay;
use omninav_agent::tasks::CueMemory;
use omninav_agent::{
    Backend, BuildPolicy, GruActorCritic, LstmActorCritic, PolicyConfig, PolicyKind, TrainConfig,
    Trainer,
};
use rand::SeedableRng;

fn small_gru() -> PolicyConfig {
    PolicyConfig {
        kind: PolicyKind::Gru,
        gru_hidden: 16,
        ..Default::default()
    }
}

#[test]
fn masked_cell_matches_burns_gru_when_nothing_resets() {
    let dev = Backend::default().device();
    dev.seed(3);
    let p = GruActorCritic::new(
        &small_gru(),
        5,
        2,
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(3),
        &dev,
    );
    let x = Tensor::<3>::random([4, 7, 5], Distribution::Normal(0.0, 1.0), &dev);
    let h0 = Tensor::<2>::random([4, 16], Distribution::Normal(0.0, 0.5), &dev);
    let ours = p
        .gru()
        .seq(x.clone(), Tensor::zeros([4, 7], &dev), Some(h0.clone()));
    let theirs = p.gru().forward(x, Some(h0));
    let diff: f32 = (ours - theirs).abs().max().into_scalar::<f32>();
    assert!(diff < 1e-5, "max difference {diff}");
}

fn small_lstm() -> PolicyConfig {
    PolicyConfig {
        kind: PolicyKind::Lstm,
        lstm_hidden: 16,
        ..Default::default()
    }
}

#[test]
fn masked_cell_matches_burns_lstm_when_nothing_resets() {
    let dev = Backend::default().device();
    dev.seed(5);
    let p = LstmActorCritic::new(
        &small_lstm(),
        5,
        2,
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(5),
        &dev,
    );
    let x = Tensor::<3>::random([4, 7, 5], Distribution::Normal(0.0, 1.0), &dev);
    let h0 = Tensor::<2>::random([4, 16], Distribution::Normal(0.0, 0.5), &dev);
    let c0 = Tensor::<2>::random([4, 16], Distribution::Normal(0.0, 0.5), &dev);
    let s0 = Tensor::cat(vec![h0.clone(), c0.clone()], 1);
    let ours = p
        .lstm()
        .seq(x.clone(), Tensor::zeros([4, 7], &dev), Some(s0));
    let (theirs, last) = p.lstm().forward(x, Some(LstmState::new(c0, h0)));
    let diff: f32 = (ours.clone().narrow(2, 0, 16) - theirs)
        .abs()
        .max()
        .into_scalar::<f32>();
    assert!(diff < 1e-5, "max difference of h {diff}");
    // The carried cell state is burn's too.
    let c_last = ours.narrow(1, 6, 1).narrow(2, 16, 16).squeeze_dim::<2>(1);
    let diff: f32 = (c_last - last.cell).abs().max().into_scalar::<f32>();
    assert!(diff < 1e-5, "max difference of c {diff}");
}

#[test]
fn a_start_inside_a_sequence_zeroes_the_hidden_state() {
    let dev = Backend::default().device();
    dev.seed(4);
    let p = GruActorCritic::new(
        &small_gru(),
        5,
        2,
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(3),
        &dev,
    );
    let x = Tensor::<3>::random([2, 6, 5], Distribution::Normal(0.0, 1.0), &dev);
    let h0 = Tensor::<2>::random([2, 16], Distribution::Normal(0.0, 0.5), &dev);
    let mut s = vec![0.0f32; 12];
    s[3] = 1.0; // env 0 starts an episode at t = 3
    let starts = Tensor::<2>::from_data(burn::tensor::TensorData::new(s, [2, 6]), &dev);
    let masked = p.gru().seq(x.clone(), starts, Some(h0));
    // From t = 3 on, env 0 must equal a fresh run of its tail from zero.
    let tail = x.clone().narrow(0, 0, 1).narrow(1, 3, 3);
    let fresh = p.gru().seq(tail, Tensor::zeros([1, 3], &dev), None);
    let got = masked.narrow(0, 0, 1).narrow(1, 3, 3);
    let diff: f32 = (got - fresh).abs().max().into_scalar::<f32>();
    assert!(diff < 1e-6, "{diff}");
}

#[test]
fn replaying_a_rollout_reproduces_its_log_probs_and_values() {
    replay_matches::<GruActorCritic>(small_gru());
    replay_matches::<LstmActorCritic>(small_lstm());
}

fn replay_matches<P: BuildPolicy + Clone>(policy: PolicyConfig) {
    let mut cfg = TrainConfig {
        policy,
        seed: 11,
        ..Default::default()
    };
    cfg.ppo.num_envs = 3;
    cfg.ppo.steps_per_update = 3 * 14; // episodes of 4 steps: starts inside each sequence
    let envs = (0..3).map(|_| CueMemory::new(3)).collect();
    let mut t = Trainer::<P, CueMemory>::new(cfg, envs, Backend::default().device()).unwrap();
    // A second rollout starts from non-zero hidden states.
    t.collect().unwrap();
    let batch = t.collect().unwrap();
    assert!(batch.starts.iter().filter(|s| **s == 1.0).count() >= 6);
    assert!(batch.initial_hidden.iter().any(|h| *h != 0.0));
    let model = t.model().clone();
    let (lp, v) = replay(&model, &batch);
    for k in 0..lp.len() {
        assert!(
            (lp[k] - batch.log_probs[k]).abs() < 1e-4,
            "log-prob {k}: {} vs {}",
            lp[k],
            batch.log_probs[k]
        );
        assert!(
            (v[k] - batch.values[k]).abs() < 1e-4,
            "value {k}: {} vs {}",
            v[k],
            batch.values[k]
        );
    }
    // Without the episode-start mask the replay would not match.
    let mut unmasked = batch.clone();
    unmasked.starts.iter_mut().for_each(|s| *s = 0.0);
    let (_, v2) = replay(&model, &unmasked);
    let worst = v2
        .iter()
        .zip(&batch.values)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(worst > 1e-3, "the mask made no difference ({worst})");
    let _ = model.hidden_size();
}
