//! Contact in evaluation mode: a robot never enters or deepens a contact with a fixed
//! obstacle, not even between two poses, and a step in contact fails the episode
//! (issue 11: a robot that started touching a wall drove through it and scored a success).

mod common;

use common::*;
use glam::Vec2;
use omninav::env::{Env, EpisodeMode, OmniWheel, OmniWheelConfig, ScenarioSource};
use omninav::kinematics::{Footprint, Pose};
use omninav::world::{Bounds, MoverSpec, Scenario, ShapeSpec, World};
use proptest::prelude::*;

fn eval_env(s: Scenario, dt: f32, max_steps: u32) -> OmniWheel {
    let mut c = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
    c.episode.mode = EpisodeMode::Evaluation;
    c.episode.dt = dt;
    c.episode.max_steps = max_steps;
    OmniWheel::new(c).unwrap()
}

/// The smallest clearance to the fixed obstacles of the footprint carried along the
/// straight segment between two poses, sampled finely (independent of the env's sweep).
fn segment_clearance(world: &World, fp: &Footprint, a: &Pose, b: &Pose) -> f32 {
    let dth = omninav::kinematics::wrap_angle(b.theta - a.theta);
    (0..=64)
        .map(|k| {
            let s = k as f32 / 64.0;
            let p = Pose::new(
                a.x + (b.x - a.x) * s,
                a.y + (b.y - a.y) * s,
                a.theta + dth * s,
            );
            world.nearest_fixed(fp, &p).clearance
        })
        .fold(f32::INFINITY, f32::min)
}

/// The case: a start whose centre is 0.2 m below a 0.5 m wall, the chassis
/// through it. Validation refuses it and names the wall.
#[test]
fn a_start_whose_footprint_overlaps_a_wall_is_refused() {
    let mut s = scenario(Pose::new(0.0, -0.2, 0.0), &[(0.0, 10.0)]);
    s.static_obstacles.push(ShapeSpec::Box {
        center: Vec2::new(0.0, 0.25),
        half_extents: Vec2::new(5.0, 0.25),
        angle: 0.0,
    });
    let c = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
    let e = OmniWheel::new(c).err().expect("refused").to_string();
    assert!(e.contains("scenario.start"), "{e}");
    assert!(e.contains("static_obstacles[0]"), "{e}");
}

/// Going to the goal through a wall: the robot stops at the wall, is in contact there
/// (it keeps pushing), never passes it, and the episode is no success.
#[test]
fn the_go_to_goal_controller_stops_at_a_wall_and_fails() {
    let mut s = scenario(
        Pose::new(0.0, -3.0, std::f32::consts::FRAC_PI_2),
        &[(0.0, 10.0)],
    );
    s.static_obstacles.push(ShapeSpec::Box {
        center: Vec2::new(0.0, 0.25),
        half_extents: Vec2::new(20.0, 0.25),
        angle: 0.0,
    });
    let mut env = eval_env(s, 0.1, 200);
    let steps = drive_to_goal(&mut env, 0);
    let last = steps.last().unwrap().0;
    assert!(!last.success());
    assert!(last.contact_steps > 0);
    assert_eq!(last.collisions, 1, "one contact begun, held to the end");
    assert!(
        env.pose().y < 0.0,
        "the robot passed the wall: {:?}",
        env.pose()
    );
}

/// A step long enough to jump a thin wall (dt = 0.5 s: 1.6 m at full speed; the wall is
/// 0.05 m): the end poses are both clear, the segment between them is not, so the move is
/// refused.
#[test]
fn a_long_step_cannot_jump_a_thin_wall() {
    let mut s = scenario(Pose::new(0.0, -1.2, 0.0), &[(0.0, 10.0)]);
    s.static_obstacles.push(ShapeSpec::Box {
        center: Vec2::new(0.0, 0.0),
        half_extents: Vec2::new(20.0, 0.025),
        angle: 0.0,
    });
    let mut env = eval_env(s.clone(), 0.5, 40);
    let world = World::new(&s).unwrap();
    let fp = env.config().robot.footprint;
    env.reset(Some(0)).unwrap();
    let mut prev = env.pose();
    let mut last = None;
    for _ in 0..40 {
        // Full speed along the body's +y, which is world +y at heading 0.
        let st = env.step(&[0.0, 1.0, 0.0]).unwrap();
        let now = env.pose();
        assert!(segment_clearance(&world, &fp, &prev, &now) > 0.0);
        prev = now;
        last = Some(st.info);
        if st.terminated || st.truncated {
            break;
        }
    }
    assert!(env.pose().y < 0.0);
    assert!(!last.unwrap().success());
}

