//! `OmniWheel`, the paper's OmniWheel-v0 environment.

use crate::config::{ConfigError, EpisodeMode, OmniWheelConfig, TimeLimit};
use crate::guidance::Guide;
use crate::interface::{Env, EnvError, Snapshot, Step};
use crate::observation::TrackedMovers;
use crate::realism::{RealismConfig, RealismStep};
use crate::reward::{self, EventFlags, RewardTerms};
use crate::tracker::MoverTracker;
use crate::vec_env::derive_seed;
use glam::Vec2;
use omninav_kinematics::{BodyTwist, Pose, saturate, world_to_body};
use omninav_plan::DistanceMap;
use omninav_world::{
    Bounds, Lidar, LidarScan, Nearest, ObstacleId, SWEEP_MARGIN, Scenario, ShapeSpec, World,
    disc_clearance,
};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Where each feature sits in the observation vector (Eq. 3):
/// `[d_goal, φ_goal, L_scan[0..S], v_x, v_y, v_ω]`, then the tracked movers' slots when
/// the observation shows them ([`TrackedMovers`]; none in the paper's).
///
/// Normalisation (SPEC §3, our decision): distance by the map diagonal, bearing by π,
/// sector ranges by the LiDAR range, velocities by their limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObservationLayout {
    pub sectors: usize,
    /// Mover slots after the velocity terms.
    pub movers: usize,
}

/// The action's length: `(v_x, v_y, v_ω)`, each normalised to `[−1, 1]`.
pub const ACTION_DIM: usize = 3;

impl ObservationLayout {
    /// The layout of the observations an environment built from `config` gives.
    pub fn of(config: &OmniWheelConfig) -> Self {
        Self {
            sectors: config.lidar.sectors,
            movers: config.observation.movers.map_or(0, |m| m.count),
        }
    }

    /// The paper's layout: `sectors` sectors, no mover slots.
    pub fn paper(sectors: usize) -> Self {
        Self { sectors, movers: 0 }
    }

    pub const GOAL_DISTANCE: usize = 0;
    pub const GOAL_BEARING: usize = 1;
    pub const SCAN_START: usize = 2;

    pub fn dim(&self) -> usize {
        2 + self.sectors + 3 + self.movers * TrackedMovers::SLOT
    }

    pub fn velocity_start(&self) -> usize {
        2 + self.sectors
    }

    pub fn movers_start(&self) -> usize {
        self.velocity_start() + 3
    }
}

/// The events of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Events {
    /// Index of the target reached in this step, if any.
    pub target_reached: Option<usize>,
    /// The last target was reached: the episode succeeded (unless it collided before,
    /// in evaluation mode; see [`StepInfo::collisions`]).
    pub all_targets_reached: bool,
    /// A new contact with an obstacle or the wall began in this step.
    pub collision: bool,
}

/// What a step (or a reset) reports besides observation and reward.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepInfo {
    /// Each reward term separately; their sum is the step's reward.
    pub terms: RewardTerms,
    pub events: Events,
    /// True pose after the step.
    pub pose: Pose,
    /// Actual body velocity after the step (after the realism filters).
    pub velocity: BodyTwist,
    /// Commanded body velocity after limits and wheel saturation.
    pub command: BodyTwist,
    /// Factor the wheel-speed saturation applied (1 when untouched).
    pub wheel_scale: f32,
    /// Whether the action lay outside [−1, 1] and was clipped.
    pub action_clipped: bool,
    /// Slip intensity of the realism filter (0 when off).
    pub slip: f32,
    /// Steps taken in this episode.
    pub step: u32,
    /// Targets reached so far.
    pub targets_reached: usize,
    /// Every target has been reached, in this step or before (differs from
    /// `events.all_targets_reached` only when the episode goes on after the last target,
    /// [`crate::FinalTarget::Hold`]).
    pub all_reached: bool,
    /// Collisions counted so far (evaluation mode can count several): contacts begun,
    /// including one present at the start.
    pub collisions: u32,
    /// Steps so far at which the robot touched an obstacle or the wall (or was refused a
    /// move that would have).
    pub contact_steps: u32,
    /// Whether the robot is in contact now.
    pub in_contact: bool,
    /// Clearance to the nearest obstacle (m) and which it is.
    pub clearance: f32,
    #[serde(skip)]
    pub nearest: ObstacleId,
    /// Distance and body-frame bearing to the current target (m, rad).
    pub goal_distance: f32,
    pub goal_bearing: f32,
    /// Sum of rewards so far in this episode.
    pub episode_return: f32,
}

