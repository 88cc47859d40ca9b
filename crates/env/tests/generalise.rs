//! Training on a mixture of worlds and randomised physics (issue 15): the mixture draws
//! its entries in proportion to their weights, deterministically and without touching
//! any other stream; the episode's physics lie in their ranges and survive a snapshot;
//! and the trap families do block the straight route.

use omninav_env::config::{load_ron, load_scenario};
use omninav_env::harness::evaluate;
use omninav_env::{
    Env, GoToGoal, MixtureEntry, OmniWheel, OmniWheelConfig, RealismConfig, ScenarioSource,
    Snapshot,
};
use omninav_world::{Layout, segment_hits};
use std::path::{Path, PathBuf};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

fn env_file(name: &str) -> OmniWheelConfig {
    OmniWheelConfig::load(&configs().join("env").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn mixture(entries: &[(f64, ScenarioSource)]) -> ScenarioSource {
    ScenarioSource::Mixture(
        entries
            .iter()
            .map(|(weight, scenario)| MixtureEntry {
                weight: *weight,
                scenario: scenario.clone(),
            })
            .collect(),
    )
}

#[test]
fn the_general_mixture_draws_its_entries_in_proportion_to_their_weights() {
    let source = load_scenario(&configs().join("scenarios/general.ron")).unwrap();
    let ScenarioSource::Mixture(entries) = &source else {
        panic!("general.ron is a mixture")
    };
    let total: f64 = entries.iter().map(|e| e.weight).sum();
    let n = 20_000u64;
    let mut counts = vec![0usize; entries.len()];
    for seed in 0..n {
        counts[source.entry_for(seed)] += 1;
    }
    for (e, c) in entries.iter().zip(&counts) {
        let p = e.weight / total;
        let sd = (p * (1.0 - p) / n as f64).sqrt();
        let got = *c as f64 / n as f64;
        assert!(
            (got - p).abs() < 4.0 * sd,
            "weight {}: {got} vs {p}",
            e.weight
        );
    }
    // Every entry generates, and its episodes are its own: the drawn layout is the one the
    // entry gives alone for the same seed.
    for seed in 0..60 {
        let i = source.entry_for(seed);
        let s = source.scenario(seed).unwrap();
        assert_eq!(s, entries[i].scenario.scenario(seed).unwrap());
        assert_eq!(s, source.scenario(seed).unwrap());
    }
}

#[test]
fn a_mixture_of_one_source_gives_that_sources_episodes() {
    let train = env_file("train.ron");
    let mut mixed = train.clone();
    mixed.scenario = mixture(&[(3.0, train.scenario.clone())]);
    let (mut a, mut b) = (
        OmniWheel::new(train).unwrap(),
        OmniWheel::new(mixed).unwrap(),
    );
    for seed in [0, 1, 7, 12345] {
        assert_eq!(
            a.reset(Some(seed)).unwrap().0,
            b.reset(Some(seed)).unwrap().0
        );
        for _ in 0..20 {
            let (sa, sb) = (
                a.step(&[0.8, 0.1, 0.2]).unwrap(),
                b.step(&[0.8, 0.1, 0.2]).unwrap(),
            );
            assert_eq!(sa.observation, sb.observation);
            assert_eq!(sa.reward.to_bits(), sb.reward.to_bits());
            if sa.terminated || sa.truncated {
                break;
            }
        }
    }
}

#[test]
fn mixture_errors_name_the_entry_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let write = |text: &str| {
        let p = dir.path().join("mix.ron");
        std::fs::write(&p, text).unwrap();
        load_scenario(&p).unwrap_err().to_string()
    };
    let good = "(weight: 1.0, scenario: Generated(name: \"a\"))";
    let e = write("Mixture([])");
    assert!(e.contains("mix.ron") && e.contains("`mixture`"), "{e}");
    let e = write(&format!(
        "Mixture([{good}, (weight: 0.0, scenario: Generated())])"
    ));
    assert!(e.contains("`mixture[1].weight`"), "{e}");
    let e = write(&format!(
        "Mixture([{good}, (weight: NaN, scenario: Generated())])"
    ));
    assert!(e.contains("`mixture[1].weight`"), "{e}");
    let e = write(&format!(
        "Mixture([{good}, (weight: 1.0, scenario: Generated(movers: (radius: (-1.0, 2.0))))])"
    ));
    assert!(e.contains("`mixture[1].scenario.movers.radius`"), "{e}");
    let e = write(&format!(
        "Mixture([{good}, (weight: 1.0, scenario: Generated(layout: Trap(kinds: [Box])))])"
    ));
    assert!(e.contains("`mixture[1].scenario.layout.kinds`"), "{e}");
    // An entry that cannot be generated is found at load time, whichever entry seed 0 picks.
    let e = write(&format!(
        "Mixture([{good}, (weight: 1e-9, scenario: Generated(map_size: (12.0, 12.0), \
         targets: (count: 1, wall_margin: 1.0, min_spacing: 1.0, max_spacing: 10.0), \
         clearance: 20.0, max_tries: 20))])"
    ));
    assert!(e.contains("mixture[1]"), "{e}");
}

fn randomised(name: &str) -> OmniWheelConfig {
    let mut c = env_file(name);
    c.realism = load_ron::<RealismConfig>(&configs().join("realism-random.ron")).unwrap();
    c
}

#[test]
fn episode_physics_are_drawn_in_range_and_change_no_layout() {
    let mut plain = OmniWheel::new(env_file("train.ron")).unwrap();
    let mut random = OmniWheel::new(randomised("train.ron")).unwrap();
    let mut taus = vec![];
    for seed in 0..40 {
        let (oa, _) = plain.reset(Some(seed)).unwrap();
        let (ob, _) = random.reset(Some(seed)).unwrap();
        assert_eq!(oa, ob, "the observation at reset is the same");
        assert_eq!(plain.scenario(), random.scenario());
        let r = *random.realism();
        assert!(r.enabled);
        assert!((0.05..=0.45).contains(&r.tau_linear) && r.tau_angular == r.tau_linear);
        assert!((0.2..=0.9).contains(&r.mu));
        assert_eq!(plain.realism(), &plain.config().realism);
        taus.push(r.tau_linear);
        // Same seed, same physics.
        random.reset(Some(seed)).unwrap();
        assert_eq!(random.realism(), &r);
    }
    taus.dedup();
    assert!(taus.len() > 30, "τ is drawn per episode");
}

#[test]
fn a_snapshot_with_randomised_physics_restores_exactly() {
    let cfg = randomised("train-general.ron");
    let mut env = OmniWheel::new(cfg.clone()).unwrap();
    let action = |k: usize| [0.9, ((k as f32) * 0.3).sin(), ((k as f32) * 0.7).cos()];
    for seed in [3u64, 4, 5] {
        env.reset(Some(seed)).unwrap();
        for k in 0..25 {
            if env.step(&action(k)).unwrap().terminated {
                env.reset(None).unwrap();
            }
        }
        let state = env.snapshot();
        let physics = *env.realism();
        let mut expect = vec![];
        for k in 25..80 {
            let s = env.step(&action(k)).unwrap();
            expect.push((s.observation.clone(), s.reward.to_bits()));
            if s.terminated || s.truncated {
                break;
            }
        }
        // Into a fresh env, and into one in another episode with other physics.
        for mut other in [OmniWheel::new(cfg.clone()).unwrap(), {
            let mut e = OmniWheel::new(cfg.clone()).unwrap();
            e.reset(Some(seed + 100)).unwrap();
            e
        }] {
            other.restore(state.clone()).unwrap();
            assert_eq!(other.realism(), &physics);
            for (k, (obs, reward)) in expect.iter().enumerate() {
                let s = other.step(&action(k + 25)).unwrap();
                assert_eq!(&s.observation, obs);
                assert_eq!(s.reward.to_bits(), *reward);
            }
        }
    }
}

#[test]
fn the_new_environment_files_load_and_their_traps_cross_the_route() {
    for name in [
        "train-general.ron",
        "u-trap-family-far.ron",
        "u-trap-family-mouth.ron",
        "u-trap-family-inside.ron",
        "corridor-outside.ron",
        "corridor-inside.ron",
    ] {
        let cfg = env_file(name);
        let mut env = OmniWheel::new(cfg).unwrap();
        for seed in 0..20 {
            env.reset(Some(seed)).unwrap();
            let s = env.scenario();
            if name == "train-general.ron" {
                continue;
            }
            let parts = s.static_obstacles[0].parts().unwrap();
            assert!(
                segment_hits(&parts, s.start.position(), s.targets[0]),
                "{name} seed {seed}"
            );
        }
    }
    let c = env_file("train-general.ron");
    assert!(c.realism.enabled && c.realism.tau_range == Some((0.05, 0.45)));
    assert_eq!(c.realism.mu_range, Some((0.2, 0.9)));
}

/// Go-to-goal's success rate over `n` seeded episodes.
fn go_to_goal(config: &OmniWheelConfig, n: u64) -> (f64, f64) {
    let seeds: Vec<u64> = (0..n).collect();
    let e = evaluate(&mut GoToGoal::default(), config, &seeds, false).unwrap();
    let ok = e.records.iter().filter(|r| r.success).count() as f64 / n as f64;
    let stuck = e.records.iter().filter(|r| r.timed_out).count() as f64 / n as f64;
    (ok, stuck)
}

#[test]
fn go_to_goal_is_caught_by_the_trap_families_and_not_on_the_open_map() {
    let n = 40;
    for name in [
        "u-trap-family-far.ron",
        "u-trap-family-mouth.ron",
        "u-trap-family-inside.ron",
        "corridor-outside.ron",
        "corridor-inside.ron",
    ] {
        let trap = env_file(name);
        // The same map, episode settings and target rule with the trap left out.
        let mut open = trap.clone();
        let ScenarioSource::Generated(g) = &mut open.scenario else {
            panic!()
        };
        g.layout = Layout::Open;
        let (trap_ok, trap_stuck) = go_to_goal(&trap, n);
        let (open_ok, _) = go_to_goal(&open, n);
        println!(
            "{name}: go-to-goal success {trap_ok:.3} (timed out {trap_stuck:.3}); \
             same map without the trap {open_ok:.3}"
        );
        assert!(open_ok >= 0.95, "{name}: open {open_ok}");
        assert!(
            trap_ok <= 0.1 && trap_stuck >= 0.9,
            "{name}: trap {trap_ok}"
        );
    }
}
