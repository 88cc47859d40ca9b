//! What an exported policy promises its caller: the observation it reads (layout,
//! scaling, frames), the action it gives (units, limits), the control period, its
//! recurrent state and when to reset it. Written into the model as JSON
//! (`metadata_props["omninav.contract"]`), so a runtime that knows nothing of omninav
//! can drive the policy correctly from the file alone.

use omninav_agent::ActionPrior;
use omninav_env::{GoalFeatures, ObservationLayout, OmniWheelConfig, TrackedMovers};
use serde::{Deserialize, Serialize};

/// The metadata key holding the [`Contract`] as JSON.
pub const CONTRACT_KEY: &str = "omninav.contract";

/// The ONNX operator set the graph uses: opset 17 has every operator the graphs need
/// (GRU and LSTM with `linear_before_reset`, Squeeze/Unsqueeze with axes as inputs,
/// Clip with bounds as inputs) and is read by onnxruntime, tract, TensorRT and OpenVINO.
pub const OPSET: i64 = 17;
/// The ONNX IR version of opset 17.
pub const IR_VERSION: i64 = 8;

/// The graph's input and output names (Isaac Lab's convention: `(obs, h_in) → (actions,
/// h_out)`).
pub mod names {
    pub const OBS: &str = "obs";
    pub const H_IN: &str = "h_in";
    pub const C_IN: &str = "c_in";
    pub const ACTIONS: &str = "actions";
    pub const TWIST: &str = "twist";
    pub const LOG_STD: &str = "log_std";
    pub const VALUE: &str = "value";
    pub const H_OUT: &str = "h_out";
    pub const C_OUT: &str = "c_out";
}

/// One stretch of the observation vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsField {
    pub name: String,
    pub start: usize,
    pub len: usize,
    /// What the values are and how they are scaled.
    pub meaning: String,
}

/// The LiDAR behind the sector values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lidar {
    pub beams: usize,
    pub sectors: usize,
    pub range_m: f32,
    /// Body-frame angle where sector 0 starts (rad, counter-clockwise from the robot's
    /// x axis): −π, straight behind.
    pub first_sector_start_rad: f32,
    pub sector_width_rad: f32,
}

/// The action's meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Action {
    /// `actions`: the Gaussian's mean (plus the [`Contract::prior`] when there is one), in
    /// the environment's normalised units; the environment clips each to [−1, 1].
    pub names: Vec<String>,
    /// `twist = clip(actions, −1, 1) · [linear, linear, angular]`: m/s, m/s, rad/s in the
    /// body frame (x forward, y left, ω counter-clockwise).
    pub linear_limit_mps: f32,
    pub angular_limit_radps: f32,
}

/// One recurrent state tensor: fed back from `output` to `input` every step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub input: String,
    pub output: String,
    /// Values per batch row.
    pub size: usize,
}

/// Everything a caller needs to drive the exported policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contract {
    /// Bumped when the graph's interface changes.
    pub format: u32,
    /// `"mlp"`, `"gru"` or `"lstm"`.
    pub kind: String,
    /// The policy's label (e.g. "PPO-GRU-512").
    pub label: String,
    /// Environment steps it was trained for.
    pub steps: u64,
    pub obs_dim: usize,
    pub observation: Vec<ObsField>,
    /// What the goal features point at: the current target, or (issue 31's navigator) a
    /// waypoint `lookahead` metres ahead on the global path to it, which the caller
    /// computes (crates/env/src/guidance.rs gives the rule). Absent from contracts written
    /// before it existed, and from every policy whose goal is the target: read as the target.
    #[serde(default, skip_serializing_if = "GoalFeatures::is_target")]
    pub goal: GoalFeatures,
    /// The scan-tracked movers the observation ends with (issue 31), which the caller
    /// tracks from the scan (crates/env/src/tracker.rs gives the tracker). Absent when the
    /// policy sees none, as every policy before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub movers: Option<TrackedMovers>,
    /// The fixed controller the graph adds to the network's mean in `actions` (issue 31;
    /// `[speed·cos(π·b), speed·sin(π·b), turn·b]` for the goal bearing `b`). Absent when
    /// the policy has none, as every policy before it: `actions` is then the network's own.
    #[serde(default, skip_serializing_if = "ActionPrior::is_none")]
    pub prior: ActionPrior,
    pub lidar: Lidar,
    /// The arena diagonal the goal distance is divided by (m), for the policy's own
    /// environment's first scenario; a generated arena of other bounds has its own.
    pub arena_diagonal_m: f32,
    /// Whether the graph standardises the observation itself (`clip((x − μ)/σ, ±c)`,
    /// the training run's frozen statistics): feed the raw observation either way.
    pub normaliser_in_graph: bool,
    pub action: Action,
    /// The control period: one call per environment step of `dt_s` seconds.
    pub dt_s: f32,
    /// The recurrent state, empty for an MLP.
    pub state: Vec<State>,
    /// When the state is zeroed.
    pub reset: String,
    /// FNV-1a of the checkpoint's `model.bpk`, as omninav's caches name the policy.
    pub model_hash: String,
    /// FNV-1a of the run's config (`state.json`'s `config`) and environment (`env.ron`).
    pub config_hash: String,
    pub opset: i64,
    pub producer: String,
}

