//! The vectorised environment: automatic reset, final observations, determinism
//! across serial, parallel and thread counts.

use omninav::env::{Env, GoToGoal, OmniWheel, OmniWheelConfig, VecEnv};

fn train_config() -> OmniWheelConfig {
    OmniWheelConfig::load(&omninav::configs_dir().join("env/train.ron")).unwrap()
}

/// Drives `n` copies with a mix of the scripted controller and a per-copy bias for
/// `steps` steps; returns every reward, flag and observation seen.
fn rollout(
    n: usize,
    steps: usize,
    parallel: bool,
    max_steps: u32,
) -> Vec<(Vec<f32>, Vec<f32>, Vec<bool>)> {
    let mut cfg = train_config();
    cfg.episode.max_steps = max_steps;
    let envs = (0..n)
        .map(|_| OmniWheel::new(cfg.clone()).unwrap())
        .collect();
    let mut v = VecEnv::new(envs, 7).unwrap().with_parallel(parallel);
    let ctl = GoToGoal::new(v.env(0).config().robot.limits);
    let d = v.observation_dim();
    let mut out = Vec::new();
    for t in 0..steps {
        let actions: Vec<f32> = v
            .observations()
            .chunks(d)
            .enumerate()
            .flat_map(|(i, o)| {
                let mut a = ctl.action(o);
                a[1] += 0.3 * ((t + i) as f32 * 0.1).sin();
                a
            })
            .collect();
        v.step(&actions).unwrap();
        let flags = (0..n).map(|i| v.terminated(i) || v.truncated(i)).collect();
        out.push((v.observations().to_vec(), v.rewards(), flags));
    }
    out
}

#[test]
fn auto_reset_hands_back_the_final_observation() {
    let mut cfg = train_config();
    cfg.episode.max_steps = 5;
    let envs = (0..3)
        .map(|_| OmniWheel::new(cfg.clone()).unwrap())
        .collect();
    let mut v = VecEnv::new(envs, 1).unwrap();
    let first_episode_seeds: Vec<u64> = (0..3).map(|i| v.env(i).episode_seed()).collect();
    for k in 0..5 {
        v.step(&[0.0; 9]).unwrap();
        for i in 0..3 {
            assert_eq!(v.truncated(i), k == 4);
            assert_eq!(v.final_observation(i).is_some(), k == 4);
        }
    }
    for (i, seed) in first_episode_seeds.iter().enumerate() {
        // The final observation is the old episode's; the current one is the new
        // episode's first, from a fresh scenario.
        assert_ne!(
            v.final_observation(i).unwrap(),
            &v.observations()[i * 41..(i + 1) * 41]
        );
        assert_ne!(v.env(i).episode_seed(), *seed);
        assert_eq!(v.env(i).pose(), v.env(i).scenario().start);
        assert_eq!(v.info(i).step, 5, "info is the ended episode's last step");
    }
    // Copies have different scenarios.
    assert_ne!(v.env(0).scenario(), v.env(1).scenario());
}

#[test]
fn parallel_stepping_gives_the_same_numbers_as_serial() {
    let serial = rollout(6, 300, false, 120);
    let parallel = rollout(6, 300, true, 120);
    assert_eq!(serial, parallel);
    assert!(
        serial.iter().any(|s| s.2.iter().any(|f| *f)),
        "some episodes ended"
    );
}

#[test]
fn thread_count_does_not_change_results() {
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| rollout(5, 200, true, 80))
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn wrong_action_length_is_an_error() {
    let envs = (0..2)
        .map(|_| OmniWheel::new(train_config()).unwrap())
        .collect();
    let mut v = VecEnv::new(envs, 0).unwrap();
    assert!(v.step(&[0.0; 5]).is_err());
    let _ = v.env(0).observation_dim();
}

#[test]
fn a_restored_snapshot_continues_identically() {
    let mut cfg = train_config();
    cfg.episode.max_steps = 60;
    cfg.realism.enabled = true; // slip noise draws from each copy's RNG too
    let make = || {
        let envs = (0..4)
            .map(|_| OmniWheel::new(cfg.clone()).unwrap())
            .collect();
        VecEnv::new(envs, 21).unwrap()
    };
    let drive = |v: &mut VecEnv<OmniWheel>, steps: usize| {
        let ctl = GoToGoal::new(v.env(0).config().robot.limits);
        let d = v.observation_dim();
        let mut seen = Vec::new();
        for _ in 0..steps {
            let a: Vec<f32> = v
                .observations()
                .chunks(d)
                .flat_map(|o| ctl.action(o))
                .collect();
            v.step(&a).unwrap();
            seen.push((v.observations().to_vec(), v.rewards()));
        }
        seen
    };
    let mut a = make();
    drive(&mut a, 75);
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    let want = drive(&mut a, 100);
    let mut b = make();
    b.restore(serde_json::from_str(&json).unwrap()).unwrap();
    assert_eq!(drive(&mut b, 100), want);
}
