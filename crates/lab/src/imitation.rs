//! A teacher's demonstrations for behaviour cloning (issue 31): the planner a training
//! config names in `imitation.teacher`, driven through the one harness on seeded
//! episodes of the training environment, with the observation the policy would have seen
//! and the teacher's command recorded at every step.
//!
//! Without noise the teacher drives the episodes exactly as `evaluate` scores it (the
//! same harness, the same seeds give the same records), so its demonstrations' success
//! rate is its score on them; with `noise` its executed commands are perturbed and its
//! labels are not ([`demonstrate`]). In a DAgger round the clone drives and the teacher
//! only labels ([`dagger_round`]). What the agent does with them is
//! [`omninav_agent::imitation`]'s.

use crate::planner::{Planner, records_csv};
use crate::progress::Progress;
use omninav_agent::Backend;
use omninav_agent::imitation::{Demonstration, Demonstrations, ImitationConfig, NearMovers};
use omninav_env::derive_seed;
use omninav_env::harness::{Controller, EpisodeBrief, EpisodeRecord, Percept, evaluate};
use omninav_env::observation::TrackedMovers;
use omninav_env::{ACTION_DIM, EpisodeMode, ObservationLayout, OmniWheelConfig};
use omninav_kinematics::{BodyTwist, SpeedLimits};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::path::Path;
use std::sync::Mutex;

/// A controller that drives as `driver` does, or as the teacher where there is none, and
/// keeps what it saw and what the teacher commanded.
struct Recorder {
    teacher: Box<dyn Controller>,
    driver: Option<Box<dyn Controller>>,
    limits: SpeedLimits,
    episode: Demonstration,
    /// The standard deviation of the noise added to a teacher's executed command
    /// (normalised), and its generator, seeded from each episode's seed.
    noise: f32,
    rng: ChaCha8Rng,
}

/// The stream of `derive_seed(episode seed, ·)` a demonstration's noise is drawn from.
const NOISE_STREAM: u64 = 0x0da7_0001;

impl Controller for Recorder {
    fn name(&self) -> String {
        self.driver.as_ref().unwrap_or(&self.teacher).name()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.episode = Demonstration {
            seed: brief.seed,
            ..Default::default()
        };
        self.rng = ChaCha8Rng::seed_from_u64(derive_seed(brief.seed, NOISE_STREAM));
        if let Some(d) = &mut self.driver {
            d.reset(brief)?;
        }
        self.teacher.reset(brief)
    }

    fn act(&mut self, percept: &Percept) -> BodyTwist {
        let cmd = self.teacher.act(percept);
        self.episode
            .observations
            .extend_from_slice(percept.observation);
        // As the harness turns it into the environment's action, clipped to the box the
        // policy's actions are scored in.
        let l = self.limits;
        self.episode.actions.extend(
            [cmd.vx / l.linear, cmd.vy / l.linear, cmd.omega / l.angular].map(|a| {
                if a.is_finite() {
                    a.clamp(-1.0, 1.0)
                } else {
                    0.0
                }
            }),
        );
        match &mut self.driver {
            Some(d) => d.act(percept),
            None if self.noise > 0.0 => {
                let (noise, rng) = (self.noise, &mut self.rng);
                let mut z = || {
                    let x: f32 = StandardNormal.sample(rng);
                    noise * x
                };
                BodyTwist {
                    vx: cmd.vx + z() * l.linear,
                    vy: cmd.vy + z() * l.linear,
                    omega: cmd.omega + z() * l.angular,
                }
            }
            None => cmd,
        }
    }
}

/// What decides a set of demonstrations, as the text their file carries: a file made
/// another way is never reused for this.
pub fn recipe(teacher: &Planner, cfg: &ImitationConfig, env: &OmniWheelConfig) -> String {
    serde_json::json!({
        "teacher": teacher,
        "episodes": cfg.episodes,
        "seed": cfg.seed,
        "successes_only": cfg.successes_only,
        "noise": cfg.noise,
        "env": env,
        "scoring_version": omninav_env::harness::SCORING_VERSION,
    })
    .to_string()
}

