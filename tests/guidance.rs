//! The waypoint goal features (issue 31's navigator): the goal features point at the
//! guide's waypoint, the progress reward is paid along the path (also where the path leads
//! away from the target), the scenario and the motion are those of the unguided
//! environment, and a guided episode resumes exactly from a snapshot.

mod common;

use glam::Vec2;
use omninav::env::{
    Env, EpisodeMode, GoalFeatures, OmniWheel, OmniWheelConfig, ScenarioSource, Snapshot,
    WaypointConfig,
};
use omninav::kinematics::{Pose, world_to_body};
use omninav::world::{Bounds, Scenario, ShapeSpec};
use std::f32::consts::PI;
use std::path::Path;

/// A wall across the straight line from the start to the target, open above y = 6.
fn wall() -> Scenario {
    Scenario {
        name: "wall".into(),
        bounds: Bounds::centred(20.0, 20.0),
        start: Pose::new(-6.0, 0.0, 0.0),
        targets: vec![Vec2::new(6.0, 0.0)],
        static_obstacles: vec![ShapeSpec::Box {
            center: Vec2::new(0.0, -2.0),
            half_extents: Vec2::new(0.25, 8.0),
            angle: 0.0,
        }],
        moving_obstacles: vec![],
    }
}

fn guided(goal: GoalFeatures) -> OmniWheel {
    let mut c = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(wall()));
    c.episode.mode = EpisodeMode::Evaluation;
    c.observation.goal = goal;
    OmniWheel::new(c).unwrap()
}

fn waypoint() -> GoalFeatures {
    GoalFeatures::Waypoint(WaypointConfig::default())
}

#[test]
fn the_goal_features_point_at_the_waypoint_round_the_wall() {
    let mut e = guided(waypoint());
    let (obs, _) = e.reset(Some(0)).unwrap();
    let w = e.goal_point();
    let pose = e.pose();
    let local = world_to_body(pose.theta, w - pose.position());
    assert!((obs[0] - local.length() / 3.0).abs() < 1e-6);
    assert!((obs[1] - local.y.atan2(local.x) / PI).abs() < 1e-6);
    // The target lies straight ahead (bearing 0); the waypoint leads up round the wall.
    assert!(obs[1] > 0.2, "{}", obs[1]);
    let mut plain = guided(GoalFeatures::Target);
    let (o, _) = plain.reset(Some(0)).unwrap();
    assert!(o[1].abs() < 1e-6);
    // Only the goal features differ.
    assert_eq!(obs[2..], o[2..]);
}

#[test]
fn progress_along_the_path_is_rewarded_where_it_leads_away_from_the_target() {
    let mut e = guided(waypoint());
    e.reset(Some(0)).unwrap();
    // Sideways (+y; the robot faces +x, the target): no nearer the target in a straight
    // line, but along the path round the wall.
    let s = e.step(&[0.0, 1.0, 0.0]).unwrap();
    assert!(s.info.terms.attraction > 0.0, "{:?}", s.info.terms);
    let mut plain = guided(GoalFeatures::Target);
    plain.reset(Some(0)).unwrap();
    let p = plain.step(&[0.0, 1.0, 0.0]).unwrap();
    assert!(p.info.terms.attraction <= 0.0, "{:?}", p.info.terms);
    // The motion is the same.
    assert_eq!(s.info.pose, p.info.pose);
    // Towards the wall pays less than along the path.
    let mut at_wall = guided(waypoint());
    at_wall.reset(Some(0)).unwrap();
    let w = at_wall.step(&[1.0, 0.0, 0.0]).unwrap();
    assert!(w.info.terms.attraction < s.info.terms.attraction);
}

#[test]
fn a_guided_episode_resumes_exactly_from_a_snapshot() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/env/train-navigator.ron");
    let config = OmniWheelConfig::load(&path).unwrap();
    assert!(config.observation.goal.waypoint().is_some());
    let mut a = OmniWheel::new(config.clone()).unwrap();
    a.reset(Some(7)).unwrap();
    let act = |t: usize| [0.8, ((t as f32) * 0.07).sin(), 0.1];
    for t in 0..40 {
        if a.step(&act(t)).unwrap().terminated {
            a.reset(None).unwrap();
        }
    }
    let snap = a.snapshot();
    let mut b = OmniWheel::new(config).unwrap();
    b.restore(snap).unwrap();
    common::assert_same_future(&mut a, &mut b, act, 40..120);
}

