//! The paper profile's pretrained policies in docs/results/paper/policies/ (its ablation's,
//! its regime study's and its generalisation study's) still load and act, and still are the policies of the shipped
//! training configs: a change to the model format, to a training config or to an
//! environment file would otherwise orphan them silently (`reproduce --profile paper`
//! would retrain for hours instead of reusing them).

use omninav_agent::TrainConfig;
use omninav_env::OmniWheelConfig;
use std::path::Path;
use std::process::Command;

/// `config` at the training seed a folder `<slug>-seed<seed>` holds: the profile's
/// k-th seed is the config's `seed` + k, and its folder is named by that sum
/// (Ctx::trained), so a folder below the config's seed is of no seed the profile trains.
fn seed_of(mut config: TrainConfig, name: &str, seed: &str) -> TrainConfig {
    let seed: u64 = seed.parse().unwrap();
    assert!(
        seed >= config.seed,
        "{name}: seed {seed} is below its config's first, {}",
        config.seed
    );
    config.seed = seed;
    config
}

#[test]
fn the_shipped_paper_policies_load_act_and_match_their_configs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let shipped = root.join("docs/results/paper/policies");
    let mut dirs: Vec<_> = std::fs::read_dir(&shipped)
        .unwrap_or_else(|e| panic!("{}: {e}", shipped.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    assert!(!dirs.is_empty(), "no policy in {}", shipped.display());
    // Slug -> training config, as the paper profile names them: its main policies and its
    // regime study's readings (the folders the profile's pretrained lookup reads).
    let profile_file = root.join("configs/experiments/paper.ron");
    let profile = omninav_lab::Profile::load(&profile_file).unwrap();
    let mut configs: Vec<(String, String)> = vec![
        ("ppo".into(), profile.policies.ppo.clone()),
        ("ppo-gru".into(), profile.policies.ppo_gru.clone()),
    ];
    for r in profile.regime_study.iter().flat_map(|s| &s.readings) {
        for p in [&r.ppo, &r.ppo_gru] {
            configs.push((p.slug.clone(), p.config.clone()));
        }
    }
    // The generalisation study's (issue 31's navigator among them).
    if let Some(g) = &profile.generalise {
        configs.push((g.generalist.slug.clone(), g.generalist.config.clone()));
        for p in g.navigator.iter().flat_map(|n| n.policies()) {
            configs.push((p.slug.clone(), p.config.clone()));
        }
    }
    let profile_dir = profile_file.parent().unwrap();
    for dir in dirs {
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let (slug, seed) = name.rsplit_once("-seed").expect("<slug>-seed<k>");
        let file = &configs
            .iter()
            .find(|(s, _)| s == slug)
            .unwrap_or_else(|| panic!("{name}: no policy of the paper profile has slug {slug}"))
            .1;
        let cfg_path = profile_dir.join(file);
        // A run shipped part-way with its optimiser state, for scripts/paper-train.sh to
        // resume: its checkpoint must still be of the config, and short of its end.
        if !dir.join("model.bpk").exists() {
            let ck = dir.join("checkpoint");
            assert!(
                ck.join("adam.bin").exists(),
                "{name}: neither a policy nor a resumable run"
            );
            let config = seed_of(TrainConfig::load(&cfg_path).unwrap(), &name, seed);
            let state: serde_json::Value =
                serde_json::from_slice(&std::fs::read(ck.join("state.json")).unwrap()).unwrap();
            let trained: TrainConfig = serde_json::from_value(state["config"].clone()).unwrap();
            assert_eq!(trained, config, "{name}: a partial run of another config");
            assert!(state["steps"].as_u64().unwrap() < config.total_steps);
            continue;
        }
        // What the paper profile would train for this seed (Ctx::trained).
        let config = seed_of(TrainConfig::load(&cfg_path).unwrap(), &name, seed);
        let env = OmniWheelConfig::load(&config.env_path(&cfg_path)).unwrap();
        let state: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("state.json")).unwrap()).unwrap();
        let trained: TrainConfig = serde_json::from_value(state["config"].clone()).unwrap();
        assert_eq!(
            trained, config,
            "{name} was trained with another config than {file} gives now"
        );
        assert!(
            state["steps"].as_u64().unwrap() >= config.total_steps,
            "{name}: partial"
        );
        let shipped_env: OmniWheelConfig =
            ron::from_str(&std::fs::read_to_string(dir.join("env.ron")).unwrap()).unwrap();
        assert_eq!(shipped_env, env, "{name}: the training environment changed");
        assert!(dir.join("metrics.csv").exists() && dir.join("config.ron").exists());

        // The command docs/REPRODUCING.md gives, from the workspace root.
        let out = tempfile::tempdir().unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .current_dir(&root)
            .args([
                "evaluate",
                "--planner",
                "policy",
                "--episodes",
                "2",
                "--checkpoint",
            ])
            .arg(&dir)
            .args(["--env", "configs/env/table6.ron", "--out"])
            .arg(out.path())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["episodes"], 2, "{name}");
        // It acts: the robot moves (a policy that loaded as zeros would stand still).
        let speed = summary["mean_linear_speed"]["mean"].as_f64().unwrap();
        assert!(speed > 0.5, "{name}: mean speed {speed} m/s");
    }
}
