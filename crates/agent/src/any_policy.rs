//! The one place a [`PolicyKind`] read at run time (from a config or a checkpoint)
//! becomes an actor-critic type: [`AnyPolicy`], one of the three actor-critics' trainers
//! ([`AnyTrainer`]) or controllers ([`AnyController`]), each forwarding to the generic
//! one it holds. Code above the agent builds and drives these and never matches on the
//! kind.

use crate::checkpoint::{TrainError, read_state};
use crate::config::{PolicyKind, TrainConfig};
use crate::controller::{ActionMode, HostView, PolicyController};
use crate::policy::{BuildPolicy, GruActorCritic, LstmActorCritic, MlpActorCritic};
use crate::prior::ActionPrior;
use crate::train::{EpisodeOutcome, Trainer, UpdateMetrics};
use burn::tensor::Device;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_env::{Env, Snapshot};
use omninav_kinematics::BodyTwist;
use std::marker::PhantomData;
use std::path::Path;

/// What is made of each actor-critic type `P`: `Of<P>`.
pub trait PerPolicy {
    type Of<P: BuildPolicy>;
}

/// `W`'s thing for the actor-critic of one [`PolicyKind`].
pub enum AnyPolicy<W: PerPolicy> {
    Mlp(W::Of<MlpActorCritic>),
    Gru(W::Of<GruActorCritic>),
    Lstm(W::Of<LstmActorCritic>),
}

/// `$make` with `$p` the actor-critic type of `$kind`, in that kind's variant.
macro_rules! for_kind {
    ($kind:expr, $p:ident => $make:expr) => {
        match $kind {
            PolicyKind::Mlp => {
                type $p = MlpActorCritic;
                AnyPolicy::Mlp($make)
            }
            PolicyKind::Gru => {
                type $p = GruActorCritic;
                AnyPolicy::Gru($make)
            }
            PolicyKind::Lstm => {
                type $p = LstmActorCritic;
                AnyPolicy::Lstm($make)
            }
        }
    };
}

/// `$e` on the generic value `$x` an [`AnyPolicy`] holds.
macro_rules! each {
    ($any:expr, $x:ident => $e:expr) => {
        match $any {
            AnyPolicy::Mlp($x) => $e,
            AnyPolicy::Gru($x) => $e,
            AnyPolicy::Lstm($x) => $e,
        }
    };
}

/// [`each`] for an `$e` that gives the value back changed: the result in the same variant.
macro_rules! map_each {
    ($any:expr, $x:ident => $e:expr) => {
        match $any {
            AnyPolicy::Mlp($x) => AnyPolicy::Mlp($e),
            AnyPolicy::Gru($x) => AnyPolicy::Gru($e),
            AnyPolicy::Lstm($x) => AnyPolicy::Lstm($e),
        }
    };
}

impl<W: PerPolicy> AnyPolicy<W> {
    pub fn kind(&self) -> PolicyKind {
        match self {
            AnyPolicy::Mlp(_) => PolicyKind::Mlp,
            AnyPolicy::Gru(_) => PolicyKind::Gru,
            AnyPolicy::Lstm(_) => PolicyKind::Lstm,
        }
    }
}

/// [`Trainer`]s on environments `E`.
pub struct Trainers<E>(PhantomData<E>);

impl<E: Env + Snapshot + Send> PerPolicy for Trainers<E> {
    type Of<P: BuildPolicy> = Trainer<P, E>;
}

/// The trainer of the actor-critic a config names.
pub type AnyTrainer<E> = AnyPolicy<Trainers<E>>;

