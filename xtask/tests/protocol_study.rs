//! The evaluation-protocol study and sampled-action scoring, end to end on the smoke
//! profile: the study writes both protocols' numbers, reuses its work, and a sampled
//! evaluation reproduces on any thread count.

use serde_json::Value;

mod common;
use common::xtask;

/// episodes.csv without the timing columns, which are the only ones allowed to differ.
fn without_timing(csv: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].contains("plan_us"))
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
        })
        .collect()
}

#[test]
fn smoke_protocol_study_scores_both_protocols_and_sampled_scores_reproduce() {
    let out = tempfile::tempdir().unwrap();
    let args = ["protocol-study", "--profile", "smoke", "--jobs", "2"];
    xtask(&args, out.path());
    common::plan_matches_the_run("protocol-study", out.path());
    let dir = out.path().join("protocol-study/smoke");
    let s: Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for f in s["files"].as_array().unwrap() {
        assert!(dir.join(f.as_str().unwrap()).exists(), "{f}");
    }
    // Two arms × one final environment × two protocols.
    let finals = s["results"]["finals"].as_array().unwrap();
    assert_eq!(finals.len(), 4);
    for mode in ["Mean", "Sampled"] {
        assert_eq!(finals.iter().filter(|f| f["actions"] == mode).count(), 2);
    }
    // Two snapshots per arm, each scored both ways.
    let curves = std::fs::read_to_string(dir.join("curves.csv")).unwrap();
    assert_eq!(curves.lines().count(), 1 + 2 * 2);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("sampled actions") && report.contains("mean action"));
    let again = xtask(&args, out.path());
    assert!(String::from_utf8_lossy(&again.stdout).contains("up to date"));

    // A snapshot scored with sampled actions: the same records on 1 and 2 threads, and
    // the summary says which protocol it used.
    let snap = out
        .path()
        .join("policies/smoke/protocol-study/ppo-gru-seed0/snap-256");
    let snap = snap.to_str().unwrap();
    let mut runs = Vec::new();
    for jobs in ["1", "2"] {
        let eval = out.path().join(format!("eval-{jobs}"));
        let eval_args = [
            "evaluate",
            "--planner",
            "policy",
            "--checkpoint",
            snap,
            "--actions",
            "sampled",
            "--env",
            "configs/env/train-fast.ron",
            "--episodes",
            "3",
            "--jobs",
            jobs,
        ];
        let o = xtask(&eval_args, &eval);
        assert!(String::from_utf8_lossy(&o.stdout).contains("sampled actions"));
        let summary: Value =
            serde_json::from_slice(&std::fs::read(eval.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["actions"], "Sampled");
        runs.push(without_timing(
            &std::fs::read_to_string(eval.join("episodes.csv")).unwrap(),
        ));
    }
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0].len(), 3);
}

#[test]
fn an_experiment_scored_with_sampled_actions_writes_its_own_folder() {
    let out = tempfile::tempdir().unwrap();
    xtask(
        &[
            "dynamic-test",
            "--profile",
            "smoke",
            "--jobs",
            "2",
            "--actions",
            "sampled",
        ],
        out.path(),
    );
    let dir = out.path().join("dynamic-test/smoke-sampled");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("**sampled actions**"), "{report}");
    assert!(report.contains("--actions sampled"));
    assert!(!out.path().join("dynamic-test/smoke").exists());
    // The policies are the profile's, shared by both protocols.
    assert!(out.path().join("policies/smoke/ppo-gru-seed0").exists());
}
