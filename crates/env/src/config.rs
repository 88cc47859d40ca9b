//! Configuration of the OmniWheel environment and the RON loader every layer above uses.
//!
//! An environment file names the files of its parts (robot, sensor, reward, realism,
//! scenario), each path relative to the file that names it, and holds the episode
//! settings inline. Every struct denies unknown fields; missing fields take the
//! paper's values. Errors name the file, the line and column, and the field.

use crate::observation::ObservationConfig;
use crate::realism::RealismConfig;
use crate::reward::RewardConfig;
pub use crate::validate::ConfigError;
use crate::validate::require_positive;
use crate::vec_env::derive_seed;
use omninav_kinematics::{Footprint, RobotConfig};
use omninav_world::{LidarConfig, Scenario, ScenarioError, ScenarioGenerator, Span};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Parses RON text into `T`. `file` only labels errors.
///
/// The `unwrap_variant_newtypes` extension is on, so an enum variant that wraps a
/// struct is written `Generated(map_size: (50.0, 50.0), ...)`.
pub fn parse_ron<T: DeserializeOwned>(text: &str, file: &Path) -> Result<T, ConfigError> {
    let options = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    let spanned = |e: ron::error::SpannedError, field: Option<String>| ConfigError::Parse {
        file: file.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        field,
        message: e.code.to_string(),
    };
    let mut de =
        ron::Deserializer::from_str_with_options(text, &options).map_err(|e| spanned(e, None))?;
    match serde_path_to_error::deserialize::<_, T>(&mut de) {
        Ok(v) => {
            de.end().map_err(|e| spanned(de.span_error(e), None))?;
            Ok(v)
        }
        Err(e) => {
            let path = e.path().to_string();
            let field = (path != "." && !path.is_empty()).then_some(path);
            let inner = e.into_inner();
            Err(spanned(de.span_error(inner), field))
        }
    }
}

/// Reads and parses one RON file.
pub fn load_ron<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_ron(&text, path)
}

/// Where each episode's layout comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ScenarioSource {
    /// The same layout every episode.
    Fixed(Scenario),
    /// A fresh layout per episode, drawn from the generator with the episode's seed.
    Generated(ScenarioGenerator),
    /// One of several sources per episode, chosen with probability proportional to its
    /// weight from a stream of the episode's seed of its own ([`MIXTURE_STREAM`]); the
    /// chosen source then draws its layout from the episode's seed itself, so an entry
    /// gives the episodes it would give alone.
    Mixture(Vec<MixtureEntry>),
}

/// One source of a [`ScenarioSource::Mixture`] and its weight (any positive scale).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureEntry {
    pub weight: f64,
    pub scenario: ScenarioSource,
}

/// The stream of `derive_seed(episode seed, ·)` a mixture picks its entry from: apart
/// from every other stream, so a mixture changes no other draw.
pub const MIXTURE_STREAM: u64 = 0x313C_0000;

/// Names the mixture entry an error came from.
fn in_entry(i: usize, e: ScenarioError) -> ScenarioError {
    match e {
        ScenarioError::Invalid { field, rule } => ScenarioError::Invalid {
            field: format!("mixture[{i}].scenario.{field}"),
            rule,
        },
        ScenarioError::Placement { what, tries } => ScenarioError::Placement {
            what: format!("{what} (mixture[{i}])"),
            tries,
        },
    }
}

impl ScenarioSource {
    pub fn validate(&self) -> Result<(), ScenarioError> {
        match self {
            ScenarioSource::Fixed(s) => s.validate(),
            ScenarioSource::Generated(g) => g.validate(),
            ScenarioSource::Mixture(entries) => {
                if entries.is_empty() {
                    return Err(ScenarioError::Invalid {
                        field: "mixture".into(),
                        rule: "list at least one entry".into(),
                    });
                }
                for (i, e) in entries.iter().enumerate() {
                    if !(e.weight.is_finite() && e.weight > 0.0) {
                        return Err(ScenarioError::Invalid {
                            field: format!("mixture[{i}].weight"),
                            rule: format!("must be positive and finite, got {}", e.weight),
                        });
                    }
                    e.scenario.validate().map_err(|err| in_entry(i, err))?;
                }
                Ok(())
            }
        }
    }

    /// Checks that the robot (its footprint) fits the layout, or every layout drawn:
    /// see [`Scenario::validate_robot`] and [`ScenarioGenerator::validate_robot`].
    pub fn validate_robot(&self, footprint: &Footprint, reach: f32) -> Result<(), ScenarioError> {
        match self {
            ScenarioSource::Fixed(s) => s.validate_robot(footprint, reach),
            ScenarioSource::Generated(g) => g.validate_robot(footprint, reach),
            ScenarioSource::Mixture(entries) => {
                entries.iter().enumerate().try_for_each(|(i, e)| {
                    e.scenario
                        .validate_robot(footprint, reach)
                        .map_err(|err| in_entry(i, err))
                })
            }
        }
    }