/// A mover that drives into a standing robot is contact too, and the episode fails.
#[test]
fn a_mover_driving_into_a_standing_robot_is_contact() {
    let s = with_mover(
        scenario(Pose::new(0.0, 0.0, 0.0), &[(10.0, 10.0)]),
        MoverSpec {
            start: Vec2::new(-5.0, 0.0),
            end: Vec2::new(5.0, 0.0),
            radius: 1.0,
            speed: 1.5,
            phase: 0.0,
        },
    );
    let mut env = eval_env(s, 0.1, 60);
    env.reset(Some(0)).unwrap();
    let mut last = None;
    for _ in 0..60 {
        let st = env.step(&[0.0, 0.0, 0.0]).unwrap();
        last = Some(st.info);
        if st.terminated || st.truncated {
            break;
        }
    }
    let last = last.unwrap();
    assert!(last.contact_steps > 0);
    assert!(last.collisions >= 1);
    assert!(!last.success());
}

/// A random scene on a 16 × 16 m map: boxes (some thin), discs and U-traps, a few movers,
/// a start and one target. Scenes the validation refuses are skipped.
fn scene() -> impl Strategy<Value = Scenario> {
    let shape = prop_oneof![
        (
            -7.0f32..7.0,
            -7.0f32..7.0,
            0.02f32..2.0,
            0.02f32..1.0,
            -3.2f32..3.2
        )
            .prop_map(|(x, y, a, b, angle)| ShapeSpec::Box {
                center: Vec2::new(x, y),
                half_extents: Vec2::new(a, b),
                angle,
            }),
        (-7.0f32..7.0, -7.0f32..7.0, 0.1f32..1.5).prop_map(|(x, y, r)| ShapeSpec::Disc {
            center: Vec2::new(x, y),
            radius: r,
        }),
        (
            -6.0f32..6.0,
            -6.0f32..6.0,
            -3.2f32..3.2,
            1.0f32..3.0,
            1.0f32..3.0,
            0.05f32..0.5
        )
            .prop_map(|(x, y, facing, w, d, t)| ShapeSpec::UTrap {
                base: Vec2::new(x, y),
                facing,
                inner_width: w,
                depth: d,
                thickness: t,
            }),
    ];
    let mover = (
        -6.0f32..6.0,
        -6.0f32..6.0,
        -6.0f32..6.0,
        -6.0f32..6.0,
        0.3f32..1.2,
        0.0f32..3.0,
    )
        .prop_map(|(x0, y0, x1, y1, radius, speed)| MoverSpec {
            start: Vec2::new(x0, y0),
            end: Vec2::new(x1, y1),
            radius,
            speed,
            phase: 0.0,
        });
    (
        prop::collection::vec(shape, 1..7),
        prop::collection::vec(mover, 0..3),
        (-7.0f32..7.0, -7.0f32..7.0, -3.2f32..3.2),
        (-7.0f32..7.0, -7.0f32..7.0),
    )
        .prop_map(|(statics, movers, (x, y, th), (tx, ty))| Scenario {
            name: "prop".into(),
            bounds: Bounds::centred(16.0, 16.0),
            start: Pose::new(x, y, th),
            targets: vec![Vec2::new(tx, ty)],
            static_obstacles: statics,
            moving_obstacles: movers,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Over random scenes, step lengths and action sequences (a drift with noise, so the
    /// robot also drives into things on purpose): no segment between consecutive poses
    /// touches a fixed obstacle, every step in contact is counted, and an episode with any
    /// is no success.
    #[test]
    fn no_trajectory_passes_through_a_fixed_obstacle(
        s in scene(),
        dt in prop_oneof![Just(0.1f32), Just(0.3), Just(0.6)],
        drift in prop::array::uniform3(-1.0f32..1.0),
        noise in prop::collection::vec(prop::array::uniform3(-0.5f32..0.5), 80),
        seed in 0u64..1000,
    ) {
        let mut c = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s.clone()));
        c.episode.mode = EpisodeMode::Evaluation;
        c.episode.dt = dt;
        c.episode.max_steps = 80;
        let Ok(mut env) = OmniWheel::new(c) else {
            return Err(TestCaseError::reject("validation refuses the scene"));
        };
        let world = World::new(&s).unwrap();
        let fp = env.config().robot.footprint;
        let (_, info0) = env.reset(Some(seed)).unwrap();
        prop_assert!(!info0.in_contact);
        let mut prev = env.pose();
        let mut counted = 0u32;
        let mut last = info0;
        for n in &noise {
            let a = [drift[0] + n[0], drift[1] + n[1], drift[2] + n[2]];
            let st = env.step(&a).unwrap();
            let now = env.pose();
            let c = segment_clearance(&world, &fp, &prev, &now);
            prop_assert!(c > 0.0, "segment {:?} -> {:?} touches a fixed obstacle ({c})", prev, now);
            counted += st.info.in_contact as u32;
            prop_assert_eq!(st.info.contact_steps, counted);
            if st.info.in_contact {
                prop_assert!(!st.info.success());
            }
            prev = now;
            last = st.info;
            if st.terminated || st.truncated {
                break;
            }
        }
        if counted > 0 {
            prop_assert!(!last.success());
        }
    }
}
