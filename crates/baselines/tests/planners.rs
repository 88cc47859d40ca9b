//! The baselines under the harness, and the harness itself.

use glam::Vec2;
use omninav_baselines::{
    AStar, AStarConfig, Apf, ApfConfig, Dwa, DwaConfig, GlobalConfig, Grid, MoverModel, Mppi,
    MppiConfig, Orca, OrcaConfig, PlanError, ReplanConfig, plan,
};
use omninav_env::GoToGoal;
use omninav_env::harness::{Controller, EpisodeBrief, Percept, evaluate};
use omninav_env::{EpisodeMode, OmniWheelConfig, ScenarioSource};
use omninav_kinematics::{BodyTwist, Pose};
use omninav_world::{Bounds, MoverSpec, Scenario, ShapeSpec};
use proptest::prelude::*;
use std::path::Path;

fn fixed(s: Scenario) -> OmniWheelConfig {
    let mut cfg = OmniWheelConfig::with_scenario(ScenarioSource::Fixed(s));
    cfg.episode.mode = EpisodeMode::Evaluation;
    cfg
}

fn open_map(targets: &[(f32, f32)]) -> Scenario {
    Scenario {
        name: "open".into(),
        bounds: Bounds::centred(50.0, 50.0),
        start: Pose::new(0.0, 0.0, 0.5),
        targets: targets.iter().map(|(x, y)| Vec2::new(*x, *y)).collect(),
        static_obstacles: vec![],
        moving_obstacles: vec![],
    }
}

fn planners() -> Vec<Box<dyn Controller>> {
    vec![
        Box::new(Apf::new(ApfConfig::default())),
        Box::new(AStar::new(AStarConfig::default())),
        Box::new(Dwa::new(DwaConfig::default())),
    ]
}

#[test]
fn every_planner_reaches_the_targets_on_an_empty_map() {
    let cfg = fixed(open_map(&[(12.0, 8.0), (-10.0, 15.0)]));
    for mut p in planners() {
        let e = evaluate(p.as_mut(), &cfg, &[1], false).unwrap();
        let r = &e.records[0];
        assert!(r.success, "{}: {r:?}", p.name());
        assert_eq!(r.collisions, 0);
    }
}

fn u_trap() -> OmniWheelConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env/u-trap.ron");
    let mut cfg = OmniWheelConfig::load(&path).unwrap();
    cfg.episode.max_steps = 400;
    cfg
}

#[test]
fn apf_is_caught_in_the_u_trap_and_a_star_goes_round() {
    let cfg = u_trap();
    let mut apf = Apf::new(ApfConfig::default());
    let e = evaluate(&mut apf, &cfg, &[0], true).unwrap();
    let r = &e.records[0];
    assert!(!r.success && r.targets_reached == 0, "{r:?}");
    let end = e.trajectories[0].last().unwrap().pose;
    // Stuck inside the U (arms from x = 4 to 9, y from 7 to 13).
    assert!(
        end.x > 4.0 && end.x < 9.0 && (end.y - 10.0).abs() < 3.0,
        "{end:?}"
    );
    let mut astar = AStar::new(AStarConfig::default());
    let e = evaluate(&mut astar, &cfg, &[0], false).unwrap();
    assert!(e.records[0].success, "{:?}", e.records[0]);
}

#[test]
fn dwa_avoids_a_disc_in_its_way_and_a_slow_crossing_mover() {
    let mut s = open_map(&[(16.0, 0.0)]);
    s.start = Pose::new(0.0, 0.0, 0.0);
    s.static_obstacles.push(ShapeSpec::Disc {
        center: Vec2::new(7.0, 0.2),
        radius: 1.5,
    });
    let mut dwa = Dwa::new(DwaConfig::default());
    let r = &evaluate(&mut dwa, &fixed(s.clone()), &[0], false)
        .unwrap()
        .records[0];
    assert!(r.success, "static disc: {r:?}");
    // Go-to-goal, for contrast, hits it.
    let g = &evaluate(&mut GoToGoal::default(), &fixed(s), &[0], false)
        .unwrap()
        .records[0];
    assert!(g.collisions > 0);

    let mut s = open_map(&[(16.0, 0.0)]);
    s.start = Pose::new(0.0, 0.0, 0.0);
    s.moving_obstacles.push(MoverSpec {
        start: Vec2::new(8.0, -6.0),
        end: Vec2::new(8.0, 6.0),
        radius: 1.0,
        speed: 0.5,
        phase: 4.5,
    });
    let r = &evaluate(&mut dwa, &fixed(s), &[0], false).unwrap().records[0];
    assert!(r.success, "slow mover: {r:?}");
}

