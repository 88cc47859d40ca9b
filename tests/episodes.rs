//! Whole episodes of OmniWheel driven by the scripted go-to-goal controller.

mod common;

use common::*;
use glam::Vec2;
use omninav::env::{
    Env, EpisodeMode, FinalTarget, OmniWheel, OmniWheelConfig, ScenarioSource, TimeLimit,
};
use omninav::kinematics::Pose;
use omninav::world::MoverSpec;

#[test]
fn scripted_controller_reaches_every_target_on_an_empty_map() {
    let s = scenario(
        Pose::new(0.0, 0.0, 2.0),
        &[(10.0, 5.0), (-12.0, 8.0), (-3.0, -15.0), (18.0, -18.0)],
    );
    let mut env = env_for(s);
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, truncated) = steps.last().copied().unwrap();
    assert!(terminated && !truncated);
    assert!(last.events.all_targets_reached);
    assert_eq!(last.targets_reached, 4);
    assert_eq!(last.collisions, 0);
    let reached: Vec<usize> = steps
        .iter()
        .filter_map(|s| s.0.events.target_reached)
        .collect();
    assert_eq!(reached, vec![0, 1, 2, 3]);
    // Events: three intermediate targets and the final one.
    let events: f32 = steps.iter().map(|s| s.0.terms.event).sum();
    assert_eq!(events, 3.0 * 400.0 + 1000.0);
    // Total path ≈ sum of leg lengths; the robot goes near-straight at ≤ 3.26 m/s.
    let legs = [
        (0.0, 0.0),
        (10.0, 5.0),
        (-12.0, 8.0),
        (-3.0, -15.0),
        (18.0, -18.0),
    ]
    .windows(2)
    .map(|w| (Vec2::from(w[1]) - Vec2::from(w[0])).length())
    .sum::<f32>();
    let min_steps = ((legs - 4.0) / (3.26 * 0.1)).floor() as usize;
    assert!(
        steps.len() >= min_steps,
        "{} steps for {legs} m",
        steps.len()
    );
    assert!(steps.len() < 2 * min_steps);
}

#[test]
fn scripted_controller_hits_a_disc_on_its_path_and_the_episode_says_so() {
    let s = with_disc(
        scenario(Pose::new(0.0, 0.0, 0.0), &[(15.0, 0.0)]),
        7.0,
        0.0,
        1.5,
    );
    let mut env = env_for(s);
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, truncated) = steps.last().copied().unwrap();
    assert!(terminated && !truncated, "training mode ends on collision");
    assert!(last.events.collision);
    assert_eq!(last.collisions, 1);
    assert_eq!(last.terms.event, -1500.0);
    assert!(!last.events.all_targets_reached);
    // It stopped at the disc: the front of the footprint near x = 7 − 1.5.
    assert!((last.pose.x + 0.383 - 5.5).abs() < 0.4, "{:?}", last.pose);
    assert!(last.clearance <= 0.0);
}

#[test]
fn evaluation_mode_counts_the_collision_undoes_the_move_and_goes_on() {
    let s = with_disc(
        scenario(Pose::new(0.0, 0.0, 0.0), &[(15.0, 0.0)]),
        7.0,
        0.0,
        1.5,
    );
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
    cfg.episode.mode = EpisodeMode::Evaluation;
    cfg.episode.max_steps = 200;
    let mut env = OmniWheel::new(cfg).unwrap();
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, truncated) = steps.last().copied().unwrap();
    // Pushing straight into the disc: stuck, one collision counted, truncated.
    assert!(!terminated && truncated);
    assert_eq!(last.collisions, 1);
    let first = steps.iter().position(|s| s.0.events.collision).unwrap();
    assert!(
        steps[first].0.clearance > 0.0,
        "the move into contact was undone"
    );
    assert_eq!(
        steps[first].0.terms.event, 0.0,
        "no failure penalty in evaluation"
    );
    assert!(steps.iter().all(|s| s.0.clearance > 0.0));
}

fn holding(s: omninav::world::Scenario, max_steps: u32) -> OmniWheel {
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
    cfg.episode.final_target = FinalTarget::Hold;
    cfg.episode.max_steps = max_steps;
    OmniWheel::new(cfg).unwrap()
}

