//! One OmniWheel step on the default evaluation scene (50 × 50 m walls, 4 movers at
//! 1.4 m/s, 360 beams), with and without the realism filters, with the tracked movers in
//! the observation (the tracker fed every scan), and one step of 20 vectorised copies,
//! serial and parallel.

use criterion::{Criterion, criterion_group, criterion_main};
use omninav_env::{
    Env, GoToGoal, OmniWheel, OmniWheelConfig, ScenarioSource, TrackedMovers, VecEnv,
};
use omninav_world::{MoverGen, ScenarioGenerator, Span};
use std::hint::black_box;

fn config() -> OmniWheelConfig {
    let g = ScenarioGenerator {
        targets: omninav_world::TargetGen {
            count: 3,
            ..Default::default()
        },
        movers: MoverGen {
            count: 4,
            speed: Span(1.4, 1.4),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Generated(g));
    // Long episodes so that resets do not dominate the measurement.
    cfg.episode.max_steps = 100_000;
    cfg
}

fn step_loop(env: &mut OmniWheel, obs: &mut Vec<f32>, ctl: &GoToGoal) {
    let s = env.step(&ctl.action(obs)).unwrap();
    *obs = if s.terminated || s.truncated {
        env.reset(None).unwrap().0
    } else {
        s.observation
    };
}

fn bench(c: &mut Criterion) {
    for (name, realism, movers) in [
        ("env_step_default_scene", false, false),
        ("env_step_default_scene_realism", true, false),
        ("env_step_default_scene_tracked_movers", false, true),
    ] {
        let mut cfg = config();
        cfg.realism.enabled = realism;
        cfg.observation.movers = movers.then(TrackedMovers::default);
        let mut env = OmniWheel::new(cfg).unwrap();
        let ctl = GoToGoal::new(env.config().robot.limits);
        let mut obs = env.reset(Some(1)).unwrap().0;
        c.bench_function(name, |b| {
            b.iter(|| step_loop(&mut env, black_box(&mut obs), &ctl))
        });
    }
    for parallel in [false, true] {
        let envs = (0..20).map(|_| OmniWheel::new(config()).unwrap()).collect();
        let mut v = VecEnv::new(envs, 3).unwrap().with_parallel(parallel);
        let ctl = GoToGoal::new(v.env(0).config().robot.limits);
        let d = v.observation_dim();
        let name = if parallel {
            "vec_env_20_step_parallel"
        } else {
            "vec_env_20_step_serial"
        };
        c.bench_function(name, |b| {
            b.iter(|| {
                let actions: Vec<f32> = v
                    .observations()
                    .chunks(d)
                    .flat_map(|o| ctl.action(o))
                    .collect();
                v.step(black_box(&actions)).unwrap();
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
