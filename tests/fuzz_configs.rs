//! Fuzzing the config and scenario loaders with mutated copies of the shipped files:
//! every mutant either loads or fails with an error; none panics or hangs.
//! `FUZZ_CASES=100000 cargo test --release --test fuzz_configs -- --nocapture` runs more.

use omninav::agent::TrainConfig;
use omninav::env::config::{ConfigError, load_ron, load_scenario};
use omninav::env::{OmniWheel, OmniWheelConfig, RealismConfig, RewardConfig};
use omninav::kinematics::RobotConfig;
use omninav::world::LidarConfig;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Clone, Copy, Debug)]
enum Kind {
    Robot,
    Sensor,
    Reward,
    Realism,
    Scenario,
    Env,
    Train,
}

fn corpus() -> Vec<(Kind, PathBuf)> {
    let c = omninav::configs_dir();
    let mut v = vec![
        (Kind::Robot, c.join("robot.ron")),
        (Kind::Sensor, c.join("sensor.ron")),
        (Kind::Reward, c.join("reward.ron")),
        (Kind::Realism, c.join("realism-nominal.ron")),
    ];
    for d in ["scenarios", "env", "train"] {
        for e in std::fs::read_dir(c.join(d)).unwrap() {
            let p = e.unwrap().path();
            let k = match d {
                "scenarios" => Kind::Scenario,
                "env" => Kind::Env,
                _ => Kind::Train,
            };
            v.push((k, p));
        }
    }
    v
}

/// Loads `path` as `kind`; for what loads, goes on to build and reset an environment.
fn exercise(kind: Kind, path: &Path) -> Result<(), ConfigError> {
    match kind {
        Kind::Robot => load_ron::<RobotConfig>(path).map(drop),
        Kind::Sensor => load_ron::<LidarConfig>(path).map(drop),
        Kind::Reward => load_ron::<RewardConfig>(path).map(drop),
        Kind::Realism => load_ron::<RealismConfig>(path).map(drop),
        Kind::Scenario => {
            let s = load_scenario(path)?;
            let mut cfg = OmniWheelConfig::with_scenario(s);
            cfg.episode.max_steps = 5;
            if let Ok(mut env) = OmniWheel::new(cfg) {
                use omninav::env::Env;
                for seed in 0..3 {
                    if env.reset(Some(seed)).is_ok() {
                        let _ = env.step(&[1.0, 0.0, 0.0]);
                    }
                }
            }
            Ok(())
        }
        Kind::Env => OmniWheelConfig::load(path).map(drop),
        Kind::Train => TrainConfig::load(path).map(drop),
    }
}

fn mutate(text: &str, ops: &[(u8, usize, usize, u8)]) -> String {
    const TOKENS: [&str; 14] = [
        "(", ")", ",", ":", "\"", "-1.0", "0", "nan", "inf", "1e30", "[", "]", "Fixed", "x",
    ];
    let mut s: Vec<u8> = text.as_bytes().to_vec();
    for &(op, a, b, t) in ops {
        if s.is_empty() {
            break;
        }
        let i = a % s.len();
        let j = (i + b % 12).min(s.len());
        match op % 4 {
            0 => {
                s.drain(i..j);
            }
            1 => {
                let tok = TOKENS[t as usize % TOKENS.len()].as_bytes();
                s.splice(i..i, tok.iter().copied());
            }
            2 => {
                // Replace a number-looking run with a token.
                let tok = TOKENS[5 + t as usize % 5].as_bytes();
                let mut e = i;
                while e < s.len() && (s[e].is_ascii_digit() || s[e] == b'.') {
                    e += 1;
                }
                s.splice(i..e, tok.iter().copied());
            }
            _ => {
                let chunk: Vec<u8> = s[i..j].to_vec();
                s.splice(j..j, chunk);
            }
        }
    }
    String::from_utf8_lossy(&s).into_owned()
}

#[test]
fn mutated_configs_load_or_fail_cleanly() {
    let cases: u32 = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let files = corpus();
    let dir = tempfile::tempdir().unwrap();
    // A copy of the whole configs tree, so that the files a mutant names still resolve.
    for (_, p) in &files {
        let rel = p.strip_prefix(omninav::configs_dir()).unwrap();
        let to = dir.path().join(rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(p, to).unwrap();
    }
    let loaded = AtomicUsize::new(0);
    let rejected = AtomicUsize::new(0);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        0..files.len(),
        prop::collection::vec(
            (any::<u8>(), any::<usize>(), any::<usize>(), any::<u8>()),
            1..5,
        ),
    );
    runner
        .run(&strategy, |(f, ops)| {
            let (kind, path) = &files[f];
            let text = std::fs::read_to_string(path).unwrap();
            // The mutant sits beside the copied configs, under its own name.
            let rel = path.strip_prefix(omninav::configs_dir()).unwrap();
            let target = dir.path().join(rel).with_file_name(format!(
                "mutant-{}",
                rel.file_name().unwrap().to_string_lossy()
            ));
            std::fs::write(&target, mutate(&text, &ops)).unwrap();
            match exercise(*kind, &target) {
                Ok(()) => loaded.fetch_add(1, Ordering::Relaxed),
                Err(e) => {
                    // Every error starts with the file it is about (the mutant, or a file
                    // the mutant names): `<path>: ...` or `<path>:<line>:<col>: ...`.
                    let msg = e.to_string();
                    prop_assert!(
                        msg.split(':')
                            .next()
                            .is_some_and(|f| f.ends_with("ron") || f.contains('/')),
                        "{msg}"
                    );
                    rejected.fetch_add(1, Ordering::Relaxed)
                }
            };
            Ok(())
        })
        .unwrap();
    eprintln!(
        "fuzz: {cases} mutants of {} files: {} loaded, {} rejected with an error, 0 panics",
        files.len(),
        loaded.load(Ordering::Relaxed),
        rejected.load(Ordering::Relaxed)
    );
}