    /// The index of the mixture entry the episode seeded with `seed` uses (0 for a
    /// source that is not a mixture).
    pub fn entry_for(&self, seed: u64) -> usize {
        let ScenarioSource::Mixture(entries) = self else {
            return 0;
        };
        let total: f64 = entries.iter().map(|e| e.weight).sum();
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, MIXTURE_STREAM));
        let mut x = rng.random_range(0.0..total);
        for (i, e) in entries.iter().enumerate() {
            if x < e.weight {
                return i;
            }
            x -= e.weight;
        }
        // Rounding in the running difference can leave x just above the last weight.
        entries.len() - 1
    }

    /// The layout of the episode seeded with `seed`.
    pub fn scenario(&self, seed: u64) -> Result<Scenario, ScenarioError> {
        match self {
            ScenarioSource::Fixed(s) => Ok(s.clone()),
            ScenarioSource::Generated(g) => g.generate(seed),
            ScenarioSource::Mixture(entries) => {
                let i = self.entry_for(seed);
                entries[i]
                    .scenario
                    .scenario(seed)
                    .map_err(|e| in_entry(i, e))
            }
        }
    }

    /// Draws a layout from every source a mixture names (one draw otherwise), so that a
    /// generator whose counts and clearances cannot be met is found at load time
    /// whichever entry the first episodes happen to pick.
    pub fn probe(&self, seed: u64) -> Result<(), ScenarioError> {
        match self {
            ScenarioSource::Mixture(entries) => entries
                .iter()
                .enumerate()
                .try_for_each(|(i, e)| e.scenario.probe(seed).map_err(|err| in_entry(i, err))),
            other => other.scenario(seed).map(|_| ()),
        }
    }
}

/// Training or evaluation semantics (SPEC §4–5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EpisodeMode {
    /// A collision is a failure: penalty and termination.
    Training,
    /// A collision is counted on each transition into contact, the move that caused it
    /// is undone, and the episode goes on; any collision makes it a failure.
    Evaluation,
}

/// What reaching the last target does to the episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FinalTarget {
    /// The episode ends, a success (SPEC §5; the project's default).
    #[default]
    End,
    /// The final-target reward is paid once and the episode goes on to the step limit
    /// with the last target as the goal: the robot must hold it, and a collision later
    /// still ends a training episode or fails an evaluation one. The regime study's
    /// reading (e) (issue 28): §2.3 (6) says a collision "also terminates the episode"
    /// but says no such thing of the arrival reward, and Fig. 10's 1,750 episodes in 2M
    /// steps are 1,140 steps each, near the 1,500-step limit.
    Hold,
}

impl FinalTarget {
    pub fn is_end(&self) -> bool {
        *self == FinalTarget::End
    }
}

/// What the step limit does to a training episode that still has a target to reach.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TimeLimit {
    /// The episode is truncated and PPO bootstraps the critic's value of its last state
    /// (SPEC §4; the project's default): no penalty for running out of time.
    #[default]
    Truncate,
    /// In training, the step that reaches the limit with a target left is a failure, as a
    /// collision is: the failure penalty and termination, no bootstrap. Under `Truncate`
    /// a policy that stands still until the limit pays its time costs and is then credited
    /// the critic's value, learnt where the policy went on to its targets; where passing a
    /// mover risks the collision penalty, standing can be the better return (issue 31's
    /// residual navigator learnt it in the doorways). Under `Fail` standing costs the time
    /// and the penalty, more than any collision. The evaluation mode is unchanged: the
    /// harness counts a time-out.
    Fail,
}

impl TimeLimit {
    pub fn is_truncate(&self) -> bool {
        *self == TimeLimit::Truncate
    }
}

/// Episode settings. Defaults: dt 0.1 s (the paper's DWA step), 1500 steps, targets
/// reached within 1.0 m (our decision), training mode, the episode ends at the last
/// target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeConfig {
    pub dt: f32,
    pub max_steps: u32,
    pub target_radius: f32,
    pub mode: EpisodeMode,
    /// Left out of the serialised form when `End`, so every existing environment (and
    /// the fingerprint of every shipped policy's env.ron) reads and writes as before.
    #[serde(skip_serializing_if = "FinalTarget::is_end")]
    pub final_target: FinalTarget,
    /// Left out of the serialised form when `Truncate`, for the same reason.
    #[serde(skip_serializing_if = "TimeLimit::is_truncate")]
    pub time_limit: TimeLimit,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        Self {
            dt: 0.1,
            max_steps: 1500,
            target_radius: 1.0,
            mode: EpisodeMode::Training,
            final_target: FinalTarget::End,
            time_limit: TimeLimit::Truncate,
        }
    }
}

