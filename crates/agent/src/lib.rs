//! Learned navigation for omninav: clipped PPO with GAE on burn.
//!
//! This crate owns:
//! - the actor-critics ([`policy`]): separate actor and critic MLPs (the paper's PPO)
//!   and one shared GRU feeding actor and critic heads (PPO-GRU), and the same with an
//!   LSTM (PPO-LSTM, ours), all with a Gaussian policy of state-independent log-σ;
//! - the training engine that runs them on flat parameter vectors ([`host`]);
//! - rollouts from a [`omninav_env::VecEnv`], GAE that bootstraps truncated episodes
//!   ([`gae`]), the PPO update in the paper's order ([`ppo`]), observation
//!   normalisation and reward scaling ([`normalize`]), and the update's burn reference
//!   that the engine is tested against ([`reference`]);
//! - the training loop with metrics and exact resume ([`train`]), and the checkpoint
//!   folder it writes and the controller reads ([`checkpoint`]);
//! - a trained policy as a controller, its mean action or a seeded sample ([`controller`]);
//! - the choice of actor-critic at run time, from a config or a checkpoint
//!   ([`any_policy`]);
//! - configuration with Table 4's defaults ([`config`]) and the backend choice
//!   ([`backend`]); small diagnostic tasks ([`tasks`]);
//! - the fixed controller a residual policy's action is added to ([`prior`], issue 31);
//! - behaviour cloning of a teacher's demonstrations before PPO ([`imitation`], issue
//!   31): the format, the loss and its loop; never the teacher, which the runner drives.
//!
//! Architecture invariant: the agent sees the environment only through the `Env`
//! trait; it knows nothing of geometry, LiDAR or rewards' terms (the action prior reads
//! the goal features' place in the observation, nothing more). It never names a burn
//! backend outside [`backend`].

pub mod any_policy;
pub mod backend;
pub mod checkpoint;
pub mod config;
pub mod controller;
pub mod gae;
pub mod host;
pub mod imitation;
pub mod normalize;
pub mod policy;
pub mod ppo;
pub mod prior;
pub mod reference;
pub mod tasks;
pub mod train;

pub use any_policy::{AnyController, AnyPolicy, AnyTrainer};
pub use backend::Backend;
pub use checkpoint::{CheckpointState, TrainError, read_state};
pub use config::{Activation, PolicyConfig, PolicyKind, PpoConfig, TrainConfig};
pub use controller::{ActionMode, HostView, PolicyController};
pub use imitation::{CloneEpoch, Demonstrations, ImitationConfig, NearMovers};
pub use policy::{ActorCritic, BuildPolicy, GruActorCritic, LstmActorCritic, MlpActorCritic};
pub use prior::ActionPrior;
pub use train::{EpisodeOutcome, Trainer, UpdateMetrics};
