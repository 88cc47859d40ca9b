//! Same config and seed, same training numbers, with 1 and with 2 threads.
//!
//! Thread count is fixed per process (`RAYON_NUM_THREADS`, read by rayon's global pool,
//! which the training engine's shards and `VecEnv` both use), so the test re-runs this
//! test binary twice.

use omninav::agent::{Backend, MlpActorCritic, PolicyConfig, PolicyKind, TrainConfig, Trainer};
use omninav::env::{OmniWheel, OmniWheelConfig};
use std::process::Command;

/// Not a test on its own: prints the metrics of a short run, for the test below.
#[test]
#[ignore]
fn print_training_metrics() {
    let env = OmniWheelConfig::load(&omninav::configs_dir().join("env/train.ron")).unwrap();
    let mut cfg = TrainConfig {
        policy: PolicyConfig {
            kind: PolicyKind::Mlp,
            // Big enough that the products take gemm's blocked kernels.
            mlp_hidden: vec![256, 256],
            ..Default::default()
        },
        seed: 77,
        ..Default::default()
    };
    cfg.ppo.num_envs = 8;
    cfg.ppo.steps_per_update = 8 * 256;
    cfg.ppo.minibatch_size = 1024;
    cfg.ppo.epochs = 2;
    let envs = (0..8)
        .map(|_| OmniWheel::new(env.clone()).unwrap())
        .collect();
    let mut t =
        Trainer::<MlpActorCritic, OmniWheel>::new(cfg, envs, Backend::default().device()).unwrap();
    for _ in 0..3 {
        let m = t.train_update().unwrap();
        let p = m.ppo;
        println!(
            "METRIC {} {} {:e} {:e} {:e} {:e} {:e} {:e}",
            m.update,
            m.episodes,
            m.mean_return,
            p.policy_loss,
            p.value_loss,
            p.approx_kl,
            p.grad_norm,
            p.explained_variance
        );
    }
    let mut ctl = t.controller();
    println!("METRIC action {:?}", ctl.act(&[0.1; 41]));
}

fn run_with(threads: usize) -> Vec<String> {
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "print_training_metrics",
            "--ignored",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        // libtest may print "test name ... " on the same line as the first metric.
        .filter_map(|l| l.find("METRIC").map(|i| l[i..].to_string()))
        .collect()
}

#[test]
fn training_gives_identical_numbers_on_one_and_two_threads() {
    let one = run_with(1);
    let two = run_with(2);
    assert_eq!(one.len(), 4, "{one:?}");
    assert_eq!(one, two);
}