/// Everything an [`crate::OmniWheel`] needs, resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OmniWheelConfig {
    pub robot: RobotConfig,
    pub lidar: LidarConfig,
    pub reward: RewardConfig,
    pub realism: RealismConfig,
    pub episode: EpisodeConfig,
    pub scenario: ScenarioSource,
    /// What the observation shows (the full Eq. 3 by default). Absent from configs
    /// written before it existed: read as the default.
    #[serde(default)]
    pub observation: ObservationConfig,
}

impl OmniWheelConfig {
    /// This config with every moving obstacle at `speed` (m/s): a generated scenario's
    /// speed range collapsed to it, a fixed scenario's movers set to it, each source of
    /// a mixture alike. The speed sweeps (E2d, the memory ablation) are built from it.
    pub fn with_mover_speed(&self, speed: f32) -> Self {
        fn set(source: &mut ScenarioSource, speed: f32) {
            match source {
                ScenarioSource::Generated(g) => g.movers.speed = Span(speed, speed),
                ScenarioSource::Fixed(s) => {
                    s.moving_obstacles.iter_mut().for_each(|m| m.speed = speed)
                }
                ScenarioSource::Mixture(entries) => {
                    entries.iter_mut().for_each(|e| set(&mut e.scenario, speed))
                }
            }
        }
        let mut c = self.clone();
        set(&mut c.scenario, speed);
        c
    }

    /// This config with the realism filters on at inertia lag `tau` (s, linear and
    /// angular alike) and friction coefficient `mu`: one cell of the E4a grid.
    pub fn with_realism(&self, tau: f32, mu: f32) -> Self {
        let mut c = self.clone();
        c.realism.enabled = true;
        c.realism.tau_linear = tau;
        c.realism.tau_angular = tau;
        c.realism.mu = mu;
        c
    }

    /// The paper's defaults with the given scenario source.
    pub fn with_scenario(scenario: ScenarioSource) -> Self {
        Self {
            robot: RobotConfig::default(),
            lidar: LidarConfig::default(),
            reward: RewardConfig::default(),
            realism: RealismConfig::default(),
            episode: EpisodeConfig::default(),
            scenario,
            observation: ObservationConfig::default(),
        }
    }

    /// Loads an environment file and the part files it names.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: EnvFile = load_ron(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let part = |p: &str| dir.join(p);
        let robot_path = part(&file.robot);
        let lidar_path = part(&file.sensor);
        let reward_path = part(&file.reward);
        let realism_path = part(&file.realism);
        let scenario_path = part(&file.scenario);
        let config = Self {
            robot: load_ron(&robot_path)?,
            lidar: load_ron(&lidar_path)?,
            reward: load_ron(&reward_path)?,
            realism: load_ron(&realism_path)?,
            episode: file.episode,
            scenario: load_scenario(&scenario_path)?,
            observation: file.observation,
        };
        validate_robot(&config.robot, &robot_path)?;
        validate_lidar(&config.lidar, &lidar_path)?;
        config.reward.validate(&reward_path)?;
        config.realism.validate(&realism_path)?;
        validate_episode(&config.episode, path)?;
        config.observation.validate(path)?;
        config
            .scenario
            .validate_robot(&config.robot.footprint, config.episode.target_radius)
            .map_err(|e| ConfigError::from_scenario(&scenario_path, "", e))?;
        Ok(config)
    }

    /// Checks every part; errors name the part rather than a file.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let here = Path::new("<config>");
        validate_robot(&self.robot, here)?;
        validate_lidar(&self.lidar, here)?;
        self.reward.validate(here)?;
        self.realism.validate(here)?;
        validate_episode(&self.episode, here)?;
        self.observation.validate(here)?;
        self.scenario
            .validate()
            .and_then(|()| {
                self.scenario
                    .validate_robot(&self.robot.footprint, self.episode.target_radius)
            })
            .map_err(|e| ConfigError::from_scenario(here, "scenario.", e))
    }
}