/// Always drives straight ahead at full speed.
struct Rammer;

impl Controller for Rammer {
    fn name(&self) -> String {
        "rammer".into()
    }
    fn reset(&mut self, _: &EpisodeBrief) -> Result<(), String> {
        Ok(())
    }
    fn act(&mut self, _: &Percept) -> BodyTwist {
        BodyTwist::new(3.26, 0.0, 0.0)
    }
}

#[test]
fn a_controller_that_drives_into_the_wall_fails_with_a_collision() {
    let mut s = open_map(&[(-10.0, 0.0)]);
    s.start = Pose::new(0.0, 0.0, 0.0);
    let mut cfg = fixed(s);
    cfg.episode.max_steps = 200;
    let e = evaluate(&mut Rammer, &cfg, &[0], false).unwrap();
    let r = &e.records[0];
    assert!(!r.success && r.collisions >= 1, "{r:?}");
    assert_eq!(e.summary.success_rate.mean, 0.0);
}

#[test]
fn the_same_seeds_give_the_same_records() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env/table6.ron");
    let mut cfg = OmniWheelConfig::load(&path).unwrap();
    cfg.episode.max_steps = 300;
    let strip = |mut e: omninav_env::harness::Evaluation| {
        for r in &mut e.records {
            r.mean_plan_us = 0.0;
            r.max_plan_us = 0.0;
        }
        e.records
    };
    let mut a = Dwa::new(DwaConfig::default());
    let mut b = Dwa::new(DwaConfig::default());
    let ra = strip(evaluate(&mut a, &cfg, &[3, 4, 5], false).unwrap());
    let rb = strip(evaluate(&mut b, &cfg, &[3, 4, 5], false).unwrap());
    assert_eq!(ra, rb);
}

