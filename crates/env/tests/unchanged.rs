//! The shipped environments give, seed for seed, the episodes they gave before scenario
//! mixtures, trap layouts and physics randomisation existed: those draw from streams of
//! their own, and a config that uses none of them must not see a single bit change.
//! The fingerprints were taken from the code before those features (commit ed29155).

use omninav_env::{Env, GoToGoal, OmniWheel, OmniWheelConfig, RealismConfig, config::load_ron};
use std::path::{Path, PathBuf};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// FNV-1a over the bits of every observation and reward of a few go-to-goal episodes.
fn fingerprint(config: OmniWheelConfig) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f32| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut env = OmniWheel::new(config).unwrap();
    let driver = GoToGoal::default();
    for seed in 0..4 {
        let (mut obs, _) = env.reset(Some(seed)).unwrap();
        obs.iter().for_each(|x| eat(*x));
        for _ in 0..60 {
            let step = env.step(&driver.action(&obs)).unwrap();
            step.observation.iter().for_each(|x| eat(*x));
            eat(step.reward);
            obs = step.observation;
            if step.terminated || step.truncated {
                break;
            }
        }
        // The next episode continues the stream: `reset(None)` must not change either.
        let (obs, _) = env.reset(None).unwrap();
        obs.iter().for_each(|x| eat(*x));
    }
    h
}

fn load(name: &str) -> OmniWheelConfig {
    OmniWheelConfig::load(&configs().join("env").join(name)).unwrap()
}

#[test]
fn shipped_environments_are_bit_identical_to_before() {
    let mut nominal = load("train.ron");
    nominal.realism = load_ron::<RealismConfig>(&configs().join("realism-nominal.ron")).unwrap();
    let got = [
        ("train.ron", fingerprint(load("train.ron"))),
        ("train-fast.ron", fingerprint(load("train-fast.ron"))),
        ("table6.ron", fingerprint(load("table6.ron"))),
        ("nonconvex.ron", fingerprint(load("nonconvex.ron"))),
        ("u-trap.ron", fingerprint(load("u-trap.ron"))),
        ("train.ron + realism-nominal", fingerprint(nominal)),
    ];
    if std::env::var_os("OMNINAV_PRINT_FINGERPRINTS").is_some() {
        for (name, h) in &got {
            println!("(\"{name}\", {h:#018x}),");
        }
    }
    let want: [(&str, u64); 6] = GOLDEN;
    assert_eq!(got, want);
}

const GOLDEN: [(&str, u64); 6] = [
    ("train.ron", 0x7a2e3b8ef4199b2f),
    ("train-fast.ron", 0xa954f9cdec4b815d),
    ("table6.ron", 0xb4247f93158a6ede),
    ("nonconvex.ron", 0x00885c163d808e7f),
    ("u-trap.ron", 0xdd588dc85ad945a5),
    ("train.ron + realism-nominal", 0x0e48b2fea8254ac8),
];

/// The navigator's environment (issue 31) gives the episodes it gave the shipped
/// navigator policies' training: waypoints, the path reward and the mixture alike. (Its
/// go-to-goal episodes never leave the path, so the replan of a lost robot is covered by
/// tests/guidance.rs.) The value is that of the second navigators, trained with the
/// navigator reward preset and the guide's sight line at the planner's clearance; the
/// first ones' (commits 3b0c075 to 43c7a3e) was 0xcd4c9df29df56299.
#[test]
fn the_navigator_environment_is_bit_identical_to_its_training() {
    let got = fingerprint(load("train-navigator.ron"));
    if std::env::var_os("OMNINAV_PRINT_FINGERPRINTS").is_some() {
        println!("train-navigator.ron {got:#018x}");
    }
    assert_eq!(got, NAVIGATOR_GOLDEN);
}

const NAVIGATOR_GOLDEN: u64 = 0xef080cadebe15750;
