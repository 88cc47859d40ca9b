//! `xtask memory-ablation --profile smoke` end to end: every policy of the section trained
//! in its own folder (PPO's and PPO-GRU's shared with the other experiments), every
//! condition scored, the report written from the data, and a second run reusing it all.

use serde_json::Value;

mod common;
use common::xtask;

#[test]
fn smoke_memory_ablation_scores_every_policy_on_every_condition() {
    let out = tempfile::tempdir().unwrap();
    let args = ["memory-ablation", "--profile", "smoke", "--jobs", "2"];
    xtask(&args, out.path());
    common::plan_matches_the_run("memory-ablation", out.path());
    let dir = out.path().join("memory-ablation/smoke");
    let s: Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for f in s["files"].as_array().unwrap() {
        assert!(dir.join(f.as_str().unwrap()).exists(), "{f}");
    }
    let r = &s["results"];
    // Two conditions × four policies; two trained-under policies on two conditions.
    let conditions = r["conditions"].as_array().unwrap();
    assert_eq!(conditions.len(), 2);
    for c in conditions {
        assert_eq!(c["rows"].as_array().unwrap().len(), 4);
    }
    let under = &r["trained_under"][0];
    assert_eq!(under["on_condition"].as_array().unwrap().len(), 2);
    assert_eq!(under["on_full"].as_array().unwrap().len(), 2);
    assert_eq!(r["speeds"]["points"].as_array().unwrap().len(), 2);
    assert!(!r["verdicts"].as_array().unwrap().is_empty());
    // 4 policies × 2 conditions + 2 × 2, 2 episodes each, and the header.
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert!(csv.starts_with("condition,trained_under,planner,"));
    assert_eq!(csv.lines().count(), 1 + 2 * (4 * 2 + 2 * 2));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for part in [
        "## Answers",
        "PPO-GRU against PPO-stack4",
        "## Trained under",
    ] {
        assert!(report.contains(part), "{part}");
    }
    // One folder per policy and seed, named by slug: PPO's is the other experiments'.
    let policies = out.path().join("policies/smoke");
    for slug in [
        "ppo",
        "ppo-gru",
        "ppo-stack",
        "ppo-lstm",
        "ppo-fov120",
        "ppo-gru-fov120",
    ] {
        assert!(
            policies.join(format!("{slug}-seed0/checkpoint")).exists(),
            "{slug}"
        );
    }
    let again = xtask(&args, out.path());
    assert!(String::from_utf8_lossy(&again.stdout).contains("up to date"));
    let forced = xtask(&[&args[..], &["--force"]].concat(), out.path());
    let text = String::from_utf8_lossy(&forced.stdout);
    assert!(
        text.contains("reusing the complete policy") && !text.contains("training "),
        "{text}"
    );
}
