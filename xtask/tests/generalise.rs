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
    common::plan_matches_the_run("generalise", out.path());
    let dir = out.path().join("generalise/smoke");
    let s: Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for f in s["files"].as_array().unwrap() {
        assert!(dir.join(f.as_str().unwrap()).exists(), "{f}");
    }
    let r = &s["results"];
    // Eleven families (issue 27's doorways and rooms, two held out for issue 31's
    // navigator) × ten contestants (three policies, the navigator and PPO, APF, A*, DWA,
    // and the smoke profile's rivals MPPI and ORCA).
    let families = r["families"].as_array().unwrap();
    assert_eq!(families.len(), 11);
    for f in families {
        assert_eq!(f["rows"].as_array().unwrap().len(), 10);
    }
    let ids: Vec<&str> = r["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [
            "G1", "G1a", "G2", "G3", "G4", "G5", "G6", "G7", "G8", "N1", "N2", "N3", "N4", "N5a",
            "N5b", "N6"
        ]
    );
    // The navigator's claims: MPPI is its rival, the held-out families apart, E2d at two
    // speeds for the navigator, PPO-GRU, PPO, DWA and MPPI.
    let nav = &r["navigator"];
    assert_eq!(nav["rival"], "MPPI");
    assert_eq!(nav["held_out"].as_array().unwrap().len(), 2);
    let e2d = nav["e2d"]["rows"].as_array().unwrap();
    assert_eq!(e2d.len(), 5);
    assert_eq!(e2d[0]["planner"], "PPO-GRU navigator");
    assert_eq!(e2d[4]["rows"].as_array().unwrap().len(), 2);
    assert!(r["pooled"]["structured"].is_array());
    // The generalist, the open-map policy, the navigator and the PPO beside it over the
    // 2 × 2 grid.
    let e4a = r["e4a"].as_array().unwrap();
    assert_eq!(e4a.len(), 4);
    assert_eq!(e4a[2]["policy"], "PPO-GRU navigator");
    assert_eq!(e4a[3]["policy"], "PPO");
    assert_eq!(e4a[0]["cells"].as_array().unwrap().len(), 4);
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert!(csv.starts_with("family,planner,"));
    // Ten contestants, two episodes on each family but the fixed map, which is driven
    // once per run: its episodes would be copies.
    assert_eq!(csv.lines().count(), 1 + 10 * 10 * 2 + 10);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for part in [
        "## Path length and time against A*",
        "## Unseen layouts",
        "## The E4a friction × lag grid",
        "fig_trajectories_u_trap.png",
        "fig_trajectories_corridor.png",
        "fig_trajectories_structured.png",
        "doorways and rooms, pooled",
        "## The navigator against MPPI",
        "held out, pooled (families with movers)",
        "fig_e2d_navigator.png",
    ] {
        assert!(report.contains(part), "{part}");
    }
    let policies = out.path().join("policies/smoke");
    for slug in [
        "ppo-gru",
        "ppo-gru-general",
        "ppo-gru-general-no-corridors",
        "ppo-gru-navigator",
    ] {
        assert!(
            policies.join(format!("{slug}-seed0/checkpoint")).exists(),
            "{slug}"
        );
    }
    // The navigator was trained on waypoint goal features, and is scored on them.
    let env = std::fs::read_to_string(policies.join("ppo-gru-navigator-seed0/env.ron")).unwrap();
    assert!(env.contains("Waypoint"), "{env}");
    // The second run reuses it all and publishes it beside an earlier overview, whose
    // verdicts stay and whose list of what else the folder holds gains the study.
    let published = out.path().join("published");
    std::fs::create_dir_all(published.join("old-study")).unwrap();
    std::fs::write(published.join("old-study/report.md"), "# old").unwrap();
    std::fs::write(
        published.join("README.md"),
        "# overview\n\nverdicts\n\n## Also in this folder\n\n- [old-study](old-study/report.md)\n",
    )
    .unwrap();
    let mut again_args = args.to_vec();
    let to = published.to_str().unwrap();
    again_args.extend(["--publish", to]);
    let again = xtask(&again_args, out.path());
    assert!(String::from_utf8_lossy(&again.stdout).contains("up to date"));
    for f in s["files"].as_array().unwrap() {
        let f = f.as_str().unwrap();
        assert!(
            omninav_lab::report::published_file(&published.join("generalise"), f).is_some(),
            "{f} published"
        );
    }
    let readme = std::fs::read_to_string(published.join("README.md")).unwrap();
    assert!(readme.starts_with("# overview\n\nverdicts\n\n"), "{readme}");
    assert!(
        readme.contains("- [generalise](generalise/report.md)"),
        "{readme}"
    );
    assert!(
        readme.contains("- [old-study](old-study/report.md)"),
        "{readme}"
    );
    assert_eq!(
        readme.matches("## Also in this folder").count(),
        1,
        "{readme}"
    );
}
