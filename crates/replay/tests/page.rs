//! The player page against the harness: well formed, byte-deterministic, and holding
//! exactly the trajectory the harness recorded.

use omninav_env::harness::{Controller, EpisodeBrief, Evaluation, Percept, evaluate};
use omninav_env::world::Scenario;
use omninav_env::{Env, GoToGoal, OmniWheel, OmniWheelConfig};
use omninav_kinematics::BodyTwist;
use omninav_replay::{Scene, Track, html, read_data};
use serde_json::Value;
use std::collections::HashSet;
use std::path::Path;

/// A controller that never moves: its episodes run to the step limit.
struct Still;

impl Controller for Still {
    fn name(&self) -> String {
        "still".into()
    }
    fn reset(&mut self, _: &EpisodeBrief) -> Result<(), String> {
        Ok(())
    }
    fn act(&mut self, _: &Percept) -> BodyTwist {
        BodyTwist::default()
    }
}

fn config(name: &str) -> OmniWheelConfig {
    OmniWheelConfig::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs/env")
            .join(name),
    )
    .unwrap()
}

fn scenario(c: &OmniWheelConfig, seed: u64) -> Scenario {
    let mut env = OmniWheel::new(c.clone()).unwrap();
    env.reset(Some(seed)).unwrap();
    env.scenario().clone()
}

fn page(c: &OmniWheelConfig, seed: u64, runs: &[(&str, &Evaluation)]) -> String {
    let sc = scenario(c, seed);
    let scene = Scene {
        title: format!("test episode, seed {seed}"),
        subtitle: "table6.ron <& \"quoted\">".into(),
        config: c,
        scenario: &sc,
        seed,
    };
    let tracks: Vec<Track> = runs
        .iter()
        .map(|(name, e)| Track {
            name,
            record: &e.records[0],
            steps: &e.trajectories[0],
        })
        .collect();
    html(&scene, &tracks).unwrap()
}

fn go_to_goal(c: &OmniWheelConfig, seed: u64) -> Evaluation {
    evaluate(&mut GoToGoal::new(c.robot.limits), c, &[seed], true).unwrap()
}

#[test]
fn the_page_is_well_formed_markup_with_unique_ids() {
    let c = config("table6.ron");
    let e = go_to_goal(&c, 3);
    let s = evaluate(&mut Still, &c, &[3], true).unwrap();
    let text = page(&c, 3, &[("go-to-goal", &e), ("still <&>", &s)]);
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc =
        roxmltree::Document::parse_with_options(&text, options).expect("the page parses as XML");
    let mut ids = HashSet::new();
    for n in doc.descendants().filter(|n| n.is_element()) {
        if let Some(id) = n.attribute("id") {
            assert!(ids.insert(id.to_string()), "id {id} appears twice");
        }
    }
    for id in [
        "map",
        "world",
        "bounds",
        "robot-0",
        "robot-1",
        "trail-1",
        "fan-0",
        "replay-data",
        "scrub",
        "play",
    ] {
        assert!(ids.contains(id), "no element #{id}");
    }
    // Nothing is fetched: no element names a source or a stylesheet elsewhere.
    for n in doc.descendants() {
        assert!(
            n.attribute("src").is_none() && n.attribute("href").is_none(),
            "{n:?} links out"
        );
    }
    for url in text.match_indices("http") {
        let rest = &text[url.0..];
        assert!(
            rest.starts_with("http://www.w3.org/"),
            "the page names a URL: {}",
            &rest[..40.min(rest.len())]
        );
    }
    let data = read_data(&text).expect("the data reads back");
    assert_eq!(data["tracks"][1]["name"], "still <&>");
}

#[test]
fn the_same_episodes_give_the_same_bytes() {
    let c = config("table6.ron");
    // Two runs of the same episode: the controllers' timings differ, the page does not.
    let (a, b) = (go_to_goal(&c, 5), go_to_goal(&c, 5));
    assert_eq!(
        page(&c, 5, &[("go-to-goal", &a)]),
        page(&c, 5, &[("go-to-goal", &b)])
    );
}

