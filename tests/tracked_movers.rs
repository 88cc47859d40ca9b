//! The tracked movers in the observation (issue 31's mover-aware navigator): the slots
//! show the scan-based tracker's movers in the body frame, nearest first, and nothing
//! else of the episode changes; they are empty where the scan shows no mover; an episode
//! with them resumes exactly from a snapshot; and a degraded LiDAR is refused.

mod common;

use glam::Vec2;
use omninav::env::{
    Env, EpisodeMode, ObservationConfig, ObservationLayout, OmniWheel, OmniWheelConfig,
    ScenarioSource, Snapshot, TrackedMovers,
};
use omninav::kinematics::{Pose, world_to_body};
use omninav::world::{Bounds, MoverSpec, Scenario};
use std::path::Path;

const SLOT: usize = TrackedMovers::SLOT;

/// An open 30 × 30 m map, the robot at the origin facing +y, and one mover of radius 0.5
/// crossing 4 m ahead of it from left to right (−x to +x) at 1.5 m/s, with a second one,
/// slower, 7 m ahead.
fn crossing() -> Scenario {
    Scenario {
        name: "crossing".into(),
        bounds: Bounds::centred(30.0, 30.0),
        start: Pose::new(0.0, 0.0, std::f32::consts::FRAC_PI_2),
        targets: vec![Vec2::new(0.0, 12.0)],
        static_obstacles: vec![],
        moving_obstacles: vec![
            MoverSpec {
                start: Vec2::new(-6.0, 4.0),
                end: Vec2::new(6.0, 4.0),
                radius: 0.5,
                speed: 1.5,
                phase: 0.0,
            },
            MoverSpec {
                start: Vec2::new(-3.0, 7.0),
                end: Vec2::new(3.0, 7.0),
                radius: 0.5,
                speed: 0.5,
                phase: 0.0,
            },
        ],
    }
}

fn with_movers(scenario: Scenario, movers: Option<TrackedMovers>) -> OmniWheel {
    let mut c = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(scenario));
    c.episode.mode = EpisodeMode::Evaluation;
    c.observation.movers = movers;
    OmniWheel::new(c).unwrap()
}

#[test]
fn the_slots_show_the_tracked_movers_in_the_body_frame_nearest_first() {
    let mut e = with_movers(crossing(), Some(TrackedMovers::default()));
    let layout = e.layout();
    assert_eq!(layout.movers, 3);
    assert_eq!(
        e.observation_dim(),
        ObservationLayout::paper(36).dim() + 3 * SLOT
    );
    let (obs, _) = e.reset(Some(0)).unwrap();
    assert_eq!(obs.len(), e.observation_dim());
    let m0 = layout.movers_start();
    // Nothing is confirmed from one scan: every slot empty.
    for k in 0..3 {
        assert_eq!(
            obs[m0 + k * SLOT..m0 + (k + 1) * SLOT],
            [0., 0., 0., 0., 0., 1.]
        );
    }
    // Standing for a second, the tracker converges on both movers.
    let mut obs = obs;
    for _ in 0..10 {
        obs = e.step(&[0.0, 0.0, 0.0]).unwrap().observation;
    }
    let movers = e.world().movers().to_vec();
    assert_eq!(movers.len(), 2);
    let pose = e.pose();
    let reach = TrackedMovers::default().reach;
    let linear = e.config().robot.limits.linear;
    for (k, m) in movers.iter().enumerate() {
        let s = &obs[m0 + k * SLOT..m0 + (k + 1) * SLOT];
        assert_eq!(s[0], 1.0, "slot {k}: {s:?}");
        let p = world_to_body(pose.theta, m.position - pose.position()) / reach;
        assert!(
            (s[1] - p.x).abs() < 0.1 / reach,
            "slot {k}: {s:?}, centre {p}"
        );
        assert!(
            (s[2] - p.y).abs() < 0.1 / reach,
            "slot {k}: {s:?}, centre {p}"
        );
        // Facing +y, a mover going +x in the world goes to the robot's right (−y).
        let v = world_to_body(pose.theta, m.velocity) / linear;
        assert!(v.y < -0.1 && v.x.abs() < 1e-3, "{v}");
        assert!(
            (s[3] - v.x).abs() < 0.15 && (s[4] - v.y).abs() < 0.15,
            "slot {k}: {s:?}, {v}"
        );
        let edge = (m.position - pose.position()).length() - m.radius;
        assert!(
            (s[5] - edge / reach).abs() < 0.1 / reach,
            "slot {k}: {s:?}, {edge}"
        );
    }
    // The nearer mover is in the first slot; the third slot is empty.
    assert!(obs[m0 + 5] < obs[m0 + SLOT + 5]);
    assert_eq!(obs[m0 + 2 * SLOT..m0 + 3 * SLOT], [0., 0., 0., 0., 0., 1.]);
    assert_eq!(e.tracks().iter().filter(|t| t.confirmed()).count(), 2);
}