impl Contract {
    /// The observation's stretches for `env`'s layout.
    pub fn observation_fields(env: &OmniWheelConfig) -> Vec<ObsField> {
        let layout = ObservationLayout::of(env);
        let field = |name: &str, start, len, meaning: &str| ObsField {
            name: name.into(),
            start,
            len,
            meaning: meaning.into(),
        };
        let (distance, bearing) = match env.observation.goal {
            GoalFeatures::Target => (
                "distance to the current target ÷ the arena diagonal".to_string(),
                "bearing of the current target in the body frame ÷ π (atan2(y, x), counter-clockwise)",
            ),
            GoalFeatures::Waypoint(w) => (
                format!(
                    "distance to the waypoint {} m ahead on the global path to the current target (the target within it) ÷ {}",
                    w.lookahead, w.lookahead
                ),
                "bearing of that waypoint in the body frame ÷ π (atan2(y, x), counter-clockwise)",
            ),
        };
        let mut fields = vec![
            field(
                "goal_distance",
                ObservationLayout::GOAL_DISTANCE,
                1,
                &distance,
            ),
            field("goal_bearing", ObservationLayout::GOAL_BEARING, 1, bearing),
            field(
                "lidar_sectors",
                ObservationLayout::SCAN_START,
                layout.sectors,
                "per-sector minimum range ÷ the LiDAR range; sector k covers body angles [−π + k·w, −π + (k+1)·w)",
            ),
        ];
        let v = layout.velocity_start();
        if env.observation.velocity {
            fields.push(field(
                "velocity",
                v,
                3,
                "body velocity (v_x, v_y) ÷ the linear limit and ω ÷ the angular limit",
            ));
        } else {
            fields.push(field(
                "velocity",
                v,
                3,
                "zeros: the policy was trained without its velocity",
            ));
        }
        if let Some(m) = env.observation.movers {
            fields.push(field(
                "movers",
                layout.movers_start(),
                m.count * TrackedMovers::SLOT,
                &format!(
                    "the {} nearest confirmed tracks of the scan-based mover tracker within {} m of their edge, nearest first, {} each: [present, x ÷ {}, y ÷ {}, v_x ÷ the linear limit, v_y ÷ the linear limit, edge distance ÷ {}] in the body frame (an empty slot: [0, 0, 0, 0, 0, 1])",
                    m.count,
                    m.reach,
                    TrackedMovers::SLOT,
                    m.reach,
                    m.reach,
                    m.reach
                ),
            ));
        }
        fields
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_goal_fields_say_what_they_point_at() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env");
        let table6 = OmniWheelConfig::load(&configs.join("table6.ron")).unwrap();
        let nav = OmniWheelConfig::load(&configs.join("train-navigator.ron")).unwrap();
        let f = Contract::observation_fields(&table6);
        assert!(f[0].meaning.contains("current target ÷ the arena diagonal"));
        let g = Contract::observation_fields(&nav);
        assert!(
            g[0].meaning.contains("waypoint 3 m ahead"),
            "{}",
            g[0].meaning
        );
        assert!(g[1].meaning.contains("waypoint"));
        // The layout is the same: only the goal features' meaning changes.
        assert_eq!(
            f.iter().map(|x| (x.start, x.len)).collect::<Vec<_>>(),
            g.iter().map(|x| (x.start, x.len)).collect::<Vec<_>>()
        );
    }

    #[test]
    fn tracked_movers_are_a_field_after_the_velocity_and_the_fields_tile_the_observation() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env");
        let env = OmniWheelConfig::load(&configs.join("train-navigator-movers.ron")).unwrap();
        let f = Contract::observation_fields(&env);
        let m = f.last().unwrap();
        assert_eq!(m.name, "movers");
        assert_eq!((m.start, m.len), (2 + 36 + 3, 3 * TrackedMovers::SLOT));
        assert!(
            m.meaning.contains("3 nearest confirmed tracks"),
            "{}",
            m.meaning
        );
        let mut next = 0;
        for x in &f {
            assert_eq!(x.start, next, "{}", x.name);
            next += x.len;
        }
        assert_eq!(next, ObservationLayout::of(&env).dim());
    }
}
