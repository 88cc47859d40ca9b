//! The mover tracker against the environment's true mover states, which only this test
//! reads: detection rate, position and velocity errors by mover speed on Table 6's
//! episodes, driven by the go-to-goal controller. `--nocapture` prints the table
//! docs/BASELINES.md quotes.

use glam::Vec2;
use omninav_baselines::{DistanceMap, MoverTracker, TrackerConfig};
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_env::{Env, GoToGoal, OmniWheel, OmniWheelConfig};
use std::path::Path;

struct Accuracy {
    seen: usize,
    detected: usize,
    pos_sq: f64,
    vel_sq: f64,
    det_n: usize,
    det_sq: f64,
    vel_errors: Vec<f32>,
}

fn accuracy(speed: f32, seeds: std::ops::Range<u64>) -> Accuracy {
    let base = OmniWheelConfig::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env/table6.ron"),
    )
    .unwrap();
    let config = base.with_mover_speed(speed);
    let mut env = OmniWheel::new(config.clone()).unwrap();
    let mut acc = Accuracy {
        seen: 0,
        detected: 0,
        pos_sq: 0.0,
        vel_sq: 0.0,
        det_n: 0,
        det_sq: 0.0,
        vel_errors: Vec::new(),
    };
    for seed in seeds {
        let (mut obs, mut info) = env.reset(Some(seed)).unwrap();
        let scenario = env.scenario().clone();
        let map = DistanceMap::new(&scenario.bounds, &scenario.static_obstacles, 0.1).unwrap();
        let mut ctl = GoToGoal::new(config.robot.limits);
        ctl.reset(&EpisodeBrief::new(&scenario, &config, seed))
            .unwrap();
        let mut tracker = MoverTracker::new(TrackerConfig::default());
        let limits = config.robot.limits;
        for _ in 0..300 {
            let points = env
                .scan()
                .hit_points(env.lidar(), info.pose.position(), info.pose.theta);
            let dets = tracker.detect(&points, info.pose.position(), &map);
            tracker.update(&points, info.pose.position(), &map, config.episode.dt);
            // Skip the first steps: a new track has no velocity yet.
            if info.step >= 5 {
                let movers = env.world().movers();
                // Each track or detection stands for the true mover nearest to it, so a
                // mover hidden behind another is missed, not matched to the other's fit.
                let nearest = |p: Vec2| {
                    (0..movers.len())
                        .min_by(|&a, &b| {
                            (movers[a].position - p)
                                .length()
                                .total_cmp(&(movers[b].position - p).length())
                        })
                        .expect("movers")
                };
                let mut best_track: Vec<Option<(f32, Vec2, Vec2)>> = vec![None; movers.len()];
                for t in tracker.tracks().iter().filter(|t| t.confirmed()) {
                    let k = nearest(t.position);
                    let e = (t.position - movers[k].position).length();
                    if best_track[k].is_none_or(|b| e < b.0) {
                        best_track[k] = Some((e, t.position, t.velocity));
                    }
                }
                let mut best_det: Vec<Option<f32>> = vec![None; movers.len()];
                for d in &dets {
                    let k = nearest(d.centre);
                    let e = (d.centre - movers[k].position).length();
                    if best_det[k].is_none_or(|b| e < b) {
                        best_det[k] = Some(e);
                    }
                }
                for (k, m) in movers.iter().enumerate() {
                    let range = (m.position - info.pose.position()).length() - m.radius;
                    // Beyond 8 m, or over the robot (GoToGoal does not avoid movers, and
                    // a beam that starts inside a mover reads 0: nothing to fit).
                    if !(0.5..=8.0).contains(&range) {
                        continue;
                    }
                    acc.seen += 1;
                    if let Some(e) = best_det[k].filter(|e| *e < 1.0) {
                        acc.det_n += 1;
                        acc.det_sq += (e * e) as f64;
                    }
                    if let Some((e, _, v)) = best_track[k].filter(|b| b.0 < 1.0) {
                        acc.detected += 1;
                        acc.pos_sq += (e * e) as f64;
                        acc.vel_sq += (v - m.velocity).length_squared() as f64;
                        acc.vel_errors.push((v - m.velocity).length());
                    }
                }
            }
            let percept = Percept {
                pose: info.pose,
                velocity: info.velocity,
                scan: env.scan(),
                scan_points: &points,
                target_index: env.current_target(),
                target: scenario.targets[env.current_target().min(scenario.targets.len() - 1)],
                observation: &obs,
            };
            let cmd = ctl.act(&percept);
            let step = env
                .step(&[
                    cmd.vx / limits.linear,
                    cmd.vy / limits.linear,
                    cmd.omega / limits.angular,
                ])
                .unwrap();
            obs = step.observation;
            info = step.info;
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    acc
}

#[test]
fn the_tracker_finds_the_movers_and_their_velocities() {
    println!(
        "| mover speed (m/s) | mover-steps 0.5-8 m away | tracked | position RMS (m) | velocity RMS (m/s) | velocity error, median / 90th percentile (m/s) | centre fit RMS (m) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for speed in [0.5, 1.0, 2.0, 4.0] {
        let mut a = accuracy(speed, 0..10);
        a.vel_errors.sort_by(f32::total_cmp);
        let q = |f: f32| {
            let n = a.vel_errors.len();
            let i = ((n as f32 * f) as usize).min(n.saturating_sub(1));
            a.vel_errors.get(i).copied().unwrap_or(f32::NAN)
        };
        let (median, p90) = (q(0.5), q(0.9));
        let fit = (a.det_sq / a.det_n.max(1) as f64).sqrt();
        let n = a.detected.max(1) as f64;
        let (rate, pos, vel) = (
            a.detected as f64 / a.seen.max(1) as f64,
            (a.pos_sq / n).sqrt(),
            (a.vel_sq / n).sqrt(),
        );
        println!(
            "| {speed} | {} | {:.1}% | {pos:.3} | {vel:.3} | {median:.3} / {p90:.3} | {fit:.3} |",
            a.seen,
            100.0 * rate
        );
        assert!(a.seen > 500, "the episodes pass movers");
        assert!(rate > 0.8, "{speed} m/s: tracked {rate}");
        assert!(
            pos < 0.15 && fit < 0.1,
            "{speed} m/s: position RMS {pos}, fit {fit}"
        );
        // The velocity's RMS is the lanes' ends: a mover turns back in one step, which
        // no constant-velocity model foresees. Between turns the estimate is close.
        assert!(
            median < 0.05 * speed + 0.1,
            "{speed} m/s: median velocity error {median}"
        );
    }
}
