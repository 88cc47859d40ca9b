//! Long soak: OmniWheel stepped with random (also out-of-range) actions across many
//! seeds stays finite, keeps every mover inside the map, and never panics.
//!
//! CI runs 1,000,000 steps. For a longer soak:
//! `SOAK_STEPS=100000000 cargo test --release --test soak -- --nocapture`.

use omninav::env::{Env, EpisodeMode, OmniWheel, OmniWheelConfig};
use rand::{Rng, SeedableRng};

#[test]
fn random_actions_for_a_million_steps_stay_finite_and_in_bounds() {
    let steps: u64 = std::env::var("SOAK_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut configs = Vec::new();
    for name in ["train", "table6", "map50-e2c", "u-trap"] {
        let mut cfg =
            OmniWheelConfig::load(&omninav::configs_dir().join(format!("env/{name}.ron"))).unwrap();
        configs.push(cfg.clone());
        // The same scenario with the realism filters on, at the harsh end of E4a.
        cfg.realism.enabled = true;
        cfg.realism.mu = 0.2;
        cfg.realism.tau_linear = 0.45;
        cfg.realism.tau_angular = 0.05;
        cfg.episode.mode = EpisodeMode::Training;
        configs.push(cfg);
    }
    let mut envs: Vec<OmniWheel> = configs
        .into_iter()
        .map(|c| OmniWheel::new(c).unwrap())
        .collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(2026);
    let (mut done, mut episodes, mut collisions) = (0u64, 0u64, 0u64);
    let mut k = 0usize;
    while done < steps {
        let env = &mut envs[k % 8];
        k += 1;
        env.reset(Some(rng.random())).unwrap();
        episodes += 1;
        let bounds = env.scenario().bounds;
        loop {
            let a: [f32; 3] = [
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
            ];
            let s = env.step(&a).unwrap();
            done += 1;
            assert!(
                s.observation.iter().all(|v| v.is_finite()),
                "non-finite observation {:?}",
                s.observation
            );
            assert!(s.reward.is_finite());
            let p = s.info.pose;
            assert!(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite());
            for m in env.world().movers() {
                assert!(
                    bounds.contains(m.position, m.radius - 1e-3),
                    "mover left the map: {m:?}"
                );
            }
            if s.info.events.collision {
                collisions += 1;
            }
            if s.terminated || s.truncated {
                break;
            }
        }
    }
    eprintln!("soak: {done} steps, {episodes} episodes, {collisions} collisions, no fault");
    assert!(episodes > 100);
}
