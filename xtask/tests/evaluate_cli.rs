//! `xtask evaluate` runs each planner through the harness and writes parseable outputs.

use std::process::Command;

#[test]
fn evaluate_writes_a_summary_and_episode_rows_for_each_planner() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for planner in ["go-to-goal", "apf", "astar", "dwa"] {
        let out = tempfile::tempdir().unwrap();
        let st = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .current_dir(&root)
            .args([
                "evaluate",
                "--planner",
                planner,
                "--episodes",
                "3",
                "--env",
                "configs/env/u-trap.ron",
                "--out",
            ])
            .arg(out.path())
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{planner}: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["episodes"], 3);
        let rate = summary["success_rate"]["mean"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate));
        let rows = std::fs::read_to_string(out.path().join("episodes.csv")).unwrap();
        assert_eq!(rows.lines().count(), 4, "{planner}");
    }
    // A policy without a checkpoint is a clear error.
    let st = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(&root)
        .args(["evaluate", "--planner", "policy", "--episodes", "1"])
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("--checkpoint"));
}

/// The defaults (the Table 6 environment, the planners' parameter files, the output
/// folder) are found from the workspace, so the command works from any directory.
#[test]
fn evaluate_with_defaults_works_outside_the_workspace() {
    let elsewhere = tempfile::tempdir().unwrap();
    let out = elsewhere.path().join("out");
    let st = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(elsewhere.path())
        .args(["evaluate", "--planner", "apf", "--episodes", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(String::from_utf8_lossy(&st.stdout).contains("configs/env/table6.ron"));
    assert!(out.join("summary.json").exists());
    let help = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["evaluate", "--help"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&help.stdout).contains("<workspace>/configs/env/table6.ron"));
}

/// `export` writes a graph (checked against the engine) and its trace; `evaluate
/// --planner onnx` scores the graph with the checkpoint's outcomes.
#[test]
fn an_exported_policy_scores_as_its_checkpoint() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("policy.onnx");
    let trace = dir.path().join("trace.json");
    let run = |args: &[&std::ffi::OsStr]| {
        let st = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .current_dir(&root)
            .args(args)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&st.stdout).into_owned();
        assert!(
            st.status.success(),
            "{text}{}",
            String::from_utf8_lossy(&st.stderr)
        );
        text
    };
    let os = |s: &str| std::ffi::OsString::from(s);
    let shipped = os("docs/results/paper/policies/ppo-seed0");
    let printed = run(&[
        &os("export"),
        &os("--checkpoint"),
        &shipped,
        &os("--out"),
        model.as_os_str(),
        &os("--trace"),
        trace.as_os_str(),
        &os("--steps"),
        &os("300"),
    ]);
    assert!(printed.contains("checked with tract"), "{printed}");
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    assert!(!t["episodes"].as_array().unwrap().is_empty());
    let mut rows = Vec::new();
    for args in [
        vec![
            os("--planner"),
            os("onnx"),
            os("--model"),
            model.clone().into(),
        ],
        vec![
            os("--planner"),
            os("policy"),
            os("--checkpoint"),
            shipped.clone(),
        ],
    ] {
        let out = dir.path().join(format!("out{}", rows.len()));
        let mut all = vec![os("evaluate"), os("--episodes"), os("4"), os("--out")];
        all.push(out.clone().into());
        all.extend(args);
        let refs: Vec<&std::ffi::OsStr> = all.iter().map(|s| s.as_os_str()).collect();
        run(&refs);
        let csv = std::fs::read_to_string(out.join("episodes.csv")).unwrap();
        // seed, success, collisions, contact steps, …, steps: the outcome columns.
        let outcome: Vec<String> = csv
            .lines()
            .map(|l| l.split(',').take(10).collect::<Vec<_>>().join(","))
            .collect();
        rows.push(outcome);
    }
    assert_eq!(rows[0], rows[1]);
}