/// The teacher's demonstrations on `cfg.episodes` seeded episodes of `env`, over `jobs`
/// threads, with every episode's record (kept or not). Episodes are independent, so
/// neither depends on `jobs`.
pub fn demonstrate(
    cfg: &ImitationConfig,
    env: &OmniWheelConfig,
    backend: Backend,
    jobs: usize,
    progress: &dyn Progress,
) -> anyhow::Result<(Demonstrations, Vec<EpisodeRecord>)> {
    let teacher = Planner::shipped(&cfg.teacher)?;
    let seeds: Vec<u64> = (0..cfg.episodes as u64).map(|k| cfg.seed + k).collect();
    let (mut demos, records) = record(
        &teacher, None, cfg.noise, env, &seeds, backend, jobs, progress,
    )?;
    demos.recipe = recipe(&teacher, cfg, env);
    if cfg.successes_only {
        demos.episodes.retain(|d| d.success);
    }
    Ok((demos, records))
}

/// DAgger round `round`: `student` drives the round's episodes
/// ([`ImitationConfig::dagger_seeds`]) and the teacher labels every step; every episode
/// is kept, and its record is the student's. An episode ends at its first contact unless
/// `dagger_through_contacts` lets it go on as an evaluation episode does.
pub fn dagger_round(
    cfg: &ImitationConfig,
    env: &OmniWheelConfig,
    student: &Planner,
    round: usize,
    backend: Backend,
    jobs: usize,
    progress: &dyn Progress,
) -> anyhow::Result<(Demonstrations, Vec<EpisodeRecord>)> {
    let teacher = Planner::shipped(&cfg.teacher)?;
    let seeds: Vec<u64> = cfg.dagger_seeds(round).collect();
    let mut env = env.clone();
    if let Some(n) = cfg.dagger_max_steps {
        env.episode.max_steps = env.episode.max_steps.min(n);
    }
    if cfg.dagger_through_contacts {
        env.episode.mode = EpisodeMode::Evaluation;
    }
    record(
        &teacher,
        Some(student),
        0.0,
        &env,
        &seeds,
        backend,
        jobs,
        progress,
    )
}

/// One episode per seed of `env` driven by `driver` (or the teacher, its commands with
/// `noise` added), the teacher's clean command recorded at every step, spread over `jobs` threads; in seed order.
#[allow(clippy::too_many_arguments)]
fn record(
    teacher: &Planner,
    driver: Option<&Planner>,
    noise: f32,
    env: &OmniWheelConfig,
    seeds: &[u64],
    backend: Backend,
    jobs: usize,
    progress: &dyn Progress,
) -> anyhow::Result<(Demonstrations, Vec<EpisodeRecord>)> {
    let label = match driver {
        Some(d) => format!("{} driving, {} labelling", d.name(), teacher.name()),
        None => format!("{} demonstrating", teacher.name()),
    };
    let bar = progress.episodes(&label, seeds.len() as u64);
    let jobs = jobs.clamp(1, seeds.len().max(1));
    let wins = Mutex::new((0usize, 0usize));
    type Done = (usize, EpisodeRecord, Demonstration);
    let results: Vec<anyhow::Result<Vec<Done>>> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs)
            .map(|w| {
                let (wins, bar) = (&wins, &bar);
                s.spawn(move || -> anyhow::Result<Vec<Done>> {
                    let mut rec = Recorder {
                        teacher: teacher.build(backend, env)?,
                        driver: driver.map(|d| d.build(backend, env)).transpose()?,
                        limits: env.robot.limits,
                        episode: Demonstration::default(),
                        noise,
                        rng: ChaCha8Rng::seed_from_u64(0),
                    };
                    let mut out = Vec::new();
                    for (i, &seed) in seeds.iter().enumerate().skip(w).step_by(jobs) {
                        let e = evaluate(&mut rec, env, &[seed], false)?;
                        let r = e.records.into_iter().next().expect("one seed, one record");
                        let mut demo = std::mem::take(&mut rec.episode);
                        demo.success = r.success;
                        let mut k = wins.lock().unwrap();
                        k.0 += r.success as usize;
                        k.1 += 1;
                        bar.set_message(format!("success {:.1}%", 100.0 * k.0 as f64 / k.1 as f64));
                        bar.inc(1);
                        out.push((i, r, demo));
                    }
                    Ok(out)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|h| h.join().expect("demonstration worker panicked"))
            .collect()
    });
    bar.finish();
    let mut done: Vec<Done> = Vec::with_capacity(seeds.len());
    for r in results {
        done.extend(r?);
    }
    done.sort_by_key(|d| d.0);
    let records = done.iter().map(|d| d.1.clone()).collect();
    Ok((
        Demonstrations {
            recipe: String::new(),
            obs_dim: ObservationLayout::of(env).dim(),
            act_dim: ACTION_DIM,
            episodes: done.into_iter().map(|d| d.2).collect(),
        },
        records,
    ))
}

