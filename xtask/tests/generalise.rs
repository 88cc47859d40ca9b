//! `xtask generalise --profile smoke` end to end: the three learned policies trained in
//! their folders (the open-map one is the other experiments' PPO-GRU), every planner
//! scored on every family and over the E4a grid, the report written, a second run reusing
//! it all.

use serde_json::Value;

mod common;
use common::xtask;

#[test]
fn smoke_generalise_scores_every_planner_on_every_family() {
    let out = tempfile::tempdir().unwrap();
    let args = ["generalise", "--profile", "smoke", "--jobs", "2"];
    xtask(&args, out.path());
    let dir = out.path().join("generalise/smoke");
    let s: Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for f in s["files"].as_array().unwrap() {
        assert!(dir.join(f.as_str().unwrap()).exists(), "{f}");
    }
    let r = &s["results"];
    // Nine families (issue 27's doorways and rooms among them) × eight contestants (three
    // policies, APF, A*, DWA, and the smoke profile's rivals MPPI and ORCA).
    let families = r["families"].as_array().unwrap();
    assert_eq!(families.len(), 9);
    for f in families {
        assert_eq!(f["rows"].as_array().unwrap().len(), 8);
    }
    let ids: Vec<&str> = r["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["G1", "G1a", "G2", "G3", "G4", "G5", "G6", "G7", "G8"]);
    assert!(r["pooled"]["structured"].is_array());
    // The generalist and the open-map policy over the 2 × 2 grid.
    let e4a = r["e4a"].as_array().unwrap();
    assert_eq!(e4a.len(), 2);
    assert_eq!(e4a[0]["cells"].as_array().unwrap().len(), 4);
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert!(csv.starts_with("family,planner,"));
    // Eight contestants, two episodes on each family but the fixed map, which is driven
    // once per run: its episodes would be copies.
    assert_eq!(csv.lines().count(), 1 + 8 * 8 * 2 + 8);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for part in [
        "## Path length and time against A*",
        "## Unseen layouts",
        "## The E4a friction × lag grid",
        "fig_trajectories_u_trap.png",
        "fig_trajectories_corridor.png",
        "fig_trajectories_structured.png",
        "doorways and rooms, pooled",
    ] {
        assert!(report.contains(part), "{part}");
    }
    let policies = out.path().join("policies/smoke");
    for slug in ["ppo-gru", "ppo-gru-general", "ppo-gru-general-no-corridors"] {
        assert!(
            policies.join(format!("{slug}-seed0/checkpoint")).exists(),
            "{slug}"
        );
    }
    let again = xtask(&args, out.path());
    assert!(String::from_utf8_lossy(&again.stdout).contains("up to date"));
}
