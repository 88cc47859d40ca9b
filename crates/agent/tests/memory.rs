//! A task that needs memory: PPO-GRU and PPO-LSTM learn it, PPO-MLP cannot, and an MLP
//! on a frame stack can exactly when the stack reaches back to the cue.

use omninav_agent::tasks::CueMemory;
use omninav_agent::{
    Backend, BuildPolicy, GruActorCritic, LstmActorCritic, MlpActorCritic, PolicyConfig,
    PolicyKind, TrainConfig, Trainer,
};
use omninav_env::{Env, FrameStack};

const DELAY: usize = 3;

fn config(kind: PolicyKind, frame_stack: usize) -> TrainConfig {
    let mut cfg = TrainConfig {
        policy: PolicyConfig {
            kind,
            frame_stack,
            mlp_hidden: vec![32, 32],
            gru_hidden: 32,
            lstm_hidden: 32,
            ..Default::default()
        },
        seed: 5,
        total_steps: 60_000,
        ..Default::default()
    };
    let p = &mut cfg.ppo;
    p.num_envs = 8;
    p.steps_per_update = 8 * 32;
    p.minibatch_size = 128;
    p.epochs = 4;
    p.actor_lr = 3e-3;
    p.critic_lr = 3e-3;
    p.clip_epsilon = 0.2;
    cfg
}

/// Trains, then scores the deterministic policy: mean answer reward over 200 episodes.
/// `frame_stack > 1` trains on stacked observations; the controller stacks them itself
/// from the bare task's, as it does under the harness.
fn train_and_score<P: BuildPolicy>(kind: PolicyKind, frame_stack: usize, updates: usize) -> f32 {
    let cfg = config(kind, frame_stack);
    let device = Backend::default().device();
    let mut ctl = if frame_stack > 1 {
        let envs = (0..8)
            .map(|_| FrameStack::new(CueMemory::new(DELAY), frame_stack))
            .collect();
        let mut t = Trainer::<P, FrameStack<CueMemory>>::new(cfg, envs, device).unwrap();
        for _ in 0..updates {
            t.train_update().unwrap();
        }
        t.controller()
    } else {
        let envs = (0..8).map(|_| CueMemory::new(DELAY)).collect();
        let mut t = Trainer::<P, CueMemory>::new(cfg, envs, device).unwrap();
        for _ in 0..updates {
            t.train_update().unwrap();
        }
        t.controller()
    };
    let mut env = CueMemory::new(DELAY);
    let mut total = 0.0;
    for ep in 0..200 {
        let (mut obs, _) = env.reset(Some(10_000 + ep)).unwrap();
        ctl.reset();
        loop {
            let s = env.step(&ctl.act(&obs)).unwrap();
            if s.terminated {
                total += s.info.answer_reward;
                break;
            }
            obs = s.observation;
        }
    }
    total / 200.0
}

#[test]
fn gru_remembers_the_cue_and_mlp_cannot() {
    let gru = train_and_score::<GruActorCritic>(PolicyKind::Gru, 1, 120);
    let mlp = train_and_score::<MlpActorCritic>(PolicyKind::Mlp, 1, 120);
    eprintln!("mean answer reward: GRU {gru:.3}, MLP {mlp:.3} (memoryless optimum 0, perfect 1)");
    assert!(gru > 0.8, "GRU only reached {gru}");
    assert!(
        mlp < 0.3,
        "a memoryless MLP cannot beat 0 on average, got {mlp}"
    );
}

#[test]
fn lstm_remembers_the_cue() {
    let lstm = train_and_score::<LstmActorCritic>(PolicyKind::Lstm, 1, 120);
    eprintln!("mean answer reward: LSTM {lstm:.3} (memoryless optimum 0, perfect 1)");
    assert!(lstm > 0.8, "LSTM only reached {lstm}");
}

#[test]
fn a_frame_stack_remembers_exactly_as_far_back_as_it_reaches() {
    // The answer comes at step DELAY: a stack of DELAY + 1 frames still holds the cue of
    // step 0, one of DELAY frames has just dropped it.
    let reaches = train_and_score::<MlpActorCritic>(PolicyKind::Mlp, DELAY + 1, 120);
    let short = train_and_score::<MlpActorCritic>(PolicyKind::Mlp, DELAY, 120);
    eprintln!(
        "mean answer reward: stack of {} {reaches:.3}, of {DELAY} {short:.3}",
        DELAY + 1
    );
    assert!(reaches > 0.8, "a stack reaching the cue only got {reaches}");
    assert!(
        short < 0.3,
        "a stack short of the cue cannot beat 0, got {short}"
    );
}