/// The demonstrations for a run writing into `out`: `out/demonstrations.bin` when it
/// holds this recipe's, else recorded afresh (and written there with the teacher's
/// records, `demonstrations.csv`).
pub fn demonstrations_for(
    cfg: &ImitationConfig,
    env: &OmniWheelConfig,
    out: &Path,
    backend: Backend,
    progress: &dyn Progress,
) -> anyhow::Result<Demonstrations> {
    let path = out.join("demonstrations.bin");
    let want = recipe(&Planner::shipped(&cfg.teacher)?, cfg, env);
    if let Ok(d) = Demonstrations::load(&path)
        && d.recipe == want
    {
        progress.note(&format!(
            "reusing {} demonstrations ({} steps) in {}",
            d.episodes.len(),
            d.steps(),
            path.display()
        ));
        return Ok(d);
    }
    let (demos, records) = demonstrate(cfg, env, backend, crate::default_jobs(), progress)?;
    std::fs::write(out.join("demonstrations.csv"), records_csv(&records, &[]))?;
    demos.save(&path)?;
    let wins = records.iter().filter(|r| r.success).count();
    progress.note(&format!(
        "{}: {wins} of {} episodes succeeded; kept {} ({} steps) in {}",
        cfg.teacher,
        records.len(),
        demos.episodes.len(),
        demos.steps(),
        path.display()
    ));
    Ok(demos)
}

/// Each demonstrated step's weight in the cloning's loss, as `imitation.near_movers` and
/// `imitation.near_walls` ask ([`ImitationConfig::near_movers`]), read from the
/// observation's mover slots and LiDAR sectors.
pub struct Weigher {
    near: Option<(NearMovers, TrackedMovers, usize)>,
    /// The rule, the LiDAR's range (sectors are normalised by it) and the sector count.
    walls: Option<(NearMovers, f32, usize)>,
}

impl Weigher {
    /// Refuses `near_movers` on an environment whose observation has no mover slots.
    pub fn new(cfg: &ImitationConfig, env: &OmniWheelConfig) -> anyhow::Result<Self> {
        let walls = cfg
            .near_walls
            .map(|w| (w, env.lidar.range, ObservationLayout::of(env).sectors));
        let Some(near) = cfg.near_movers else {
            return Ok(Self { near: None, walls });
        };
        let movers = env.observation.movers.ok_or_else(|| {
            anyhow::anyhow!(
                "imitation.near_movers reads the tracked movers, but the training \
                 environment has no observation.movers"
            )
        })?;
        Ok(Self {
            near: Some((near, movers, ObservationLayout::of(env).movers_start())),
            walls,
        })
    }

    /// Sets every episode's `weights` (left empty, 1 each, with neither rule).
    pub fn weigh(&self, demos: &mut Demonstrations) {
        if self.near.is_none() && self.walls.is_none() {
            return;
        }
        let d = demos.obs_dim.max(1);
        let scan = ObservationLayout::SCAN_START;
        for e in &mut demos.episodes {
            e.weights = e
                .observations
                .chunks_exact(d)
                .map(|o| {
                    let movers = self.near.map_or(1.0, |(near, movers, start)| {
                        near.weight_at(movers.nearest_edge(&o[start.min(o.len())..]))
                    });
                    let walls = self.walls.map_or(1.0, |(rule, range, sectors)| {
                        let nearest = o[scan.min(o.len())..(scan + sectors).min(o.len())]
                            .iter()
                            .copied()
                            .reduce(f32::min);
                        rule.weight_at(nearest.map(|v| v * range))
                    });
                    movers.max(walls)
                })
                .collect();
        }
    }
}