impl StepInfo {
    /// The episode's success so far: every target reached without a collision or a
    /// step in contact. The one success rule of the project.
    pub fn success(&self) -> bool {
        self.all_reached && self.collisions == 0 && self.contact_steps == 0
    }
}

/// The OmniWheel environment: one robot, one scenario per episode.
///
/// Each instance owns its RNG stream (ChaCha8), seeded by `reset(Some(seed))`; the
/// scenario of an episode, the slip noise and the next episode's seed all come from
/// it, so a copy's results never depend on other copies or on thread scheduling.
pub struct OmniWheel {
    config: OmniWheelConfig,
    lidar: Lidar,
    layout: ObservationLayout,
    rng: ChaCha8Rng,
    scenario: Scenario,
    world: World,
    scan: LidarScan,
    pose: Pose,
    velocity: BodyTwist,
    last_command: BodyTwist,
    target: usize,
    step: u32,
    in_contact: bool,
    collisions: u32,
    contact_steps: u32,
    episode_return: f32,
    episode_seed: u64,
    done: bool,
    /// Which LiDAR sectors the observation shows (its field of view).
    visible: Vec<bool>,
    /// The LiDAR part of the observation as last read (normalised), held between reads
    /// under a slow LiDAR; the sector dropout's own stream.
    seen: Vec<f32>,
    sensor_rng: ChaCha8Rng,
    /// The realism filters of this episode: the config's, with τ and μ drawn where it
    /// gives ranges. Not in the snapshot: restore derives it again from the seed.
    realism: RealismConfig,
    /// The episode's global paths when the goal features point at a waypoint; planned at
    /// reset from the scenario (restore plans them again).
    guide: Option<Guide>,
    /// Progress along the current target's path: the index of its nearest point.
    progress: usize,
    /// Where the current target's path was last planned from, when the robot left the
    /// planned one and it was planned again (restore plans it again from there).
    leg_from: Option<Vec2>,
    /// The scan-based mover tracker, when the observation shows tracked movers; fed the
    /// scan after every reset and step.
    tracker: Option<MoverTracker>,
    /// The static map the tracker tells movers from walls by, when no guide plans on one
    /// (a guided episode's tracker reads the guide's), with the map and obstacles it was
    /// built from: an episode on the same static map keeps it.
    static_map: Option<(Bounds, Vec<ShapeSpec>, DistanceMap)>,
}

/// The distance map's cell when the tracker needs one of its own (m): the guide's default.
const TRACKER_MAP_RESOLUTION: f32 = 0.2;

/// The stream of `derive_seed(episode seed, ·)` that sector dropout draws from: apart from
/// the environment's own stream, so a degraded observation never changes the scenario.
const SENSOR_STREAM: u64 = 0x5E45_0000;

/// The stream of `derive_seed(episode seed, ·)` the episode's τ and μ are drawn from
/// ([`RealismConfig::for_episode`]): apart from the environment's own stream, which the
/// slip noise draws from, so randomised physics change no layout.
pub const PHYSICS_STREAM: u64 = 0x9415_0000;

impl OmniWheel {
    /// Builds the environment; call [`Env::reset`] before stepping.
    pub fn new(config: OmniWheelConfig) -> Result<Self, EnvError> {
        config.validate()?;
        let lidar = Lidar::new(config.lidar)?;
        let layout = ObservationLayout::of(&config);
        let scenario = config.scenario.scenario(0)?;
        let world = World::new(&scenario)?;
        let scan = lidar.new_scan();
        Ok(Self {
            lidar,
            layout,
            rng: ChaCha8Rng::seed_from_u64(0),
            pose: scenario.start,
            scenario,
            world,
            scan,
            velocity: BodyTwist::ZERO,
            last_command: BodyTwist::ZERO,
            target: 0,
            step: 0,
            in_contact: false,
            collisions: 0,
            contact_steps: 0,
            episode_return: 0.0,
            episode_seed: 0,
            done: true,
            visible: config.observation.visible_sectors(config.lidar.sectors),
            seen: Vec::with_capacity(config.lidar.sectors),
            sensor_rng: ChaCha8Rng::seed_from_u64(0),
            realism: config.realism,
            guide: None,
            progress: 0,
            leg_from: None,
            tracker: config
                .observation
                .movers
                .map(|m| MoverTracker::new(m.tracker)),
            static_map: None,
            config,
        })
    }

