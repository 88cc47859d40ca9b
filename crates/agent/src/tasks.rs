//! Small diagnostic tasks for the learner.

use omninav_env::{Env, EnvError, Snapshot, Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A task that needs memory: a cue of ±1 is shown only in the first observation;
/// `delay` steps later the action's first component must match it. The observation
/// also carries the step's phase, so a memoryless policy knows *when* to answer but
/// not *what*. The answer is rewarded `1 − (a − cue)²` (actions clipped to [−1, 1]);
/// other steps pay nothing. A memoryless policy's best is `a = 0`: reward 0 on
/// average. One that remembers the cue earns 1.
pub struct CueMemory {
    delay: usize,
    t: usize,
    cue: f32,
    rng: ChaCha8Rng,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CueMemoryState {
    t: usize,
    cue: f32,
    rng: ChaCha8Rng,
}

/// Info of a [`CueMemory`] step: whether this was the answer step, and its reward.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CueInfo {
    pub answered: bool,
    pub answer_reward: f32,
}

impl crate::train::EpisodeOutcome for CueInfo {
    fn success(&self) -> bool {
        self.answered && self.answer_reward > 0.75
    }
}

impl CueMemory {
    pub fn new(delay: usize) -> Self {
        Self {
            delay,
            t: 0,
            cue: 1.0,
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }

    fn obs(&self) -> Vec<f32> {
        let cue = if self.t == 0 { self.cue } else { 0.0 };
        vec![cue, self.t as f32 / self.delay as f32]
    }
}

impl Env for CueMemory {
    type Info = CueInfo;

    fn observation_dim(&self) -> usize {
        2
    }

    fn action_dim(&self) -> usize {
        1
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f32>, CueInfo), EnvError> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        self.t = 0;
        self.cue = if self.rng.random::<bool>() { 1.0 } else { -1.0 };
        Ok((self.obs(), CueInfo::default()))
    }

    fn step(&mut self, action: &[f32]) -> Result<Step<CueInfo>, EnvError> {
        if action.len() != 1 {
            return Err(EnvError::ActionSize {
                expected: 1,
                got: action.len(),
            });
        }
        if !action[0].is_finite() {
            return Err(EnvError::NonFiniteAction {
                index: 0,
                value: action[0],
            });
        }
        let answering = self.t == self.delay;
        let reward = if answering {
            1.0 - (action[0].clamp(-1.0, 1.0) - self.cue).powi(2)
        } else {
            0.0
        };
        self.t += 1;
        Ok(Step {
            observation: self.obs(),
            reward,
            terminated: answering,
            truncated: false,
            info: CueInfo {
                answered: answering,
                answer_reward: reward,
            },
        })
    }
}

impl Snapshot for CueMemory {
    type State = CueMemoryState;

    fn snapshot(&self) -> CueMemoryState {
        CueMemoryState {
            t: self.t,
            cue: self.cue,
            rng: self.rng.clone(),
        }
    }

    fn restore(&mut self, s: CueMemoryState) -> Result<(), EnvError> {
        self.t = s.t;
        self.cue = s.cue;
        self.rng = s.rng;
        Ok(())
    }
}
