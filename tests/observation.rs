//! Degraded observations (issue 16's memory conditions): each changes only what the
//! policy sees — the scenario, the motion, the reward and the infos stay those of the
//! full observation for the same seed and actions — and each is seeded and resumable.

use omninav::env::{Env, ObservationConfig, OmniWheel, OmniWheelConfig, Snapshot};
use rand::{Rng, SeedableRng};
use std::path::Path;

fn env(observation: ObservationConfig) -> OmniWheel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/env/table6.ron");
    let mut config = OmniWheelConfig::load(&path).unwrap();
    config.observation = observation;
    OmniWheel::new(config).unwrap()
}

/// The observations of `steps` random-action steps from `seed`, and the rewards.
fn run(mut e: OmniWheel, seed: u64, steps: usize) -> (Vec<Vec<f32>>, Vec<f32>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (o, _) = e.reset(Some(seed)).unwrap();
    let (mut obs, mut rewards) = (vec![o], vec![]);
    for _ in 0..steps {
        let a: [f32; 3] = std::array::from_fn(|_| rng.random_range(-1.0f32..1.0));
        let s = e.step(&a).unwrap();
        obs.push(s.observation);
        rewards.push(s.reward);
        if s.terminated || s.truncated {
            break;
        }
    }
    (obs, rewards)
}

const LIDAR: std::ops::Range<usize> = 2..38;

#[test]
fn the_default_is_the_full_observation() {
    assert!(ObservationConfig::default().is_full_lidar());
    let mut e = env(ObservationConfig::default());
    e.reset(Some(3)).unwrap();
    let range = e.lidar().config().range;
    for t in 0..100 {
        let s = e.step(&[1.0, (t as f32 * 0.1).sin(), 0.2]).unwrap();
        let sectors: Vec<f32> = e.scan().sectors.iter().map(|r| r / range).collect();
        assert_eq!(s.observation[LIDAR], sectors[..]);
        let v = e.velocity();
        assert_eq!(s.observation[38], v.vx / e.config().robot.limits.linear);
        if s.terminated || s.truncated {
            break;
        }
    }
}

#[test]
fn a_slow_lidar_holds_its_reading_between_reads() {
    let every = 3;
    let full = run(env(ObservationConfig::default()), 3, 200);
    let slow = run(
        env(ObservationConfig {
            lidar_every: every,
            ..Default::default()
        }),
        3,
        200,
    );
    assert_eq!(
        full.1, slow.1,
        "the reward does not depend on what is observed"
    );
    let mut held = 0;
    for (t, (f, s)) in full.0.iter().zip(&slow.0).enumerate() {
        let read = t - t % every as usize;
        assert_eq!(s[LIDAR], full.0[read][LIDAR], "step {t}");
        assert_eq!(s[..2], f[..2]);
        assert_eq!(s[38..], f[38..]);
        held += usize::from(s[LIDAR] != f[LIDAR]);
    }
    assert!(
        held > 50,
        "the robot moves, so held readings differ from fresh ones: {held}"
    );
}

#[test]
fn a_narrow_field_of_view_sees_only_ahead() {
    let fov = ObservationConfig {
        fov_deg: 120.0,
        ..Default::default()
    };
    let visible = fov.visible_sectors(36);
    assert_eq!(visible.iter().filter(|v| **v).count(), 12);
    let full = run(env(ObservationConfig::default()), 5, 150);
    let narrow = run(env(fov), 5, 150);
    assert_eq!(full.1, narrow.1);
    for (f, n) in full.0.iter().zip(&narrow.0) {
        for (j, v) in visible.iter().enumerate() {
            let k = 2 + j;
            assert_eq!(n[k], if *v { f[k] } else { 1.0 });
        }
    }
}

#[test]
fn dropout_blanks_its_share_of_sectors_reproducibly() {
    let cfg = ObservationConfig {
        dropout: 0.3,
        ..Default::default()
    };
    let full = run(env(ObservationConfig::default()), 8, 300);
    let drop = run(env(cfg), 8, 300);
    assert_eq!(drop, run(env(cfg), 8, 300), "seeded by the episode");
    assert_eq!(full.1, drop.1);
    let (mut occupied, mut blanked) = (0usize, 0usize);
    for (f, d) in full.0.iter().zip(&drop.0) {
        for k in LIDAR {
            assert!(d[k] == f[k] || d[k] == 1.0);
            if f[k] < 1.0 {
                occupied += 1;
                blanked += usize::from(d[k] == 1.0);
            }
        }
    }
    let share = blanked as f64 / occupied as f64;
    assert!((share - 0.3).abs() < 0.03, "{share} of {occupied}");
}

#[test]
fn without_velocity_the_last_three_terms_read_zero() {
    let full = run(env(ObservationConfig::default()), 2, 100);
    let blind = run(
        env(ObservationConfig {
            velocity: false,
            ..Default::default()
        }),
        2,
        100,
    );
    assert_eq!(full.1, blind.1);
    for (f, b) in full.0.iter().zip(&blind.0) {
        assert_eq!(b[..38], f[..38]);
        assert_eq!(b[38..], [0.0; 3]);
    }
    assert!(full.0.iter().any(|f| f[38] != 0.0));
}

#[test]
fn a_degraded_observation_resumes_exactly() {
    let cfg = ObservationConfig {
        lidar_every: 4,
        fov_deg: 180.0,
        dropout: 0.2,
        velocity: false,
        ..Default::default()
    };
    let actions: Vec<[f32; 3]> = (0..120)
        .map(|t| [((t as f32) * 0.1).cos(), ((t as f32) * 0.07).sin(), 0.3])
        .collect();
    let mut a = env(cfg);
    a.reset(Some(6)).unwrap();
    let mut whole = Vec::new();
    for act in &actions {
        whole.push(a.step(act).unwrap().observation);
    }
    let mut b = env(cfg);
    b.reset(Some(6)).unwrap();
    for act in &actions[..61] {
        b.step(act).unwrap();
    }
    let saved = b.snapshot();
    let mut c = env(cfg);
    c.restore(saved).unwrap();
    for (t, act) in actions.iter().enumerate().skip(61) {
        assert_eq!(c.step(act).unwrap().observation, whole[t], "step {t}");
    }
}