/// Loads a scenario file (`Fixed(...)`, `Generated(...)` or `Mixture([...])`) and
/// validates it. A mixture's entries are written inline, not as paths.
pub fn load_scenario(path: &Path) -> Result<ScenarioSource, ConfigError> {
    let source: ScenarioSource = load_ron(path).map_err(|e| match e {
        // A bare `(...)` is what a scenario looks like without its kind: ron can only say
        // that it expected an identifier.
        ConfigError::Parse {
            file,
            line,
            column,
            field: None,
            message,
        } if message.contains("Expected identifier") => ConfigError::Parse {
            file,
            line,
            column,
            field: None,
            message: format!(
                "{message}: a scenario file starts with its kind, `Fixed(` (one layout) or \
                 `Generated(` (a generator) or `Mixture(` (weighted sources), e.g. `Fixed(name: \"u-trap\", bounds: ..., ...)`; \
                 see configs/scenarios/"
            ),
        },
        other => other,
    })?;
    source
        .validate()
        .map_err(|e| ConfigError::from_scenario(path, "", e))?;
    // A generator whose counts and clearances cannot be met is reported here, naming
    // the file, rather than at the first reset.
    source
        .probe(0)
        .map_err(|e| ConfigError::from_scenario(path, "", e))?;
    Ok(source)
}

/// The on-disk form of an environment file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvFile {
    robot: String,
    sensor: String,
    reward: String,
    realism: String,
    scenario: String,
    #[serde(default)]
    episode: EpisodeConfig,
    #[serde(default)]
    observation: ObservationConfig,
}

fn validate_robot(r: &RobotConfig, file: &Path) -> Result<(), ConfigError> {
    require_positive(file, "footprint.length", r.footprint.length)?;
    require_positive(file, "footprint.width", r.footprint.width)?;
    require_positive(file, "geometry.wheel_radius", r.geometry.wheel_radius)?;
    require_positive(file, "geometry.half_wheelbase", r.geometry.half_wheelbase)?;
    require_positive(file, "geometry.half_track", r.geometry.half_track)?;
    require_positive(file, "limits.linear", r.limits.linear)?;
    require_positive(file, "limits.angular", r.limits.angular)?;
    require_positive(file, "limits.wheel_rim", r.limits.wheel_rim)
}

fn validate_lidar(l: &LidarConfig, file: &Path) -> Result<(), ConfigError> {
    require_positive(file, "range", l.range)?;
    if l.beams == 0 || l.sectors == 0 || l.sectors > l.beams {
        return Err(ConfigError::invalid(
            file,
            "sectors",
            format!(
                "needs 0 < sectors <= beams, got {} and {}",
                l.sectors, l.beams
            ),
        ));
    }
    Ok(())
}

fn validate_episode(e: &EpisodeConfig, file: &Path) -> Result<(), ConfigError> {
    require_positive(file, "episode.dt", e.dt)?;
    require_positive(file, "episode.target_radius", e.target_radius)?;
    if e.max_steps == 0 {
        return Err(ConfigError::invalid(
            file,
            "episode.max_steps",
            "must be at least 1",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_without_its_kind_gets_a_hint() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bare.ron");
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/scenarios/u-trap.ron"),
        )
        .unwrap()
        .replace("Fixed(", "(");
        std::fs::write(&path, text).unwrap();
        let err = load_scenario(&path).unwrap_err().to_string();
        assert!(
            err.contains("bare.ron") && err.contains("`Fixed(`"),
            "{err}"
        );
    }

    #[test]
    fn misspelt_field_names_file_line_and_field() {
        let text = "(\n  w_dist: 1.0,\n  w_sooft: 4.0,\n)";
        let err = parse_ron::<RewardConfig>(text, Path::new("reward.ron")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("reward.ron:3:"), "{msg}");
        assert!(msg.contains("w_sooft"), "{msg}");
    }

    #[test]
    fn wrong_type_names_the_field() {
        let text = "(\n  w_dist: \"one\",\n)";
        let err = parse_ron::<RewardConfig>(text, Path::new("reward.ron")).unwrap_err();
        match &err {
            ConfigError::Parse { line, field, .. } => {
                assert_eq!(*line, 2);
                assert_eq!(field.as_deref(), Some("w_dist"));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn nested_wrong_type_gives_the_dotted_path() {
        let text = "(footprint: (length: true))";
        let err = parse_ron::<RobotConfig>(text, Path::new("robot.ron")).unwrap_err();
        assert!(err.to_string().contains("footprint.length"), "{err}");
    }

    #[test]
    fn empty_struct_gives_paper_defaults() {
        let r: RewardConfig = parse_ron("()", Path::new("x.ron")).unwrap();
        assert_eq!(r, RewardConfig::default());
    }

    #[test]
    fn trailing_garbage_is_an_error() {
        assert!(parse_ron::<RewardConfig>("() )", Path::new("x.ron")).is_err());
    }
}
