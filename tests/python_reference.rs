//! The trajectory the Python bindings are checked against (`crates/python/tests`): the
//! Rust environment's observations, rewards and flags for fixed configs, seeds and
//! actions, stored in `crates/python/tests/data/reference_trajectories.json`.
//!
//! This test recomputes the file and fails if it differs, so the Python test always
//! compares against what the Rust environment does now. After a change that is meant to
//! change trajectories: `OMNINAV_BLESS=1 cargo test --release --test python_reference`.

use omninav::env::{Env, OmniWheel, OmniWheelConfig};
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};
use std::path::Path;

/// f32 values stored as the f64 of the same number, so that Python reads back the exact
/// float32 (a shortest-f32 decimal parsed as f64 could round differently).
fn floats(xs: &[f32]) -> Value {
    Value::from(xs.iter().map(|x| *x as f64).collect::<Vec<f64>>())
}

/// Up to `steps` steps of `config` from `seed`; `max_steps`, if given, overrides the
/// episode's step limit (as the Python side's `episode={"max_steps": ...}` does).
fn trajectory(config: &str, seed: u64, steps: usize, max_steps: Option<u32>) -> Value {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cfg = OmniWheelConfig::load(&root.join(config)).unwrap();
    if let Some(m) = max_steps {
        cfg.episode.max_steps = m;
    }
    let mut env = OmniWheel::new(cfg).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (obs, _) = env.reset(Some(seed)).unwrap();
    let mut out = Vec::new();
    for _ in 0..steps {
        // Some components beyond ±1, so that clipping is covered too.
        let action: [f32; 3] = std::array::from_fn(|_| rng.random_range(-1.3f32..1.3));
        let s = env.step(&action).unwrap();
        out.push(json!({
            "action": floats(&action),
            "obs": floats(&s.observation),
            "reward": s.reward as f64,
            "terms": floats(&s.info.terms.values()),
            "terminated": s.terminated,
            "truncated": s.truncated,
        }));
        if s.terminated || s.truncated {
            break;
        }
    }
    let overrides = max_steps.map_or(json!({}), |m| json!({ "episode": { "max_steps": m } }));
    json!({ "config": config, "seed": seed, "overrides": overrides, "reset_obs": floats(&obs), "steps": out })
}

#[test]
fn the_python_reference_trajectories_are_current() {
    let now = json!([
        trajectory("configs/env/train.ron", 7, 150, None),
        // Evaluation mode, cut short: the truncation and the overrides path.
        trajectory("configs/env/table6.ron", 3, 150, Some(60)),
    ]);
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/python/tests/data/reference_trajectories.json");
    let text = serde_json::to_string(&now).unwrap() + "\n";
    if std::env::var_os("OMNINAV_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        stored == text,
        "{} is not what the Rust environment gives now; if the change is meant, rerun with \
         OMNINAV_BLESS=1 (see this file's header)",
        path.display()
    );
}