    pub fn config(&self) -> &OmniWheelConfig {
        &self.config
    }

    pub fn layout(&self) -> ObservationLayout {
        self.layout
    }

    /// The layout of the current episode.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The realism filters of the current episode (τ and μ as drawn, where the config
    /// randomises them).
    pub fn realism(&self) -> &RealismConfig {
        &self.realism
    }

    /// The seed that generated the current episode's scenario.
    pub fn episode_seed(&self) -> u64 {
        self.episode_seed
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn lidar(&self) -> &Lidar {
        &self.lidar
    }

    /// The latest LiDAR scan (full beams and sectors).
    pub fn scan(&self) -> &LidarScan {
        &self.scan
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    pub fn velocity(&self) -> BodyTwist {
        self.velocity
    }

    /// Index of the target being pursued (equals the number of targets once all are
    /// reached).
    pub fn current_target(&self) -> usize {
        self.target
    }

    /// Whether the episode has ended (terminated or truncated).
    pub fn is_done(&self) -> bool {
        self.done
    }

    fn goal_polar(&self) -> (f32, f32) {
        let t = self
            .scenario
            .targets
            .get(self.target)
            .or(self.scenario.targets.last())
            .copied()
            .unwrap_or(Vec2::ZERO);
        self.polar_of(t)
    }

    /// Distance and body-frame bearing of the world point `p`.
    fn polar_of(&self, p: Vec2) -> (f32, f32) {
        let local = world_to_body(self.pose.theta, p - self.pose.position());
        (local.length(), local.y.atan2(local.x))
    }

    /// Where the goal features point: the guide's waypoint, or the current target.
    pub fn goal_point(&self) -> Vec2 {
        let n = self.scenario.targets.len();
        let leg = self.target.min(n.saturating_sub(1));
        match &self.guide {
            Some(g) if self.target < n => g.waypoint(leg, self.progress, self.pose.position()),
            _ => self
                .scenario
                .targets
                .get(leg)
                .copied()
                .unwrap_or(Vec2::ZERO),
        }
    }

    /// The goal features of the observation, normalised: the target's distance by the map
    /// diagonal, a waypoint's by the look-ahead.
    fn goal_features(&self) -> (f32, f32) {
        match self.config.observation.goal.waypoint() {
            None => {
                let (d, phi) = self.goal_polar();
                (d / self.scenario.bounds.diagonal(), phi)
            }
            Some(w) => {
                let (d, phi) = self.polar_of(self.goal_point());
                (d / w.lookahead, phi)
            }
        }
    }

    /// Plans the episode's paths when the goal features need them.
    fn plan_guide(&mut self) -> Result<(), EnvError> {
        self.guide = match self.config.observation.goal.waypoint() {
            None => None,
            Some(w) => Some(
                Guide::new(
                    *w,
                    &self.scenario,
                    &self.config.robot.footprint,
                    0.9 * self.config.episode.target_radius,
                )
                .map_err(|e| {
                    ConfigError::invalid(std::path::Path::new("<config>"), "observation.goal", e)
                })?,
            ),
        };
        Ok(())
    }

    /// Builds the tracker's own static map when it needs one and no guide has one. The
    /// distance transform of a 50 × 50 m map at 0.2 m is a quarter of the 10 ms that
    /// docs/PERFORMANCE.md gives at 0.1 m, which an episode of a fixed scene or an open
    /// generated one would otherwise pay at every reset.
    fn plan_tracker_map(&mut self) -> Result<(), EnvError> {
        if self.tracker.is_none() || self.guide.is_some() {
            self.static_map = None;
            return Ok(());
        }
        let (bounds, shapes) = (&self.scenario.bounds, &self.scenario.static_obstacles);
        if let Some((b, s, _)) = &self.static_map
            && b == bounds
            && s == shapes
        {
            return Ok(());
        }
        let map = DistanceMap::new(bounds, shapes, TRACKER_MAP_RESOLUTION).map_err(|e| {
            ConfigError::invalid(std::path::Path::new("<config>"), "observation.movers", e)
        })?;
        self.static_map = Some((*bounds, shapes.clone(), map));
        Ok(())
    }

    /// Feeds the latest scan to the tracker (one control period on).
    fn track_movers(&mut self) {
        let Some(tracker) = &mut self.tracker else {
            return;
        };
        let map = match (&self.guide, &self.static_map) {
            (Some(g), _) => g.map(),
            (None, Some((_, _, m))) => m,
            (None, None) => unreachable!("plan_tracker_map gives a tracker without a guide a map"),
        };
        let points = self
            .scan
            .hit_points(&self.lidar, self.pose.position(), self.pose.theta);
        tracker.update(&points, self.pose.position(), map, self.config.episode.dt);
    }

    /// The movers the tracker follows now (empty when the observation shows none).
    pub fn tracks(&self) -> &[crate::tracker::Track] {
        self.tracker.as_ref().map_or(&[], |t| t.tracks())
    }

    /// The distance the attraction term is paid on for a robot at `p` pursuing target
    /// `leg`, with progress `k` on its path: the straight line to the target, or the path
    /// length still to go when the episode is guided.
    fn distance_to_go(&self, leg: usize, k: usize, p: Vec2) -> f32 {
        match &self.guide {
            Some(g) => g.remaining(leg, k, p),
            None => (self.scenario.targets[leg] - p).length(),
        }
    }

    /// The observation of Eq. 3, as [`ObservationConfig`] lets the policy see it. Reads
    /// the LiDAR into `seen` when this step is a reading step.
    fn observation(&mut self) -> Vec<f32> {
        let (d, phi) = self.goal_features();
        let limits = self.config.robot.limits;
        let range = self.lidar.config().range;
        let oc = self.config.observation;
        let mut obs = Vec::with_capacity(self.layout.dim());
        obs.push(d);
        obs.push(phi / PI);
        if oc.is_full_lidar() {
            obs.extend(self.scan.sectors.iter().map(|r| r / range));
        } else {
            if self.step.is_multiple_of(oc.lidar_every) {
                let sectors = self.scan.sectors.iter().map(|r| r / range);
                oc.read_lidar(sectors, &self.visible, &mut self.sensor_rng, &mut self.seen);
            }
            obs.extend_from_slice(&self.seen);
        }
        if oc.velocity {
            obs.push(self.velocity.vx / limits.linear);
            obs.push(self.velocity.vy / limits.linear);
            obs.push(self.velocity.omega / limits.angular);
        } else {
            obs.extend([0.0; 3]);
        }
        if let (Some(m), Some(t)) = (&oc.movers, &self.tracker) {
            m.write(t.tracks(), &self.pose, limits.linear, &mut obs);
        }
        obs
    }

    fn info(
        &self,
        terms: RewardTerms,
        events: Events,
        nearest: Nearest,
        extra: StepExtras,
    ) -> StepInfo {
        let (goal_distance, goal_bearing) = self.goal_polar();
        StepInfo {
            terms,
            events,
            pose: self.pose,
            velocity: self.velocity,
            command: extra.command,
            wheel_scale: extra.wheel_scale,
            action_clipped: extra.action_clipped,
            slip: extra.slip,
            step: self.step,
            targets_reached: self.target,
            all_reached: self.target >= self.scenario.targets.len(),
            collisions: self.collisions,
            contact_steps: self.contact_steps,
            in_contact: self.in_contact,
            clearance: nearest.clearance,
            nearest: nearest.obstacle,
            goal_distance,
            goal_bearing,
            episode_return: self.episode_return,
        }
    }

    fn episode_realism(&self) -> RealismConfig {
        self.config
            .realism
            .for_episode(derive_seed(self.episode_seed, PHYSICS_STREAM))
    }

    /// Largest overspeed penalty over the movers inside the caution zone (Eq. 8–10).
    fn dynamic_repulsion(&self) -> f32 {
        let cfg = &self.config.reward;
        let fp = &self.config.robot.footprint;
        let v_world = self.pose.world_velocity(self.velocity);
        let robot = self.pose.position();
        self.world
            .movers()
            .iter()
            .filter(|m| disc_clearance(fp, &self.pose, m.position, m.radius) < cfg.caution())
            .map(|m| reward::overspeed_toward(cfg, v_world, robot, m.position))
            .fold(0.0, f32::min)
    }
}

#[derive(Clone, Copy, Default)]
struct StepExtras {
    command: BodyTwist,
    wheel_scale: f32,
    action_clipped: bool,
    slip: f32,
}

impl Env for OmniWheel {
    type Info = StepInfo;

    fn observation_dim(&self) -> usize {
        self.layout.dim()
    }

    fn action_dim(&self) -> usize {
        ACTION_DIM
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f32>, StepInfo), EnvError> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        self.episode_seed = self.rng.next_u64();
        self.scenario = self.config.scenario.scenario(self.episode_seed)?;
        self.world = World::new(&self.scenario)?;
        self.pose = self.scenario.start;
        self.velocity = BodyTwist::ZERO;
        self.last_command = BodyTwist::ZERO;
        self.target = 0;
        self.step = 0;
        self.collisions = 0;
        self.contact_steps = 0;
        self.episode_return = 0.0;
        self.done = false;
        self.sensor_rng = ChaCha8Rng::seed_from_u64(derive_seed(self.episode_seed, SENSOR_STREAM));
        self.realism = self.episode_realism();
        self.progress = 0;
        self.leg_from = None;
        self.plan_guide()?;
        self.plan_tracker_map()?;
        if let Some(t) = &mut self.tracker {
            t.reset();
        }
        let fp = self.config.robot.footprint;
        self.in_contact = self.world.collides(&fp, &self.pose);
        if self.in_contact && self.config.episode.mode == EpisodeMode::Evaluation {
            // Validation keeps hand-written starts clear; a start in contact anyway (a
            // mover at t = 0, a scenario built in code) is a collision from the outset.
            self.collisions = 1;
            self.contact_steps = 1;
        }
        self.world.scan(&self.lidar, &self.pose, &mut self.scan);
        self.track_movers();
        let nearest = self.world.nearest(&fp, &self.pose);
        let info = self.info(
            RewardTerms::default(),
            Events::default(),
            nearest,
            StepExtras {
                wheel_scale: 1.0,
                ..Default::default()
            },
        );
        Ok((self.observation(), info))
    }

    fn step(&mut self, action: &[f32]) -> Result<Step<StepInfo>, EnvError> {
        if self.done {
            return Err(EnvError::EpisodeOver);
        }
        if action.len() != 3 {
            return Err(EnvError::ActionSize {
                expected: 3,
                got: action.len(),
            });
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(EnvError::NonFiniteAction {
                index: i,
                value: action[i],
            });
        }
        let cfg = &self.config;
        let dt = cfg.episode.dt;
        let fp = cfg.robot.footprint;
        let limits = cfg.robot.limits;
        let action_clipped = action.iter().any(|a| a.abs() > 1.0);
        let a = action
            .iter()
            .map(|a| a.clamp(-1.0, 1.0))
            .collect::<Vec<_>>();
        let requested = BodyTwist::new(
            a[0] * limits.linear,
            a[1] * limits.linear,
            a[2] * limits.angular,
        );
        let sat = saturate(&cfg.robot.geometry, &limits, requested);
        let command = sat.twist;
        let RealismStep {
            velocity: v_next,
            slip,
            ..
        } = self
            .realism
            .apply(self.velocity, command, dt, &mut self.rng);

        // Once every target is reached (an episode that holds the last one) the last
        // target stays the goal of the shaping terms.
        let finished = self.target >= self.scenario.targets.len();
        let leg = self.target.min(self.scenario.targets.len() - 1);
        let target_pos = self.scenario.targets[leg];
        let prev_pose = self.pose;
        let mut d_prev = self.distance_to_go(leg, self.progress, prev_pose.position());
        let moved = prev_pose.integrate(v_next, dt);
        self.step += 1;
        self.world.set_time(self.step as f64 * dt as f64);

        let go = self.world.nearest_by_kind(&fp, &moved);
        let at_moved = go.nearest();
        let training = cfg.episode.mode == EpisodeMode::Training;
        let mut nearest = at_moved;
        let failure;
        let contact;
        if training {
            contact = at_moved.clearance <= 0.0;
            self.pose = moved;
            self.velocity = v_next;
            failure = contact;
        } else {
            // A move may leave a contact but never enter one or go deeper. Fixed
            // obstacles (walls included): from a clear pose the whole segment to the new
            // pose must stay clear, so no step cuts a corner or crosses a thin wall; from
            // a pose in contact (only a start built in code gets there) the move must
            // increase the clearance. Movers: the new clearance must be positive or
            // larger than if the robot stood still. Else the move is undone and the
            // robot stops. A mover still drives into a standing robot: that is contact
            // too.
            let stay = self.world.nearest_by_kind(&fp, &prev_pose);
            let fixed_ok = if stay.fixed.clearance > SWEEP_MARGIN {
                self.world
                    .fixed_path_clear(&fp, &prev_pose, stay.fixed.clearance, &moved)
            } else {
                go.fixed.clearance > stay.fixed.clearance
            };
            let movers_ok =
                go.movers.clearance > 0.0 || go.movers.clearance > stay.movers.clearance;
            if fixed_ok && movers_ok {
                self.pose = moved;
                self.velocity = v_next;
            } else {
                self.pose = prev_pose;
                self.velocity = BodyTwist::ZERO;
                nearest = stay.nearest();
            }
            // A refused move into an obstacle is a bump: contact as much as standing in it.
            contact = !fixed_ok || at_moved.clearance <= 0.0 || nearest.clearance <= 0.0;
            failure = contact && !self.in_contact && cfg.reward.collision_penalty_in_evaluation;
        }
        let new_contact = contact && !self.in_contact;
        let collision = if training { contact } else { new_contact };
        if collision {
            self.collisions += 1;
        }
        if contact {
            self.contact_steps += 1;
        }
        self.in_contact = contact;

        // Shaping terms are measured against the target pursued during this step.
        let rc = &cfg.reward;
        if let Some(g) = &mut self.guide {
            let here = self.pose.position();
            match g.progress(leg, here, self.progress) {
                Some(k) => self.progress = k,
                None => {
                    g.replan(leg, here);
                    self.leg_from = Some(here);
                    self.progress = 0;
                    // The step's progress is measured on the new path alone.
                    d_prev = g.remaining(leg, 0, prev_pose.position());
                }
            }
        }
        let local_goal = world_to_body(self.pose.theta, target_pos - self.pose.position());
        // (d to the target, d the attraction is paid on, φ of the heading term). Unguided,
        // as the paper's env always computed them (the shipped environments' episodes are
        // bit-identical, crates/env/tests/unchanged.rs); guided, the path still to go and
        // the waypoint's bearing: the heading term rewards facing where the goal features
        // point.
        let (d_target, d_now, phi) = match &self.guide {
            None => {
                let d = local_goal.length();
                (d, d, local_goal.y.atan2(local_goal.x))
            }
            Some(_) => (
                (target_pos - self.pose.position()).length(),
                self.distance_to_go(leg, self.progress, self.pose.position()),
                if finished {
                    local_goal.y.atan2(local_goal.x)
                } else {
                    self.polar_of(self.goal_point()).1
                },
            ),
        };
        let reached = !finished && d_target <= cfg.episode.target_radius && !(failure && training);
        let last = self.target + 1 == self.scenario.targets.len();
        // Out of steps with a target left, under `TimeLimit::Fail`: a training failure.
        let out_of_time = training
            && cfg.episode.time_limit == TimeLimit::Fail
            && !finished
            && !(reached && last)
            && self.step >= cfg.episode.max_steps;
        let failure = failure || out_of_time;
        let mut terms = RewardTerms {
            attraction: reward::goal_attraction(rc, d_prev, d_now),
            repulsion: reward::obstacle_repulsion(rc, nearest.clearance),
            dynamic: self.dynamic_repulsion(),
            heading: reward::heading_alignment(rc, phi),
            smoothness: reward::smoothness(rc, command, self.last_command),
            yaw: reward::yaw_damping(rc, command.omega),
            time: reward::time_cost(rc),
            event: 0.0,
        };
        terms.event = reward::event_reward(
            rc,
            EventFlags {
                failure,
                intermediate_target: reached && !last,
                final_target: reached && last,
            },
        );
        self.last_command = command;

        let mut events = Events {
            collision,
            ..Default::default()
        };
        if reached {
            events.target_reached = Some(self.target);
            self.target += 1;
            self.progress = 0;
            self.leg_from = None;
            events.all_targets_reached = last;
        }
        let terminated = (failure && training)
            || (events.all_targets_reached && cfg.episode.final_target.is_end());
        let truncated = !terminated && self.step >= cfg.episode.max_steps;
        self.done = terminated || truncated;
        let reward = terms.total();
        self.episode_return += reward;

        self.world.scan(&self.lidar, &self.pose, &mut self.scan);
        self.track_movers();
        let info = self.info(
            terms,
            events,
            nearest,
            StepExtras {
                command,
                wheel_scale: sat.wheel_scale,
                action_clipped,
                slip,
            },
        );
        Ok(Step {
            observation: self.observation(),
            reward,
            terminated,
            truncated,
            info,
        })
    }
}

/// Everything that changes during an episode; with the config it determines the future.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OmniWheelState {
    rng: ChaCha8Rng,
    scenario: Scenario,
    pose: Pose,
    velocity: BodyTwist,
    last_command: BodyTwist,
    target: usize,
    step: u32,
    in_contact: bool,
    collisions: u32,
    /// Absent from states saved before it was counted: read as 0.
    #[serde(default)]
    contact_steps: u32,
    episode_return: f32,
    episode_seed: u64,
    done: bool,
    /// Absent from states saved before observations could be degraded: the full
    /// observation needs neither.
    #[serde(default)]
    seen: Vec<f32>,
    #[serde(default = "unseeded")]
    sensor_rng: ChaCha8Rng,
    /// Progress along a guided episode's path, and where its current leg was replanned
    /// from; 0 and none for states saved before they existed.
    #[serde(default)]
    progress: usize,
    #[serde(default)]
    leg_from: Option<Vec2>,
    /// The mover tracker's state, when the observation shows tracked movers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tracker: Option<MoverTracker>,
}

