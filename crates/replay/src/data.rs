//! The document a page embeds: the scene once, then each track column by column (one
//! array per quantity, entry `k - 1` for step `k`; step 0 is the start), numbers
//! rounded to what can be seen (millimetres, centimetres of LiDAR range) so that a
//! 1,000-step episode stays well under a megabyte.

use crate::{ReplayError, Scene, Track};
use omninav_env::RewardTerms;
use omninav_env::harness::{EpisodeRecord, FailureKind};
use omninav_env::world::{Lidar, Part};
use serde_json::{Value, json};

/// The version of the embedded document's layout, bumped when a field changes meaning.
pub const SCHEMA: u32 = 1;

/// The largest map drawn, in CSS pixels; the scale keeps the map's aspect.
const MAX_WIDTH: f64 = 760.0;
const MAX_HEIGHT: f64 = 560.0;
const MARGIN: f64 = 12.0;

/// Track colours, distinct also for the common forms of colour blindness (Okabe–Ito).
pub const COLOURS: [&str; 7] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000",
];

/// How the map is placed on the page: world metres to CSS pixels.
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub scale: f64,
    pub width: f64,
    pub height: f64,
    pub min: (f64, f64),
    pub max: (f64, f64),
}

impl View {
    pub fn of(scene: &Scene) -> Self {
        let b = &scene.scenario.bounds;
        let (w, h) = ((b.max.x - b.min.x) as f64, (b.max.y - b.min.y) as f64);
        let scale = ((MAX_WIDTH - 2.0 * MARGIN) / w).min((MAX_HEIGHT - 2.0 * MARGIN) / h);
        // Rounded so that the page's numbers and the transform written from them agree.
        let scale = (scale * 1e4).floor() / 1e4;
        Self {
            scale,
            width: (w * scale + 2.0 * MARGIN).round(),
            height: (h * scale + 2.0 * MARGIN).round(),
            min: (b.min.x as f64, b.min.y as f64),
            max: (b.max.x as f64, b.max.y as f64),
        }
    }

    /// The SVG transform from world metres (y up) to pixels (y down).
    pub fn world_transform(&self) -> String {
        format!(
            "matrix({s} 0 0 {n} {tx} {ty})",
            s = fixed(self.scale, 4),
            n = fixed(-self.scale, 4),
            tx = fixed(MARGIN - self.min.0 * self.scale, 3),
            ty = fixed(MARGIN + self.max.1 * self.scale, 3),
        )
    }

    /// Where world point `(x, y)` lands, in pixels.
    pub fn pixel(&self, x: f64, y: f64) -> (f64, f64) {
        (
            MARGIN + (x - self.min.0) * self.scale,
            MARGIN + (self.max.1 - y) * self.scale,
        )
    }
}

/// `v` rounded to `places` decimals, as a JSON number; -0 is written 0.
fn q(v: f32, places: i32) -> Value {
    let k = 10f64.powi(places);
    let x = (v as f64 * k).round() / k;
    if x.is_finite() {
        json!(if x == 0.0 { 0.0 } else { x })
    } else {
        Value::Null
    }
}

/// `v` with `places` decimals, for markup.
pub fn fixed(v: f64, places: usize) -> String {
    let s = format!("{v:.places$}");
    if s.trim_start_matches('-')
        .trim_matches(['0', '.'])
        .is_empty()
    {
        format!("{:.places$}", 0.0)
    } else {
        s
    }
}

/// How an episode ended, in words: "success", or its failure kinds.
pub fn outcome(record: &EpisodeRecord) -> String {
    if record.success {
        return "success".into();
    }
    let kinds: Vec<&str> = record
        .failure_kinds()
        .into_iter()
        .map(FailureKind::label)
        .collect();
    if kinds.is_empty() {
        "failed".into()
    } else {
        format!("failed: {}", kinds.join(", "))
    }
}

/// The record without its timing fields, which differ between two runs of the same
/// episode.
fn record_json(r: &EpisodeRecord) -> Value {
    json!({
        "seed": r.seed,
        "success": r.success,
        "outcome": outcome(r),
        "failure_kinds": r.failure_kinds().iter().map(|k| k.slug()).collect::<Vec<_>>(),
        "collisions": r.collisions,
        "contact_steps": r.contact_steps,
        "mover_contact_steps": r.mover_contact_steps,
        "targets_reached": r.targets_reached,
        "targets": r.targets,
        "steps": r.steps,
        "timed_out": r.timed_out,
        "reward": q(r.reward, 3),
        "path_length": q(r.path_length, 3),
        "mean_linear_speed": q(r.mean_linear_speed, 3),
        "error": r.error,
    })
}

/// The body-frame angular span of each LiDAR sector, from its first beam's lower edge
/// to its last beam's upper edge.
fn sector_spans(scene: &Scene) -> Result<Vec<Value>, ReplayError> {
    let lidar = Lidar::new(scene.config.lidar).map_err(|e| ReplayError::Lidar(e.to_string()))?;
    let half = lidar.beam_spacing() / 2.0;
    let n = scene.config.lidar.beams;
    Ok((0..scene.config.lidar.sectors)
        .map(|s| {
            let beams: Vec<usize> = (0..n).filter(|&i| lidar.sector_of_beam(i) == s).collect();
            let (first, last) = (beams[0], *beams.last().expect("a sector has beams"));
            json!([
                q(lidar.beam_angle(first) - half, 4),
                q(lidar.beam_angle(last) + half, 4)
            ])
        })
        .collect())
}