/// Dijkstra written independently of `plan`: same moves, same costs, no heuristic.
fn dijkstra(g: &Grid, s: (usize, usize), t: (usize, usize)) -> Option<f64> {
    let n = g.width * g.height;
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    dist[s.1 * g.width + s.0] = 0.0;
    loop {
        let mut best = None;
        for k in 0..n {
            if !done[k] && dist[k].is_finite() && best.is_none_or(|b: usize| dist[k] < dist[b]) {
                best = Some(k);
            }
        }
        let k = best?;
        done[k] = true;
        let (i, j) = (k % g.width, k / g.width);
        if (i, j) == t {
            return Some(dist[k]);
        }
        for di in -1i64..=1 {
            for dj in -1i64..=1 {
                if di == 0 && dj == 0 {
                    continue;
                }
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                if ni < 0 || nj < 0 || ni >= g.width as i64 || nj >= g.height as i64 {
                    continue;
                }
                let (ni, nj) = (ni as usize, nj as usize);
                if g.is_blocked(ni, nj)
                    || (di != 0 && dj != 0 && (g.is_blocked(ni, j) || g.is_blocked(i, nj)))
                {
                    continue;
                }
                let c = if di != 0 && dj != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                let m = nj * g.width + ni;
                dist[m] = dist[m].min(dist[k] + c);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn a_star_cost_equals_dijkstra_and_avoids_blocked_cells(
        w in 3usize..14, h in 3usize..14, density in 0.0f64..0.45, seed in any::<u64>(),
    ) {
        let mut g = Grid::new(w, h, Vec2::ZERO, 1.0);
        let mut x = seed | 1;
        for b in g.blocked.iter_mut() {
            x ^= x << 13; x ^= x >> 7; x ^= x << 17;
            *b = (x % 1000) as f64 / 1000.0 < density;
        }
        let s = (0, 0);
        let t = (w - 1, h - 1);
        g.blocked[0] = false;
        g.blocked[(h - 1) * w + (w - 1)] = false;
        match (plan(&g, s, t), dijkstra(&g, s, t)) {
            (Ok((path, cost)), Some(d)) => {
                prop_assert!((cost - d).abs() < 1e-9, "A* {cost} vs Dijkstra {d}");
                prop_assert!(path.iter().all(|c| !g.is_blocked(c.0, c.1)));
                prop_assert_eq!(path[0], s);
                prop_assert_eq!(*path.last().unwrap(), t);
            }
            (Err(PlanError::NoPath { .. }), None) => {}
            (a, b) => prop_assert!(false, "A* {a:?} vs Dijkstra {b:?}"),
        }
    }
}

#[test]
fn an_unreachable_target_is_a_clear_error() {
    // A wall across the map, inflated: the far side cannot be reached.
    let mut s = open_map(&[(15.0, 0.0)]);
    s.static_obstacles.push(ShapeSpec::Box {
        center: Vec2::new(8.0, 0.0),
        half_extents: Vec2::new(0.5, 25.0),
        angle: 0.0,
    });
    let mut a = AStar::new(AStarConfig::default());
    let e = evaluate(&mut a, &fixed(s), &[0], false).unwrap();
    let r = &e.records[0];
    assert!(!r.success);
    assert!(
        r.error.as_deref().unwrap_or("").contains("no path"),
        "{r:?}"
    );
}

#[test]
fn shipped_parameter_files_are_the_defaults() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/baselines");
    let apf: ApfConfig = omninav_env::config::load_ron(&dir.join("apf.ron")).unwrap();
    assert_eq!(apf, ApfConfig::default());
    let astar: AStarConfig = omninav_env::config::load_ron(&dir.join("astar.ron")).unwrap();
    assert_eq!(astar, AStarConfig::default());
    let dwa: DwaConfig = omninav_env::config::load_ron(&dir.join("dwa.ron")).unwrap();
    assert_eq!(dwa, DwaConfig::default());
}

#[test]
fn shipped_mppi_and_fine_a_star_files_are_their_presets() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/baselines");
    let load = |f: &str| -> MppiConfig { omninav_env::config::load_ron(&dir.join(f)).unwrap() };
    assert_eq!(load("mppi.ron"), MppiConfig::default());
    assert_eq!(load("mppi-nav2.ron"), MppiConfig::nav2());
    let orca: OrcaConfig = omninav_env::config::load_ron(&dir.join("orca.ron")).unwrap();
    assert_eq!(orca, OrcaConfig::default());
    let fine: AStarConfig = omninav_env::config::load_ron(&dir.join("astar-fine.ron")).unwrap();
    assert_eq!(fine.fine, Some(GlobalConfig::default()));
}

/// A wall across the route at x = 0 with a doorway of `gap` metres at y = 0.
fn doorway(gap: f32) -> Scenario {
    let mut s = open_map(&[(10.0, 0.0)]);
    s.bounds = Bounds::centred(30.0, 20.0);
    s.start = Pose::new(-10.0, 4.0, 0.0);
    let half = (10.0 - gap / 2.0) / 2.0;
    for sign in [1.0, -1.0] {
        s.static_obstacles.push(ShapeSpec::Box {
            center: Vec2::new(0.0, sign * (gap / 2.0 + half)),
            half_extents: Vec2::new(0.2, half),
            angle: 0.0,
        });
    }
    s
}

#[test]
fn a_doorway_the_paper_a_star_closes_is_open_to_the_fine_planners() {
    let cfg = fixed(doorway(1.8));
    let paper = &evaluate(&mut AStar::new(AStarConfig::default()), &cfg, &[0], false)
        .unwrap()
        .records[0];
    assert!(
        paper
            .error
            .as_deref()
            .is_some_and(|e| e.contains("no path")),
        "the 1 m / 1.5 m grid closes a 1.8 m door: {paper:?}"
    );
    let fine = AStarConfig {
        fine: Some(GlobalConfig::default()),
        ..AStarConfig::default()
    };
    let mut planners: Vec<Box<dyn Controller>> = vec![
        Box::new(AStar::new(fine)),
        Box::new(Mppi::new(MppiConfig::default())),
        Box::new(Orca::new(OrcaConfig::default())),
    ];
    for p in &mut planners {
        let r = &evaluate(p.as_mut(), &cfg, &[0], false).unwrap().records[0];
        assert!(r.success, "{}: {r:?}", p.name());
    }
}

#[test]
fn mppi_records_repeat_for_the_same_seed() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env/table6.ron");
    let mut cfg = OmniWheelConfig::load(&path).unwrap();
    cfg.episode.max_steps = 60;
    let config = MppiConfig {
        batch: 300,
        ..MppiConfig::default()
    };
    let run = || {
        let mut e = evaluate(&mut Mppi::new(config), &cfg, &[4, 5], false).unwrap();
        for r in &mut e.records {
            r.mean_plan_us = 0.0;
            r.max_plan_us = 0.0;
        }
        e.records
    };
    assert_eq!(run(), run());
}

