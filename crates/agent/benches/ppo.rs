//! The agent's hot paths: a GRU-512 policy step (batch 1 and 20; the training engine's,
//! and burn's per-op forward for comparison) and one full PPO update on 4100 transitions
//! of the E1a training scenario with Table 4's settings (20 envs, minibatch 2048, 10
//! epochs), for each policy.

use burn::tensor::{Tensor, TensorData};
use criterion::{Criterion, criterion_group, criterion_main};
use omninav_agent::policy::ActorCritic;
use omninav_agent::{
    Backend, BuildPolicy, GruActorCritic, LstmActorCritic, MlpActorCritic, PolicyConfig,
    PolicyKind, TrainConfig, Trainer,
};
use omninav_env::{OmniWheel, OmniWheelConfig, ScenarioSource};
use omninav_world::ScenarioGenerator;
use std::hint::black_box;
use std::time::Duration;

fn env_config() -> OmniWheelConfig {
    OmniWheelConfig::with_scenario(ScenarioSource::Generated(ScenarioGenerator::default()))
}

fn policy_step(c: &mut Criterion) {
    let dev = Backend::default().device();
    let cfg = PolicyConfig::default();
    let p = GruActorCritic::build(&cfg, 41, 3, 0, &dev);
    let (net, params) = (p.host_net(), p.host_params());
    for b in [1usize, 20] {
        let obs = vec![0.1f32; b * 41];
        let mut h = vec![0.0f32; b * 512];
        let (mut mean, mut value) = (vec![0.0f32; b * 3], vec![0.0f32; b]);
        c.bench_function(&format!("gru512_policy_step_batch_{b}"), |bench| {
            bench.iter(|| {
                net.step(&params, black_box(&obs), &mut h, b, &mut mean, &mut value);
                h[0] = 0.0;
            })
        });
        // As a rollout runs it: the batch in two shards on the thread pool.
        c.bench_function(&format!("gru512_policy_step_batch_{b}_2_shards"), |bench| {
            bench.iter(|| {
                net.step_sharded(
                    &params,
                    black_box(&obs),
                    &mut h,
                    b,
                    2,
                    &mut mean,
                    &mut value,
                );
                h[0] = 0.0;
            })
        });
    }
    for b in [1usize, 20] {
        let obs = Tensor::<2>::from_data(TensorData::new(vec![0.1f32; b * 41], [b, 41]), &dev);
        let h = Tensor::<2>::zeros([b, 512], &dev);
        c.bench_function(&format!("burn_gru512_policy_step_batch_{b}"), |bench| {
            bench.iter(|| {
                let (mean, value, h2) = p.step(black_box(obs.clone()), Some(h.clone()));
                // Reading the outputs back is part of a rollout step.
                let _ = mean.into_data();
                let _ = value.into_data();
                h2
            })
        });
    }
}

fn update<P: BuildPolicy>(c: &mut Criterion, name: &str, kind: PolicyKind) {
    let cfg = TrainConfig {
        policy: PolicyConfig {
            kind,
            ..Default::default()
        },
        ..Default::default()
    };
    let envs = (0..20)
        .map(|_| OmniWheel::new(env_config()).unwrap())
        .collect();
    let mut t = Trainer::<P, OmniWheel>::new(cfg, envs, Backend::default().device()).unwrap();
    let batch = t.collect().unwrap();
    c.bench_function(name, |bench| {
        bench.iter(|| t.update_with(black_box(&batch)).unwrap())
    });
    c.bench_function(&format!("{name}_rollout"), |bench| {
        bench.iter(|| t.collect().unwrap())
    });
}

fn updates(c: &mut Criterion) {
    update::<MlpActorCritic>(c, "ppo_update_mlp_3x512_4096", PolicyKind::Mlp);
    update::<GruActorCritic>(c, "ppo_update_gru512_4096", PolicyKind::Gru);
    update::<LstmActorCritic>(c, "ppo_update_lstm512_4096", PolicyKind::Lstm);
}

criterion_group!(steps, policy_step);
criterion_group! {
    name = heavy;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(1));
    targets = updates
}
criterion_main!(steps, heavy);
