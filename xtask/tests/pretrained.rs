//! Pretrained policies named by a profile's `pretrained` folder are used instead of
//! training, only when they are exactly the profile's config and environment.

use std::path::Path;
use std::process::Command;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

fn dynamic_test(profile: &Path, out: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["dynamic-test", "--jobs", "2", "--config"])
        .arg(profile)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_shipped_policy_of_the_same_config_is_used_without_training() {
    let dir = tempfile::tempdir().unwrap();
    let configs = dir.path().join("configs");
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs"),
        &configs,
    );
    let profile = configs.join("experiments/smoke.ron");
    // Train the smoke PPO-GRU once, then ship it the way docs/results/<profile>/policies
    // holds policies: the checkpoint's model and state beside config, env and metrics.
    let first = dir.path().join("first");
    dynamic_test(&profile, &first);
    let trained = first.join("policies/smoke/ppo-gru-seed0");
    let shipped = dir.path().join("shipped/ppo-gru-seed0");
    std::fs::create_dir_all(&shipped).unwrap();
    for f in [
        "checkpoint/model.bpk",
        "checkpoint/state.json",
        "env.ron",
        "metrics.csv",
    ] {
        let name = Path::new(f).file_name().unwrap();
        std::fs::copy(trained.join(f), shipped.join(name)).unwrap();
    }
    let text = std::fs::read_to_string(&profile).unwrap();
    let with_pretrained = text.replacen(
        "    policies:",
        "    pretrained: Some(\"../../shipped\"),\n    policies:",
        1,
    );
    assert_ne!(with_pretrained, text);
    std::fs::write(&profile, &with_pretrained).unwrap();

    let second = dir.path().join("second");
    let log = dynamic_test(&profile, &second);
    assert!(
        log.contains("reusing the pretrained policy shipped in"),
        "{log}"
    );
    assert!(
        !second.join("policies/smoke/ppo-gru-seed0").exists(),
        "trained anyway"
    );
    let summary = |out: &Path| -> serde_json::Value {
        let p = out.join("dynamic-test/smoke/summary.json");
        serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
    };
    for k in ["success_rate", "reward", "collisions"] {
        assert_eq!(
            summary(&first)["results"]["e3"]["row"][k],
            summary(&second)["results"]["e3"]["row"][k],
            "{k}: the shipped copy scores as the policy it was copied from"
        );
    }

    // Another config (here: one more training step) does not take the shipped policy.
    let gru = configs.join("train/smoke-ppo-gru.ron");
    let t = std::fs::read_to_string(&gru).unwrap();
    std::fs::write(&gru, t.replace("total_steps: 256", "total_steps: 384")).unwrap();
    let third = dir.path().join("third");
    let log = dynamic_test(&profile, &third);
    assert!(!log.contains("reusing the pretrained policy"), "{log}");
    assert!(third.join("policies/smoke/ppo-gru-seed0").exists());
}
