//! Every shipped config loads and reproduces the paper's defaults; every malformed
//! file in `tests/data/bad_configs/` fails with the error its header names.

use omninav::env::config::{ConfigError, load_ron, load_scenario};
use omninav::env::{OmniWheel, OmniWheelConfig, RealismConfig, RewardConfig, ScenarioSource};
use omninav::kinematics::RobotConfig;
use omninav::world::LidarConfig;
use std::path::Path;

fn configs() -> std::path::PathBuf {
    omninav::configs_dir()
}

#[test]
fn every_environment_file_loads_and_builds() {
    let dir = configs().join("env");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let cfg = OmniWheelConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        OmniWheel::new(cfg).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert!(n >= 5);
}

#[test]
fn every_training_config_loads_with_its_environment() {
    let mut n = 0;
    for entry in std::fs::read_dir(configs().join("train")).unwrap() {
        let path = entry.unwrap().path();
        let cfg = omninav::agent::TrainConfig::load(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let env = cfg.env_path(&path);
        OmniWheelConfig::load(&env).unwrap_or_else(|e| panic!("{}: {e}", env.display()));
        n += 1;
    }
    assert!(n >= 10, "found only {n} training configs");
}

#[test]
fn shipped_part_files_equal_the_paper_defaults() {
    let robot: RobotConfig = load_ron(&configs().join("robot.ron")).unwrap();
    assert_eq!(robot, RobotConfig::default());
    let sensor: LidarConfig = load_ron(&configs().join("sensor.ron")).unwrap();
    assert_eq!(sensor, LidarConfig::default());
    let reward: RewardConfig = load_ron(&configs().join("reward.ron")).unwrap();
    assert_eq!(reward, RewardConfig::default());
    let realism: RealismConfig = load_ron(&configs().join("realism-off.ron")).unwrap();
    assert_eq!(realism, RealismConfig::default());
    let fast: RewardConfig = load_ron(&configs().join("reward-fast.ron")).unwrap();
    assert_eq!(fast.w_dist, 10.0);
    assert_eq!(
        RewardConfig {
            w_dist: 1.0,
            ..fast
        },
        RewardConfig::default()
    );
    // The navigator's preset is the fast one with its three documented changes, no more.
    let nav: RewardConfig = load_ron(&configs().join("reward-navigator.ron")).unwrap();
    assert_eq!(
        (nav.d_ref, nav.d_hard, nav.w_heading),
        (2.5, 0.1, 0.25),
        "reward-navigator.ron"
    );
    assert!(
        nav.w_heading < nav.time_cost,
        "facing the goal must not outweigh the time cost"
    );
    assert_eq!(
        RewardConfig {
            d_ref: fast.d_ref,
            d_hard: fast.d_hard,
            w_heading: fast.w_heading,
            ..nav
        },
        fast
    );
}

#[test]
fn scenario_files_match_the_paper_protocols() {
    let generator =
        |name: &str| match load_scenario(&configs().join("scenarios").join(name)).unwrap() {
            ScenarioSource::Generated(g) => g,
            other => panic!("{name}: {other:?}"),
        };
    let train = generator("train.ron");
    assert_eq!((train.targets.count, train.movers.count), (2, 5));
    assert_eq!(train.movers.speed.0, 1.0);
    let table6 = generator("table6.ron");
    assert_eq!((table6.targets.count, table6.movers.count), (3, 4));
    assert_eq!(table6.movers.speed.0, 1.4);
    let e2c = generator("map50-e2c.ron");
    assert_eq!((e2c.movers.radius.0, e2c.movers.radius.1), (0.5, 1.0));
    assert_eq!(e2c.movers.count, 5);
    assert_eq!(train.generate(5).unwrap(), train.generate(5).unwrap());
    match load_scenario(&configs().join("scenarios/u-trap.ron")).unwrap() {
        ScenarioSource::Fixed(s) => {
            assert_eq!(s.start.position(), glam::Vec2::new(2.0, 10.0));
            assert_eq!(s.targets, vec![glam::Vec2::new(18.0, 10.0)]);
        }
        other => panic!("{other:?}"),
    }
}

fn load_kind(kind: &str, path: &Path) -> Result<(), ConfigError> {
    match kind {
        "reward" => load_ron::<RewardConfig>(path).map(drop),
        "robot" => load_ron::<RobotConfig>(path).map(drop),
        "sensor" => {
            // The loader checks sensors as part of an env; check the same rule here.
            let l: LidarConfig = load_ron(path)?;
            let mut cfg = OmniWheelConfig::load(&configs().join("env/train.ron")).unwrap();
            cfg.lidar = l;
            cfg.validate().map_err(|e| match e {
                ConfigError::Invalid { field, rule, .. } => ConfigError::invalid(path, field, rule),
                other => other,
            })
        }
        "realism" => {
            let mut cfg = OmniWheelConfig::load(&configs().join("env/train.ron")).unwrap();
            cfg.realism = load_ron(path)?;
            cfg.validate().map_err(|e| match e {
                ConfigError::Invalid { field, rule, .. } => ConfigError::invalid(path, field, rule),
                other => other,
            })
        }
        "scenario" => load_scenario(path).map(drop),
        "env" => OmniWheelConfig::load(path).map(drop),
        "train" => omninav::agent::TrainConfig::load(path).map(drop),
        other => panic!("unknown kind {other}"),
    }
}

#[test]
fn malformed_files_fail_with_the_expected_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad_configs");
    let mut n = 0;
    let mut failures = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let header = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(&format!("// {key}: ")))
                .unwrap_or_else(|| panic!("{}: no `{key}` header", path.display()))
                .to_string()
        };
        let err = load_kind(&header("kind"), &path)
            .err()
            .unwrap_or_else(|| panic!("{} loaded without error", path.display()));
        let msg = err.to_string();
        let expect = header("expect");
        if !msg.contains(&expect) {
            failures.push(format!(
                "{}:\n  got:    {msg}\n  wanted: {expect}",
                path.display()
            ));
        }
        n += 1;
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(n >= 10);
}