#[test]
fn predicting_a_crossing_mover_avoids_what_the_static_map_runs_into() {
    let mut s = open_map(&[(16.0, 0.0)]);
    s.start = Pose::new(0.0, 0.0, 0.0);
    // Crosses the route at x = 8, at y = 0 about when the robot gets there.
    s.moving_obstacles.push(MoverSpec {
        start: Vec2::new(8.0, -4.5),
        end: Vec2::new(8.0, 9.0),
        radius: 1.5,
        speed: 1.5,
        phase: 0.0,
    });
    let mut cfg = fixed(s);
    cfg.episode.max_steps = 400;
    let run = |movers: MoverModel| {
        let mut p = Mppi::new(MppiConfig {
            movers,
            ..MppiConfig::default()
        });
        evaluate(&mut p, &cfg, &[0], false).unwrap().records[0].clone()
    };
    let blind = run(MoverModel::Ignore);
    let seeing = run(MoverModel::Predicted);
    assert!(
        blind.mover_contact_steps > 0,
        "the scene is a test: {blind:?}"
    );
    assert!(
        seeing.success && seeing.mover_contact_steps == 0,
        "{seeing:?}"
    );
}

#[test]
fn orca_gives_way_to_a_crossing_mover() {
    let mut s = open_map(&[(16.0, 0.0)]);
    s.start = Pose::new(0.0, 0.0, 0.0);
    s.moving_obstacles.push(MoverSpec {
        start: Vec2::new(6.0, -4.0),
        end: Vec2::new(6.0, 10.0),
        radius: 1.5,
        speed: 2.0,
        phase: 0.0,
    });
    let mut cfg = fixed(s);
    cfg.episode.max_steps = 400;
    let run = |p: &mut dyn Controller| evaluate(p, &cfg, &[0], false).unwrap().records[0].clone();
    let go = run(&mut GoToGoal::new(cfg.robot.limits));
    assert!(go.mover_contact_steps > 0, "the scene is a test: {go:?}");
    let orca = run(&mut Orca::new(OrcaConfig::default()));
    assert!(orca.success && orca.mover_contact_steps == 0, "{orca:?}");
}

/// Two disc movers that never move (speed 0), overlapping across the straight route: a
/// wall 12 m wide that the static map does not hold, so only a route replanned around
/// what the scan shows leads round it.
fn standing_movers() -> OmniWheelConfig {
    let mut s = open_map(&[(16.0, 0.0)]);
    s.start = Pose::new(0.0, 0.0, 0.0);
    for y in [-3.0, 3.0] {
        s.moving_obstacles.push(MoverSpec {
            start: Vec2::new(8.0, y),
            end: Vec2::new(8.0, y + 1.0),
            radius: 3.2,
            speed: 0.0,
            phase: 0.0,
        });
    }
    let mut cfg = fixed(s);
    cfg.episode.max_steps = 300;
    cfg
}