fn close(v: &Value, x: f32, tol: f32) -> bool {
    (v.as_f64().expect("a number") as f32 - x).abs() <= tol
}

#[test]
fn the_embedded_trajectory_is_the_harness_record() {
    let c = config("table6.ron");
    for seed in [0, 7] {
        let e = go_to_goal(&c, seed);
        let s = evaluate(&mut Still, &c, &[seed], true).unwrap();
        let data = read_data(&page(&c, seed, &[("a", &e), ("b", &s)])).unwrap();
        for (k, ev) in [&e, &s].into_iter().enumerate() {
            let (rec, steps) = (&ev.records[0], &ev.trajectories[0]);
            let t = &data["tracks"][k];
            assert_eq!(t["record"]["steps"], rec.steps);
            assert_eq!(t["record"]["success"], rec.success);
            assert_eq!(t["record"]["collisions"], rec.collisions);
            assert_eq!(t["record"]["targets_reached"], rec.targets_reached as u64);
            assert_eq!(t["x"].as_array().unwrap().len(), steps.len());
            for (i, st) in steps.iter().enumerate() {
                assert!(
                    close(&t["x"][i], st.pose.x, 5e-4) && close(&t["y"][i], st.pose.y, 5e-4),
                    "pose at step {}",
                    st.step
                );
                assert!(close(&t["theta"][i], st.pose.theta, 5e-5));
                assert!(
                    close(&t["vx"][i], st.velocity.vx, 5e-4)
                        && close(&t["cmd_omega"][i], st.command.omega, 5e-4)
                );
                assert!(close(&t["clearance"][i], st.clearance, 5e-4));
                assert!(close(&t["reward"][i], st.reward, 5e-5));
                assert_eq!(t["target"][i], st.target_index as u64);
                let contact = u64::from(st.in_contact) + u64::from(st.mover_contact);
                assert_eq!(t["contact"][i], contact);
                let sectors = t["sectors"][i].as_array().unwrap();
                assert_eq!(sectors.len(), c.lidar.sectors);
                for (v, d) in sectors.iter().zip(&st.sectors) {
                    assert!(close(v, *d, 5e-3));
                }
            }
        }
        // The movers, from the longest track.
        let long = if e.trajectories[0].len() >= s.trajectories[0].len() {
            &e
        } else {
            &s
        };
        for (i, st) in long.trajectories[0].iter().enumerate() {
            let m = &data["movers"][i + 1];
            for (j, p) in st.movers.iter().enumerate() {
                assert!(close(&m[2 * j], p.x, 5e-4) && close(&m[2 * j + 1], p.y, 5e-4));
            }
        }
    }
}

#[test]
fn a_thousand_step_episode_stays_under_a_megabyte() {
    let mut c = config("table6.ron");
    c.episode.max_steps = 1000;
    let s = evaluate(&mut Still, &c, &[1], true).unwrap();
    assert_eq!(
        s.records[0].steps, 1000,
        "the still robot runs to the step limit"
    );
    let bytes = page(&c, 1, &[("still", &s)]).len();
    eprintln!("a 1,000-step Table 6 episode: {bytes} bytes");
    assert!(bytes < 1_000_000, "{bytes} bytes for 1,000 steps");
}

#[test]
fn tracks_of_another_seed_are_refused() {
    let c = config("table6.ron");
    let e = go_to_goal(&c, 2);
    let sc = scenario(&c, 3);
    let scene = Scene {
        title: String::new(),
        subtitle: String::new(),
        config: &c,
        scenario: &sc,
        seed: 3,
    };
    let t = Track {
        name: "x",
        record: &e.records[0],
        steps: &e.trajectories[0],
    };
    assert!(html(&scene, &[t]).is_err());
    assert!(html(&scene, &[]).is_err());
}
