//! One planning step of each planner in the 50 × 50 m scene (5 movers, 6 static
//! obstacles including traps), and one full A* plan on its 1 m grid.

use criterion::{Criterion, criterion_group, criterion_main};
use omninav_baselines::{
    AStar, AStarConfig, Apf, ApfConfig, DistanceMap, Dwa, DwaConfig, Follower, GlobalConfig,
    GlobalPlanner, Grid, MoverTracker, Mppi, MppiConfig, Orca, OrcaConfig, ReplanConfig,
    TrackerConfig, plan,
};
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_env::{Env, OmniWheel, OmniWheelConfig, ScenarioSource};
use omninav_world::{MoverGen, ScenarioGenerator, Span, StaticGen, TargetGen};
use std::hint::black_box;

fn env() -> OmniWheel {
    let g = ScenarioGenerator {
        targets: TargetGen {
            count: 3,
            ..Default::default()
        },
        movers: MoverGen {
            count: 5,
            radius: Span(0.5, 1.0),
            speed: Span(1.4, 1.4),
            ..Default::default()
        },
        statics: StaticGen {
            count: 6,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut e =
        OmniWheel::new(OmniWheelConfig::with_scenario(ScenarioSource::Generated(g))).unwrap();
    e.reset(Some(1008)).unwrap();
    e
}

fn bench(c: &mut Criterion) {
    let env = env();
    let cfg = env.config().clone();
    let s = env.scenario().clone();
    let brief = EpisodeBrief::new(&s, &cfg, 1008);
    let pose = env.pose();
    let points = env
        .scan()
        .hit_points(env.lidar(), pose.position(), pose.theta);
    let obs = vec![0.0; 41];
    let percept = Percept {
        pose,
        velocity: omninav_kinematics::BodyTwist::new(1.0, 0.5, 0.2),
        scan: env.scan(),
        scan_points: &points,
        target_index: 0,
        target: s.targets[0],
        observation: &obs,
    };
    let mut planners: Vec<(&str, Box<dyn Controller>)> = vec![
        ("apf_step", Box::new(Apf::new(ApfConfig::default()))),
        (
            "astar_pursuit_step",
            Box::new(AStar::new(AStarConfig::default())),
        ),
        (
            "dwa_step_343_rollouts",
            Box::new(Dwa::new(DwaConfig::default())),
        ),
        (
            "mppi_step_2000x56",
            Box::new(Mppi::new(MppiConfig::default())),
        ),
        ("orca_step", Box::new(Orca::new(OrcaConfig::default()))),
    ];
    for (name, p) in planners.iter_mut() {
        p.reset(&brief).unwrap();
        c.bench_function(name, |b| b.iter(|| p.act(black_box(&percept))));
    }
    let grid = Grid::from_map(&s.bounds, &s.static_obstacles, 1.0, 1.5).unwrap();
    let a = grid.cell_of(s.start.position()).unwrap();
    let t = grid.cell_of(s.targets[0]).unwrap();
    c.bench_function("astar_plan_50x50_grid", |b| {
        b.iter(|| plan(black_box(&grid), a, t))
    });
    c.bench_function("astar_rasterise_50x50_grid", |b| {
        b.iter(|| Grid::from_map(black_box(&s.bounds), &s.static_obstacles, 1.0, 1.5))
    });
    c.bench_function("distance_map_50x50_at_0.1m", |b| {
        b.iter(|| DistanceMap::new(black_box(&s.bounds), &s.static_obstacles, 0.1))
    });
    let global = GlobalPlanner::new(
        GlobalConfig::default(),
        &s.bounds,
        &s.static_obstacles,
        &cfg.robot.footprint,
    )
    .unwrap();
    c.bench_function("global_plan_50x50_at_0.1m", |b| {
        b.iter(|| global.plan(black_box(s.start.position()), s.targets[0], 0.9))
    });
    // What MPPI and ORCA do every second: the leg to the current target planned again
    // with the movers as discs, and the route's distance field (a period of one step
    // replans on every call).
    let discs: Vec<(glam::Vec2, f32)> = env
        .world()
        .movers()
        .iter()
        .map(|m| (m.position, m.radius))
        .collect();
    let mut follower = Follower::new(
        global.clone(),
        &brief,
        ReplanConfig {
            period: 0.1,
            // Every plan replaces the route: the whole replan, every step.
            hysteresis: 0.0,
            ..ReplanConfig::default()
        },
    )
    .unwrap();
    c.bench_function("route_replan_around_5_movers", |b| {
        b.iter(|| {
            follower.update(pose.position(), 0, black_box(&discs), 0.1);
            follower.progress()
        })
    });
    let mut tracker = MoverTracker::new(TrackerConfig::default());
    c.bench_function("tracker_update_360_points", |b| {
        b.iter(|| {
            tracker
                .update(black_box(&points), pose.position(), &global.map, 0.1)
                .len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