#[test]
fn a_replanned_route_leads_mppi_round_movers_standing_across_it() {
    let cfg = standing_movers();
    let run = |period: f32| {
        let mut p = Mppi::new(MppiConfig {
            replan: ReplanConfig {
                period,
                ..ReplanConfig::default()
            },
            ..MppiConfig::default()
        });
        evaluate(&mut p, &cfg, &[0], false).unwrap().records[0].clone()
    };
    let kept = run(0.0);
    assert!(!kept.success, "the scene is a test: {kept:?}");
    let replanned = run(1.0);
    assert!(
        replanned.success && replanned.collisions == 0,
        "{replanned:?}"
    );
}

/// 30 m across an empty map: white noise against the default correlated noise. Prints
/// the figures docs/BASELINES.md quotes (`-- --nocapture`).
#[test]
fn correlated_noise_gets_mppi_up_to_speed() {
    let mut s = open_map(&[(15.0, 0.0)]);
    s.start = Pose::new(-15.0, 0.0, 0.0);
    let cfg = fixed(s);
    let run = |noise_correlation: f32| {
        let c = MppiConfig {
            noise_correlation,
            ..MppiConfig::default()
        };
        let e = evaluate(&mut Mppi::new(c), &cfg, &[0], true).unwrap();
        let t = &e.trajectories[0];
        let to_3 = t.iter().position(|s| s.velocity.linear().length() >= 2.9);
        let jitter = t
            .windows(2)
            .map(|w| (w[1].command.linear() - w[0].command.linear()).length())
            .sum::<f32>()
            / t.len() as f32;
        println!(
            "noise correlation {noise_correlation}: {} steps, 2.9 m/s after {to_3:?} steps, mean |Δv| {jitter:.3} m/s",
            t.len()
        );
        assert!(e.records[0].success);
        (t.len(), to_3.unwrap_or(usize::MAX))
    };
    let white = run(0.0);
    let ours = run(MppiConfig::default().noise_correlation);
    assert!(ours.0 * 5 < white.0 * 4, "{ours:?} against {white:?}");
    assert!(ours.1 * 3 < white.1, "{ours:?} against {white:?}");
}

#[test]
fn the_fine_planner_finds_the_doors_the_paper_a_star_cannot() {
    // Every episode of the doorway and room families has a route through the doors on
    // the 0.1 m grid inflated from the footprint; the paper's 1 m grid inflated by
    // 1.5 m closes every door (at most 2.5 m wide), so it finds none.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env");
    let footprint = omninav_kinematics::Footprint::default();
    for family in ["doorways", "rooms"] {
        let cfg = OmniWheelConfig::load(&dir.join(format!("{family}.ron"))).unwrap();
        let (mut fine, mut paper) = (0, 0);
        let seeds = 0..10u64;
        for seed in seeds.clone() {
            let s = cfg.scenario.scenario(seed).unwrap();
            let g = omninav_baselines::GlobalPlanner::new(
                GlobalConfig::default(),
                &s.bounds,
                &s.static_obstacles,
                &footprint,
            )
            .unwrap();
            let mut from = s.start.position();
            let ok = s.targets.iter().all(|t| {
                let leg = g.plan(from, *t, 0.9);
                from = *t;
                leg.is_ok()
            });
            fine += ok as usize;
            let r = &evaluate(
                &mut AStar::new(AStarConfig::default()),
                &fixed(s),
                &[0],
                false,
            )
            .unwrap()
            .records[0];
            paper += r.error.is_none() as usize;
        }
        assert_eq!(fine, seeds.clone().count(), "{family}: fine-grid routes");
        assert_eq!(paper, 0, "{family}: the paper's A* found a route");
    }
}