#[test]
fn a_held_final_target_pays_once_and_the_episode_runs_to_the_step_limit() {
    let mut env = holding(
        scenario(Pose::new(0.0, 0.0, 0.0), &[(8.0, 0.0), (8.0, 8.0)]),
        300,
    );
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, truncated) = steps.last().copied().unwrap();
    assert!(!terminated && truncated, "holding ends only at the limit");
    assert_eq!(steps.len(), 300);
    let arrival = steps
        .iter()
        .position(|s| s.0.events.all_targets_reached)
        .unwrap();
    assert!(arrival < 100, "the 16 m are driven in {arrival} steps");
    assert!(steps[arrival].0.all_reached && steps[arrival].0.targets_reached == 2);
    let events: f32 = steps.iter().map(|s| s.0.terms.event).sum();
    assert_eq!(events, 400.0 + 1000.0, "each target pays once");
    assert!(
        steps[arrival..]
            .iter()
            .all(|s| s.0.all_reached && s.0.targets_reached == 2)
    );
    assert!(steps[..arrival].iter().all(|s| !s.0.all_reached));
    assert!(last.success() && last.goal_distance < 1.0, "{last:?}");
    assert_eq!(env.current_target(), 2);
}

#[test]
fn a_mover_hitting_the_robot_after_its_last_target_fails_a_held_episode() {
    // The robot reaches (6, 0) in about 20 steps; a disc pacing across it comes by later.
    let mover = MoverSpec {
        start: Vec2::new(6.0, -12.0),
        end: Vec2::new(6.0, 12.0),
        radius: 1.0,
        speed: 1.0,
        phase: 0.0,
    };
    let s = with_mover(scenario(Pose::new(0.0, 0.0, 0.0), &[(6.0, 0.0)]), mover);
    let mut env = holding(s, 600);
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, _) = steps.last().copied().unwrap();
    let arrival = steps
        .iter()
        .position(|s| s.0.events.all_targets_reached)
        .unwrap();
    assert!(
        arrival < 40 && steps.len() > arrival + 50,
        "{} {}",
        arrival,
        steps.len()
    );
    assert!(
        terminated && last.events.collision && last.all_reached,
        "{last:?}"
    );
    assert_eq!(last.terms.event, -1500.0);
    assert!(
        !last.success(),
        "a collision after the last target is a failure"
    );
}

#[test]
fn a_mover_crossing_the_path_is_hit_by_the_blind_controller() {
    // A disc sweeping across the line y = 0 at x = 6, timed to meet the robot.
    let mover = MoverSpec {
        start: Vec2::new(6.0, -8.0),
        end: Vec2::new(6.0, 8.0),
        radius: 1.0,
        speed: 4.0,
        phase: 0.0,
    };
    let s = with_mover(scenario(Pose::new(0.0, 0.0, 0.0), &[(15.0, 0.0)]), mover);
    let mut env = env_for(s);
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, _) = steps.last().copied().unwrap();
    assert!(terminated && last.events.collision, "{last:?}");
    assert_eq!(last.nearest, omninav::world::ObstacleId::Mover(0));
}

#[test]
fn same_seed_gives_the_same_generated_episode() {
    let path = omninav::configs_dir().join("env/train.ron");
    let cfg = OmniWheelConfig::load(&path).unwrap();
    let run = |seed| {
        let mut env = OmniWheel::new(cfg.clone()).unwrap();
        let steps = drive_to_goal(&mut env, seed);
        (
            env.scenario().clone(),
            steps.iter().map(|s| s.0).collect::<Vec<_>>(),
        )
    };
    let (s1, a) = run(42);
    let (s2, b) = run(42);
    let (s3, _) = run(43);
    assert_eq!(s1, s2);
    assert_eq!(a, b);
    assert_ne!(s1, s3);
}

#[test]
fn nan_action_is_an_error_and_leaves_the_state_untouched() {
    let mut env = env_for(scenario(Pose::default(), &[(10.0, 0.0)]));
    env.reset(Some(0)).unwrap();
    let before = env.pose();
    assert!(env.step(&[f32::NAN, 0.0, 0.0]).is_err());
    assert!(env.step(&[0.0, f32::INFINITY, 0.0]).is_err());
    assert!(env.step(&[0.0, 0.0]).is_err());
    assert_eq!(env.pose(), before);
    let s = env.step(&[2.0, 0.0, 0.0]).unwrap();
    assert!(s.info.action_clipped);
    assert!(s.observation.iter().all(|v| v.is_finite()));
}