impl<E> AnyTrainer<E>
where
    E: Env + Snapshot + Send,
    E::Info: EpisodeOutcome + Send,
{
    /// A fresh run of `config.policy.kind` ([`Trainer::new`]).
    pub fn new(config: TrainConfig, envs: Vec<E>, device: Device) -> Result<Self, TrainError> {
        Ok(for_kind!(config.policy.kind, P => Trainer::<P, E>::new(config, envs, device)?))
    }

    /// Continues the run saved in `dir` with the kind its checkpoint names
    /// ([`Trainer::resume`]).
    pub fn resume(dir: &Path, envs: Vec<E>, device: Device) -> Result<Self, TrainError> {
        let kind = read_state(&crate::checkpoint::checkpoint_to_read(dir))?
            .config
            .policy
            .kind;
        Ok(for_kind!(kind, P => Trainer::<P, E>::resume(dir, envs, device)?))
    }

    pub fn config(&self) -> &TrainConfig {
        each!(self, t => &t.config)
    }

    pub fn config_mut(&mut self) -> &mut TrainConfig {
        each!(self, t => &mut t.config)
    }

    pub fn steps(&self) -> u64 {
        each!(self, t => t.steps())
    }

    pub fn updates(&self) -> usize {
        each!(self, t => t.updates())
    }

    pub fn total_updates(&self) -> usize {
        each!(self, t => t.total_updates())
    }

    pub fn is_done(&self) -> bool {
        each!(self, t => t.is_done())
    }

    pub fn train_update(&mut self) -> Result<UpdateMetrics, TrainError> {
        each!(self, t => t.train_update())
    }

    pub fn save(&self, dir: &Path) -> Result<(), TrainError> {
        each!(self, t => t.save(dir))
    }

    /// Clones `demos` before the first update ([`Trainer::imitate`]).
    pub fn imitate(
        &mut self,
        demos: &crate::imitation::Demonstrations,
        epochs: usize,
        on_epoch: impl FnMut(&crate::imitation::CloneEpoch),
    ) -> Result<Vec<crate::imitation::CloneEpoch>, TrainError> {
        each!(self, t => t.imitate(demos, epochs, on_epoch))
    }

    /// [`Trainer::demonstrations_needed`].
    pub fn demonstrations_needed(&self) -> Option<crate::checkpoint::DemoFingerprint> {
        each!(self, t => t.demonstrations_needed())
    }

    /// [`Trainer::attach_demonstrations`].
    pub fn attach_demonstrations(
        &mut self,
        demos: &crate::imitation::Demonstrations,
    ) -> Result<(), TrainError> {
        each!(self, t => t.attach_demonstrations(demos))
    }

    /// The current policy as a controller ([`Trainer::controller`]).
    pub fn controller(&self) -> AnyController {
        map_each!(self, t => t.controller())
    }
}

/// [`PolicyController`]s.
pub struct Controllers;

impl PerPolicy for Controllers {
    type Of<P: BuildPolicy> = PolicyController<P>;
}

/// The controller of a trained policy of any kind.
pub type AnyController = AnyPolicy<Controllers>;

impl AnyController {
    /// The policy of a checkpoint folder, of the kind its `state.json` names
    /// ([`PolicyController::load`]).
    pub fn load(
        dir: &Path,
        obs_dim: usize,
        act_dim: usize,
        device: Device,
    ) -> Result<Self, TrainError> {
        let state = read_state(dir)?;
        Ok(for_kind!(state.config.policy.kind, P => {
            PolicyController::<P>::from_checkpoint(dir, state, obs_dim, act_dim, device)?
        }))
    }

    pub fn with_name(self, name: impl Into<String>) -> Self {
        let name = name.into();
        map_each!(self, c => c.with_name(name))
    }

    pub fn with_actions(self, mode: ActionMode) -> Self {
        map_each!(self, c => c.with_actions(mode))
    }

    /// Adds `prior` to every action ([`PolicyController::with_prior`]).
    pub fn with_prior(self, prior: ActionPrior) -> Self {
        map_each!(self, c => c.with_prior(prior))
    }

    /// The action for one raw observation ([`PolicyController::act`]).
    pub fn act(&mut self, observation: &[f32]) -> Vec<f32> {
        each!(self, c => c.act(observation))
    }

    /// Call at the start of every episode.
    pub fn reset(&mut self) {
        each!(self, c => c.reset())
    }

    /// The policy's arithmetic as data ([`PolicyController::host`]).
    pub fn host(&self) -> HostView<'_> {
        each!(self, c => c.host())
    }
}

impl Controller for AnyController {
    fn name(&self) -> String {
        each!(self, c => Controller::name(c))
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        each!(self, c => Controller::reset(c, brief))
    }

    fn act(&mut self, percept: &Percept) -> BodyTwist {
        each!(self, c => Controller::act(c, percept))
    }
}