#[test]
fn the_slots_change_only_the_observation_and_stay_empty_without_movers() {
    let mut open = crossing();
    open.moving_obstacles.clear();
    let mut e = with_movers(open, Some(TrackedMovers::default()));
    e.reset(Some(0)).unwrap();
    let m0 = e.layout().movers_start();
    for _ in 0..30 {
        let obs = e.step(&[0.5, 0.2, 0.1]).unwrap().observation;
        assert!(
            obs[m0..]
                .chunks(SLOT)
                .all(|s| s == [0., 0., 0., 0., 0., 1.])
        );
    }
    // With movers, the same episode with and without slots: everything but them alike.
    let (mut a, mut b) = (
        with_movers(crossing(), Some(TrackedMovers::default())),
        with_movers(crossing(), None),
    );
    let (oa, _) = a.reset(Some(3)).unwrap();
    let (ob, _) = b.reset(Some(3)).unwrap();
    assert_eq!(oa[..m0], ob[..]);
    for t in 0..40 {
        let act = [0.6, ((t as f32) * 0.2).sin(), 0.0];
        let (sa, sb) = (a.step(&act).unwrap(), b.step(&act).unwrap());
        assert_eq!(sa.observation[..m0], sb.observation[..], "step {t}");
        assert_eq!(sa.reward, sb.reward);
        assert_eq!(sa.info, sb.info);
        if sa.terminated || sa.truncated {
            break;
        }
    }
}

#[test]
fn an_episode_with_tracked_movers_resumes_exactly_from_a_snapshot() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/env/train-navigator-movers.ron");
    let config = OmniWheelConfig::load(&path).unwrap();
    assert!(config.observation.movers.is_some());
    let mut a = OmniWheel::new(config.clone()).unwrap();
    a.reset(Some(11)).unwrap();
    let act = |t: usize| [0.8, ((t as f32) * 0.07).sin(), 0.1];
    let mut seen = 0;
    for t in 0..60 {
        let s = a.step(&act(t)).unwrap();
        seen += a.tracks().len();
        if s.terminated || s.truncated {
            a.reset(None).unwrap();
        }
    }
    assert!(seen > 0, "the training mixture's episode showed no mover");
    let snap = a.snapshot();
    let mut b = OmniWheel::new(config).unwrap();
    b.restore(snap).unwrap();
    assert_eq!(a.tracks(), b.tracks());
    common::assert_same_future(&mut a, &mut b, act, 60..160);
}

#[test]
fn tracked_movers_need_the_full_lidar_and_a_sane_count() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, observation: &str| {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/env/table6.ron"),
        )
        .unwrap()
        .replace(
            "\"../",
            &format!("\"{}/configs/", env!("CARGO_MANIFEST_DIR")),
        );
        let text = text.trim_end().trim_end_matches(')').to_string()
            + &format!("    observation: {observation},\n)\n");
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let ok = write("ok.ron", "(movers: Some(count: 2))");
    let c = OmniWheelConfig::load(&ok).unwrap();
    assert_eq!(ObservationLayout::of(&c).movers, 2);
    let bad = [
        (
            "dropout.ron",
            "(dropout: 0.1, movers: Some(count: 3))",
            "observation.movers",
        ),
        (
            "count.ron",
            "(movers: Some(count: 0))",
            "observation.movers.count",
        ),
        (
            "reach.ron",
            "(movers: Some(reach: -1.0))",
            "observation.movers.reach",
        ),
        ("field.ron", "(movers: Some(slots: 3))", "slots"),
    ];
    for (name, observation, field) in bad {
        let e = OmniWheelConfig::load(&write(name, observation))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field) && e.contains(name), "{name}: {e}");
    }
    // The paper's observation has no slots and writes no `movers` field.
    let plain = serde_json::to_string(&ObservationConfig::default()).unwrap();
    assert!(!plain.contains("movers"), "{plain}");
}

#[test]
fn a_second_episode_on_the_same_map_sees_what_a_fresh_environment_sees() {
    // The tracker is reset and its static map kept between episodes of one scene: nothing
    // of the first episode may leak into the second.
    let run = |e: &mut OmniWheel, seed: u64| {
        let mut obs = vec![e.reset(Some(seed)).unwrap().0];
        for t in 0..30 {
            let s = e.step(&[0.7, ((t as f32) * 0.3).cos(), 0.2]).unwrap();
            obs.push(s.observation);
            if s.terminated || s.truncated {
                break;
            }
        }
        obs
    };
    let mut used = with_movers(crossing(), Some(TrackedMovers::default()));
    run(&mut used, 1);
    let second = run(&mut used, 2);
    let fresh = run(
        &mut with_movers(crossing(), Some(TrackedMovers::default())),
        2,
    );
    assert_eq!(second, fresh);
    let m0 = used.layout().movers_start();
    assert_eq!(second.last().unwrap()[m0], 1.0, "no mover was tracked");
}