fn track_json(t: &Track, colour: &str) -> Value {
    let col = |f: &dyn Fn(&omninav_env::harness::TrajectoryStep) -> Value| -> Value {
        Value::Array(t.steps.iter().map(f).collect())
    };
    let terms: Vec<Value> = (0..RewardTerms::NAMES.len())
        .map(|k| col(&|s| q(s.terms.values()[k], 4)))
        .collect();
    json!({
        "name": t.name,
        "colour": colour,
        "record": record_json(t.record),
        "x": col(&|s| q(s.pose.x, 3)),
        "y": col(&|s| q(s.pose.y, 3)),
        "theta": col(&|s| q(s.pose.theta, 4)),
        "vx": col(&|s| q(s.velocity.vx, 3)),
        "vy": col(&|s| q(s.velocity.vy, 3)),
        "omega": col(&|s| q(s.velocity.omega, 3)),
        "cmd_vx": col(&|s| q(s.command.vx, 3)),
        "cmd_vy": col(&|s| q(s.command.vy, 3)),
        "cmd_omega": col(&|s| q(s.command.omega, 3)),
        "reward": col(&|s| q(s.reward, 4)),
        "terms": terms,
        "clearance": col(&|s| q(s.clearance, 3)),
        "target": col(&|s| json!(s.target_index)),
        // 0 free, 1 touching a wall or static obstacle, 2 touching a mover.
        "contact": col(&|s| json!(u8::from(s.in_contact) + u8::from(s.mover_contact))),
        "sectors": col(&|s| Value::Array(s.sectors.iter().map(|d| q(*d, 2)).collect())),
    })
}

/// The movers' positions at every step of the longest track (step 0 from the
/// scenario), after checking that every track saw the same movers.
fn movers(scene: &Scene, tracks: &[Track]) -> Result<Vec<Value>, ReplayError> {
    let longest = tracks
        .iter()
        .max_by_key(|t| t.steps.len())
        .expect("at least one track");
    for t in tracks {
        for (k, (a, b)) in t.steps.iter().zip(longest.steps).enumerate() {
            if a.movers != b.movers {
                return Err(ReplayError::DifferentMovers {
                    name: t.name.to_string(),
                    step: k + 1,
                });
            }
        }
    }
    let start = scene
        .scenario
        .moving_obstacles
        .iter()
        .map(|m| m.state_at(0.0).0);
    let flat = |ps: &mut dyn Iterator<Item = glam::Vec2>| -> Value {
        Value::Array(ps.flat_map(|p| [q(p.x, 3), q(p.y, 3)]).collect())
    };
    let mut frames = vec![flat(&mut start.into_iter())];
    frames.extend(
        longest
            .steps
            .iter()
            .map(|s| flat(&mut s.movers.iter().copied())),
    );
    Ok(frames)
}

/// The whole embedded document.
pub fn build(scene: &Scene, tracks: &[Track]) -> Result<Value, ReplayError> {
    if tracks.is_empty() {
        return Err(ReplayError::NoTracks);
    }
    for t in tracks {
        if t.record.seed != scene.seed {
            return Err(ReplayError::WrongSeed {
                name: t.name.to_string(),
                expected: scene.seed,
                got: t.record.seed,
            });
        }
        if t.steps.len() != t.record.steps as usize {
            return Err(ReplayError::StepCount {
                name: t.name.to_string(),
                expected: t.record.steps,
                got: t.steps.len(),
            });
        }
    }
    let sc = scene.scenario;
    let view = View::of(scene);
    let p = |v: glam::Vec2| json!([q(v.x, 3), q(v.y, 3)]);
    let statics: Vec<Value> = sc
        .static_obstacles
        .iter()
        .flat_map(|s| s.parts().unwrap_or_default())
        .map(|part| match part {
            Part::Disc { center, radius } => {
                json!({"disc": [q(center.x, 3), q(center.y, 3), q(radius, 3)]})
            }
            Part::Convex(c) => {
                json!({"polygon": c.vertices().iter().map(|v| p(*v)).collect::<Vec<_>>()})
            }
        })
        .collect();
    let c = scene.config;
    Ok(json!({
        "schema": SCHEMA,
        "title": scene.title,
        "subtitle": scene.subtitle,
        "seed": scene.seed,
        "dt": q(c.episode.dt, 4),
        "bounds": [q(sc.bounds.min.x, 3), q(sc.bounds.min.y, 3), q(sc.bounds.max.x, 3), q(sc.bounds.max.y, 3)],
        "view": {"scale": view.scale, "width": view.width, "height": view.height, "transform": view.world_transform()},
        "footprint": [q(c.robot.footprint.length, 3), q(c.robot.footprint.width, 3)],
        "target_radius": q(c.episode.target_radius, 3),
        "lidar_range": q(c.lidar.range, 3),
        "start": [q(sc.start.x, 3), q(sc.start.y, 3), q(sc.start.theta, 4)],
        "targets": sc.targets.iter().map(|t| p(*t)).collect::<Vec<_>>(),
        "statics": statics,
        "mover_radii": sc.moving_obstacles.iter().map(|m| q(m.radius, 3)).collect::<Vec<_>>(),
        "mover_lanes": sc.moving_obstacles.iter().map(|m| json!([q(m.start.x, 3), q(m.start.y, 3), q(m.end.x, 3), q(m.end.y, 3)])).collect::<Vec<_>>(),
        "movers": movers(scene, tracks)?,
        "sector_spans": sector_spans(scene)?,
        "term_names": RewardTerms::NAMES,
        "tracks": tracks.iter().enumerate().map(|(i, t)| track_json(t, COLOURS[i % COLOURS.len()])).collect::<Vec<_>>(),
    }))
}