#[test]
fn stepping_after_the_end_asks_for_reset() {
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(scenario(
        Pose::default(),
        &[(10.0, 0.0)],
    )));
    cfg.episode.max_steps = 3;
    let mut env = OmniWheel::new(cfg).unwrap();
    env.reset(Some(0)).unwrap();
    for k in 0..3 {
        let s = env.step(&[0.0, 0.0, 0.0]).unwrap();
        assert_eq!(s.truncated, k == 2);
        assert!(!s.terminated);
    }
    assert!(env.step(&[0.0, 0.0, 0.0]).is_err());
    assert!(env.reset(None).is_ok());
}

/// Stands still from the reset to the episode's end: (the last step's event term,
/// terminated, truncated, steps).
fn stand(cfg: OmniWheelConfig) -> (f32, bool, bool, usize) {
    let mut env = OmniWheel::new(cfg).unwrap();
    env.reset(Some(3)).unwrap();
    let mut n = 0;
    loop {
        let s = env.step(&[0.0, 0.0, 0.0]).unwrap();
        n += 1;
        if s.terminated || s.truncated {
            return (s.info.terms.event, s.terminated, s.truncated, n);
        }
    }
}

#[test]
fn under_a_failing_time_limit_running_out_of_steps_is_a_training_failure() {
    let limited = |mode, limit, hold| {
        let s = scenario(Pose::new(0.0, 0.0, 0.0), &[(8.0, 0.0)]);
        let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
        cfg.episode.max_steps = 50;
        cfg.episode.mode = mode;
        cfg.episode.time_limit = limit;
        if hold {
            cfg.episode.final_target = FinalTarget::Hold;
        }
        cfg
    };
    let failure = -omninav::env::RewardConfig::default().failure;
    // The default truncates: no penalty, the value is bootstrapped.
    assert_eq!(
        stand(limited(EpisodeMode::Training, TimeLimit::Truncate, false)),
        (0.0, false, true, 50)
    );
    // Fail: the last step pays the failure penalty and terminates.
    assert_eq!(
        stand(limited(EpisodeMode::Training, TimeLimit::Fail, false)),
        (failure, true, false, 50)
    );
    // Evaluation is unchanged: the harness counts a time-out.
    assert_eq!(
        stand(limited(EpisodeMode::Evaluation, TimeLimit::Fail, false)),
        (0.0, false, true, 50)
    );
    // A robot that reached its last target and holds it has not run out of time.
    let mut env = OmniWheel::new(limited(EpisodeMode::Training, TimeLimit::Fail, true)).unwrap();
    let steps = drive_to_goal(&mut env, 1);
    let (last, terminated, truncated) = steps.last().copied().unwrap();
    assert!(!terminated && truncated && last.success(), "{last:?}");
    assert_eq!(last.terms.event, 0.0);
    // A target reached on the last step: an intermediate one still leaves the episode out of
    // time, the last one ends it a success.
    for (targets, event, success) in [
        (vec![(1.0, 0.0), (20.0, 0.0)], 400.0 + failure, false),
        (vec![(1.0, 0.0)], 1000.0, true),
    ] {
        let s = scenario(Pose::new(-1.5, 0.0, 0.0), &targets);
        let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
        cfg.episode.time_limit = TimeLimit::Fail;
        let probe = drive_to_goal(&mut OmniWheel::new(cfg.clone()).unwrap(), 1);
        let at = probe
            .iter()
            .position(|s| s.0.events.target_reached == Some(0))
            .unwrap();
        cfg.episode.max_steps = at as u32 + 1;
        let steps = drive_to_goal(&mut OmniWheel::new(cfg).unwrap(), 1);
        let (last, terminated, truncated) = steps.last().copied().unwrap();
        assert_eq!(steps.len(), at + 1);
        assert!(terminated && !truncated, "{last:?}");
        assert_eq!((last.terms.event, last.success()), (event, success));
    }
}
