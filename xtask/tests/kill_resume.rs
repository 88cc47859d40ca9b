//! A training run killed with SIGKILL and resumed from its last checkpoint ends with
//! the same parameters and metrics as an uninterrupted run with the same seed.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn xtask() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
}

fn write_config(dir: &Path) -> PathBuf {
    let env = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/env/easy.ron");
    let cfg = format!(
        r#"(
    env: "{}",
    policy: (kind: Mlp, mlp_hidden: [32, 32]),
    ppo: (num_envs: 2, steps_per_update: 64, minibatch_size: 64, epochs: 2, actor_lr: 1e-3, critic_lr: 2e-3),
    total_steps: 38400,
    seed: 4,
    checkpoint_every: 1,
)"#,
        env.canonicalize().unwrap().display()
    );
    let path = dir.join("tiny.ron");
    std::fs::write(&path, cfg).unwrap();
    path
}

fn saved_updates(out: &Path) -> usize {
    std::fs::read_to_string(out.join("checkpoint/state.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["updates"].as_u64())
        .unwrap_or(0) as usize
}

/// metrics.csv without the wall-clock column.
fn metrics(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("metrics.csv"))
        .unwrap()
        .lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| *i != 5)
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn a_killed_run_resumes_to_the_same_result() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_config(dir.path());
    let straight = dir.path().join("straight");
    let st = xtask()
        .args(["train", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&straight)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );

    let killed = dir.path().join("killed");
    let mut child = xtask()
        .args(["train", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&killed)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while saved_updates(&killed) < 40 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before it could be killed"
    );
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_kill = saved_updates(&killed);
    assert!(at_kill < 600, "{at_kill}");

    let resumed = xtask()
        .args(["train", "--resume", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&killed)
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );

    assert_eq!(metrics(&killed), metrics(&straight));
    // The burnpack files carry fresh parameter ids; compare what the parameters do.
    use omninav_agent::{Backend, MlpActorCritic, PolicyController};
    let dev = Backend::default().device();
    let mut a =
        PolicyController::<MlpActorCritic>::load(&straight.join("checkpoint"), 41, 3, dev.clone())
            .unwrap();
    let mut b =
        PolicyController::<MlpActorCritic>::load(&killed.join("checkpoint"), 41, 3, dev).unwrap();
    for k in 0..5 {
        let obs: Vec<f32> = (0..41)
            .map(|i| ((i * 7 + k * 13) % 11) as f32 / 11.0 - 0.5)
            .collect();
        assert_eq!(a.act(&obs), b.act(&obs), "final parameters differ");
    }
}
