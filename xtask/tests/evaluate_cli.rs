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
