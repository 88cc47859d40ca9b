//! `xtask regime-study --profile smoke` end to end: every reading's policies trained in
//! their own folders (the default's shared with the other experiments), Table 6 scored
//! under each reading, every reading ranked under every rule, the predictions scored as
//! registered, and a second run reusing it all.

use serde_json::Value;

mod common;
use common::xtask;

#[test]
fn smoke_regime_study_ranks_every_reading_and_scores_the_predictions() {
    let out = tempfile::tempdir().unwrap();
    let args = ["regime-study", "--profile", "smoke", "--jobs", "2"];
    xtask(&args, out.path());
    common::plan_matches_the_run("regime-study", out.path());
    let dir = out.path().join("regime-study/smoke");
    let s: Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for f in s["files"].as_array().unwrap() {
        assert!(dir.join(f.as_str().unwrap()).exists(), "{f}");
    }
    let r = &s["results"];
    let readings = r["readings"].as_array().unwrap();
    assert_eq!(readings.len(), 3);
    // Three trained readings × two episode counts × three reward sums.
    assert_eq!(r["ranking"].as_array().unwrap().len(), 18);
    assert_eq!(r["fingerprints"].as_array().unwrap().len(), 3);
    // The smoke profile registers one prediction that must hold and one that cannot.
    let preds = r["predictions"].as_array().unwrap();
    let held: Vec<bool> = preds.iter().map(|p| p["held"].as_bool().unwrap()).collect();
    assert_eq!(held, [true, false]);
    let verdicts = r["verdicts"].as_array().unwrap();
    assert_eq!(verdicts.len(), 5);
    assert_eq!(
        verdicts[4]["holds"],
        Value::Bool(false),
        "one prediction missed"
    );
    // Table 6 under each reading: 2 policies × 2 episodes per reading, and the header.
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert!(csv.starts_with("reading,planner,train_seed,"), "{csv}");
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 2);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for part in [
        "## Fingerprints",
        "## Every reading under every rule",
        "## Predictions, written before training",
        "## Table 6 under each reading",
        "(e) the last target holds",
    ] {
        assert!(report.contains(part), "{part}");
    }
    let policies = out.path().join("policies/smoke");
    for slug in [
        "ppo",
        "ppo-gru",
        "hold-ppo",
        "hold-ppo-gru",
        "collision-continues-ppo",
        "collision-continues-ppo-gru",
    ] {
        assert!(
            policies.join(format!("{slug}-seed0/checkpoint")).exists(),
            "{slug}"
        );
    }
    // The hold reading's policies trained on the hold environment.
    let env = std::fs::read_to_string(policies.join("hold-ppo-seed0/env.ron")).unwrap();
    assert!(env.contains("final_target: Hold"), "{env}");
    let again = xtask(&args, out.path());
    assert!(String::from_utf8_lossy(&again.stdout).contains("up to date"));
}