fn unseeded() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(0)
}

impl Snapshot for OmniWheel {
    type State = OmniWheelState;

    fn snapshot(&self) -> OmniWheelState {
        OmniWheelState {
            rng: self.rng.clone(),
            scenario: self.scenario.clone(),
            pose: self.pose,
            velocity: self.velocity,
            last_command: self.last_command,
            target: self.target,
            step: self.step,
            in_contact: self.in_contact,
            collisions: self.collisions,
            contact_steps: self.contact_steps,
            episode_return: self.episode_return,
            episode_seed: self.episode_seed,
            done: self.done,
            seen: self.seen.clone(),
            sensor_rng: self.sensor_rng.clone(),
            progress: self.progress,
            leg_from: self.leg_from,
            tracker: self.tracker.clone(),
        }
    }

    fn restore(&mut self, s: OmniWheelState) -> Result<(), EnvError> {
        s.scenario.validate()?;
        self.world = World::new(&s.scenario)?;
        self.world
            .set_time(s.step as f64 * self.config.episode.dt as f64);
        self.rng = s.rng;
        self.scenario = s.scenario;
        self.pose = s.pose;
        self.velocity = s.velocity;
        self.last_command = s.last_command;
        self.target = s.target;
        self.step = s.step;
        self.in_contact = s.in_contact;
        self.collisions = s.collisions;
        self.contact_steps = s.contact_steps;
        self.episode_return = s.episode_return;
        self.episode_seed = s.episode_seed;
        self.done = s.done;
        self.seen = s.seen;
        self.sensor_rng = s.sensor_rng;
        self.progress = s.progress;
        self.leg_from = s.leg_from;
        self.realism = self.episode_realism();
        self.plan_guide()?;
        if let (Some(g), Some(from)) = (&mut self.guide, self.leg_from) {
            g.replan(self.target, from);
        }
        self.plan_tracker_map()?;
        if let Some(t) = &mut self.tracker {
            // A state saved without one (before trackers existed) starts it afresh.
            *t = s.tracker.unwrap_or_else(|| MoverTracker::new(t.config));
        }
        self.world.scan(&self.lidar, &self.pose, &mut self.scan);
        Ok(())
    }
}