#[test]
fn a_bad_lookahead_is_an_error_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/env/train-navigator.ron");
    let text = std::fs::read_to_string(&src)
        .unwrap()
        .replace("lookahead: 3.0", "lookahead: 0.1")
        .replace("\"../", "\"");
    for part in [
        "robot.ron",
        "sensor.ron",
        "reward-navigator.ron",
        "realism-random.ron",
    ] {
        std::fs::copy(
            src.parent().unwrap().join("..").join(part),
            dir.path().join(part),
        )
        .unwrap();
    }
    std::fs::create_dir_all(dir.path().join("scenarios")).unwrap();
    std::fs::copy(
        src.parent().unwrap().join("../scenarios/navigator.ron"),
        dir.path().join("scenarios/navigator.ron"),
    )
    .unwrap();
    let file = dir.path().join("bad.ron");
    std::fs::write(&file, text).unwrap();
    let err = OmniWheelConfig::load(&file).unwrap_err().to_string();
    assert!(
        err.contains("bad.ron") && err.contains("observation.goal") && err.contains("lookahead"),
        "{err}"
    );
}

#[test]
fn a_robot_driven_off_the_path_gets_a_new_one_and_resumes_exactly_after_it() {
    let mut a = guided(waypoint());
    a.reset(Some(0)).unwrap();
    // Backwards, away from the path that leads up round the wall: 3 m/s for 2 s.
    for _ in 0..20 {
        a.step(&[-1.0, -0.3, 0.0]).unwrap();
    }
    // The robot left the path more than 2 m behind and the leg was planned again from
    // there: the waypoint lies within the look-ahead plus that 2 m (on the first path it
    // would be 5.6 m off, up at the wall's end).
    let w = a.goal_point();
    let p = a.pose().position();
    assert!((w - p).length() <= 3.0 + 2.0, "waypoint {w} robot {p}");
    let snap = a.snapshot();
    let mut b = guided(waypoint());
    b.restore(snap).unwrap();
    assert_eq!(b.goal_point(), w);
    for t in 0..60 {
        let act = [0.6, ((t as f32) * 0.1).sin(), 0.2];
        let (sa, sb) = (a.step(&act).unwrap(), b.step(&act).unwrap());
        assert_eq!(sa.observation, sb.observation, "step {t}");
        assert_eq!(sa.reward, sb.reward, "step {t}");
        if sa.terminated || sa.truncated {
            break;
        }
    }
}

#[test]
fn the_global_planner_finds_every_leg_of_the_doorway_and_room_families() {
    use omninav::baselines::GlobalPlanner;
    let planner = WaypointConfig::default().planner;
    for name in ["doorways", "rooms"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/env/{name}.ron"));
        let c = OmniWheelConfig::load(&path).unwrap();
        let mut e = OmniWheel::new(c.clone()).unwrap();
        // The layouts of the evaluated episodes 0–39 (episode seed k resets to its own).
        for seed in 0..40 {
            e.reset(Some(seed)).unwrap();
            let s = e.scenario().clone();
            let g = GlobalPlanner::new(planner, &s.bounds, &s.static_obstacles, &c.robot.footprint)
                .unwrap();
            let mut from = s.start.position();
            for (k, &t) in s.targets.iter().enumerate() {
                let reach = 0.9 * c.episode.target_radius;
                assert!(g.plan(from, t, reach).is_ok(), "{name} seed {seed} leg {k}");
                from = t;
            }
        }
    }
}

/// Heads for the waypoint in a straight line at 1 m/s, never turning, blind to the LiDAR
/// and the movers: how far the waypoint alone leads.
fn go_to_waypoint(e: &mut OmniWheel) -> bool {
    loop {
        let p = e.pose();
        let local = world_to_body(p.theta, e.goal_point() - p.position());
        let v = local.normalize_or_zero() * 0.3;
        let s = e.step(&[v.x, v.y, 0.0]).unwrap();
        if s.terminated || s.truncated {
            return s.info.all_reached;
        }
    }
}

#[test]
fn heading_straight_for_the_waypoint_gets_through_doors_rooms_and_dead_ends() {
    // The first navigators' guide kept the sight line half the chassis' width off walls
    // and gave the target itself at a leg's end, round a corner or not: this controller
    // then finished 3 of 40 doorway episodes, 1 of 40 room and 0 of 40 dead-end ones
    // entered from inside, pinned on a jamb or a wall. Now 40, 40 and 40 (and 39 of 40
    // on the held-out three walls of doorways); the misses left are movers it cannot see.
    for name in [
        "doorways",
        "rooms",
        "held-out-three-doorways",
        "movers-corridor-inside",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/env/{name}.ron"));
        let mut c = OmniWheelConfig::load(&path).unwrap();
        c.observation.goal = waypoint();
        let mut e = OmniWheel::new(c).unwrap();
        let reached = (0..40)
            .filter(|&seed| {
                e.reset(Some(seed)).unwrap();
                go_to_waypoint(&mut e)
            })
            .count();
        assert!(reached >= 36, "{name}: {reached} of 40 episodes");
    }
}
