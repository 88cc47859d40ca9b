//! PPO actually improves a policy on OmniWheel: one target, no obstacles.

use omninav::agent::{
    ActionMode, ActionPrior, Backend, MlpActorCritic, PolicyConfig, PolicyController, PolicyKind,
    TrainConfig, Trainer,
};
use omninav::env::harness::evaluate;
use omninav::env::{OmniWheel, OmniWheelConfig};

fn env_config() -> OmniWheelConfig {
    let mut cfg = OmniWheelConfig::load(&omninav::configs_dir().join("env/easy.ron")).unwrap();
    cfg.episode.max_steps = 300;
    cfg
}

/// Scored by the same harness as the classical planners.
fn success_rate(ctl: &mut PolicyController<MlpActorCritic>, episodes: u64) -> f32 {
    let seeds: Vec<u64> = (0..episodes).map(|k| 50_000 + k).collect();
    let e = evaluate(ctl, &env_config(), &seeds, false).unwrap();
    e.summary.success_rate.mean as f32
}

/// The guard of docs/AGENT.md's protocol: what is scored is the mean action, so the mean
/// action must do at least about as well as the noisy policy that training measures. A
/// policy that only succeeds thanks to its noise (the failure seen at the paper's setting
/// before the protocol study) fails here.

#[test]
fn ppo_learns_to_reach_a_target() {
    let mut cfg = TrainConfig {
        policy: PolicyConfig {
            kind: PolicyKind::Mlp,
            mlp_hidden: vec![64, 64],
            ..Default::default()
        },
        seed: 3,
        total_steps: 80_000,
        ..Default::default()
    };
    let p = &mut cfg.ppo;
    p.num_envs = 8;
    p.steps_per_update = 8 * 128;
    p.minibatch_size = 256;
    p.epochs = 4;
    p.actor_lr = 1e-3;
    p.critic_lr = 2e-3;
    let envs = (0..8)
        .map(|_| OmniWheel::new(env_config()).unwrap())
        .collect();
    let mut t =
        Trainer::<MlpActorCritic, OmniWheel>::new(cfg, envs, Backend::default().device()).unwrap();
    let before = success_rate(&mut t.controller(), 40);
    let mut last = None;
    while !t.is_done() {
        last = Some(t.train_update().unwrap());
    }
    let after = success_rate(&mut t.controller(), 40);
    let sampled = success_rate(&mut t.controller().with_actions(ActionMode::Sampled), 40);
    let m = last.unwrap();
    eprintln!(
        "mean-action success {before:.2} -> {after:.2} after {} steps; sampled actions {sampled:.2}; \
         training-episode success {:.2}, mean return {:.1}",
        m.steps, m.success_rate, m.mean_return
    );
    assert!(after >= before + 0.5, "success {before} -> {after}");
    assert!(after >= 0.7, "{after}");
    assert!(
        after >= sampled - 0.1 && after >= m.success_rate - 0.15,
        "the mean action ({after}) scores below the noisy policy (sampled {sampled}, training {})",
        m.success_rate
    );
}

/// Issue 31's residual policy: with a go-to-goal prior, an untrained network (head near
/// zero, σ tiny) reaches the target on an open map, in training's own rollouts and
/// through the controller the harness scores; the same network without the prior stands.
#[test]
fn an_action_prior_drives_the_rollouts_and_the_scored_controller() {
    let run = |prior: ActionPrior| {
        let mut cfg = TrainConfig {
            policy: PolicyConfig {
                kind: PolicyKind::Mlp,
                mlp_hidden: vec![16],
                policy_head_gain: 1e-4,
                initial_log_std: -8.0,
                prior,
                ..Default::default()
            },
            seed: 5,
            total_steps: 4 * 300,
            ..Default::default()
        };
        let p = &mut cfg.ppo;
        p.num_envs = 4;
        p.steps_per_update = 4 * 300;
        p.minibatch_size = 300;
        p.epochs = 1;
        let envs = (0..4)
            .map(|_| OmniWheel::new(env_config()).unwrap())
            .collect();
        let mut t =
            Trainer::<MlpActorCritic, OmniWheel>::new(cfg, envs, Backend::default().device())
                .unwrap();
        let scored = success_rate(&mut t.controller(), 10);
        let m = t.train_update().unwrap();
        (m.success_rate, m.episodes, scored)
    };
    let (trained, episodes, scored) = run(ActionPrior::GoalFollow {
        speed: 0.6,
        turn: 0.0,
    });
    assert!(
        episodes >= 4 && trained >= 0.9,
        "rollouts: {trained} of {episodes}"
    );
    assert!(scored >= 0.9, "scored: {scored}");
    let (trained, _, scored) = run(ActionPrior::None);
    assert!(trained == 0.0 && scored == 0.0, "{trained} {scored}");
}
