//! The last k observations as one: a cheap memory for a feed-forward policy (issue 16's
//! frame-stack baseline), the way Gymnasium's `FrameStackObservation` does it (oldest
//! first; an episode starts with its first observation repeated).
//!
//! [`FrameHistory`] is the stack itself, which a trained policy keeps while it acts;
//! [`FrameStack`] wraps an environment in one for training.

use crate::interface::{Env, EnvError, Snapshot, Step};
use serde::{Deserialize, Serialize};

/// The last `k` observations of `dim` values, oldest first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameHistory {
    k: usize,
    dim: usize,
    frames: Vec<f32>,
}

impl FrameHistory {
    /// An empty stack of `k ≥ 1` frames; fill it with [`FrameHistory::reset`].
    pub fn new(k: usize, dim: usize) -> Self {
        Self {
            k: k.max(1),
            dim,
            frames: Vec::new(),
        }
    }

    pub fn k(&self) -> usize {
        self.k
    }

    /// Starts an episode: every slot holds its first observation.
    pub fn reset(&mut self, first: &[f32]) {
        self.dim = first.len();
        self.frames.clear();
        for _ in 0..self.k {
            self.frames.extend_from_slice(first);
        }
    }

    /// Appends the newest observation, dropping the oldest.
    pub fn push(&mut self, observation: &[f32]) {
        if self.frames.len() != self.k * observation.len() {
            self.reset(observation);
            return;
        }
        self.frames.copy_within(self.dim.., 0);
        let start = self.frames.len() - self.dim;
        self.frames[start..].copy_from_slice(observation);
    }

    /// The `k · dim` values, oldest frame first.
    pub fn stacked(&self) -> &[f32] {
        &self.frames
    }
}

/// An environment whose observation is the last `k` of its inner environment's.
pub struct FrameStack<E> {
    inner: E,
    history: FrameHistory,
}

impl<E: Env> FrameStack<E> {
    pub fn new(inner: E, k: usize) -> Self {
        let dim = inner.observation_dim();
        Self {
            inner,
            history: FrameHistory::new(k, dim),
        }
    }

    pub fn inner(&self) -> &E {
        &self.inner
    }
}

impl<E: Env> Env for FrameStack<E> {
    type Info = E::Info;

    fn observation_dim(&self) -> usize {
        self.inner.observation_dim() * self.history.k()
    }

    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f32>, Self::Info), EnvError> {
        let (obs, info) = self.inner.reset(seed)?;
        self.history.reset(&obs);
        Ok((self.history.stacked().to_vec(), info))
    }

    fn step(&mut self, action: &[f32]) -> Result<Step<Self::Info>, EnvError> {
        let s = self.inner.step(action)?;
        self.history.push(&s.observation);
        Ok(Step {
            observation: self.history.stacked().to_vec(),
            ..s
        })
    }
}

/// A [`FrameStack`]'s saved state: the inner environment's and the frames.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FrameStackState<S> {
    pub inner: S,
    pub history: FrameHistory,
}

impl<E: Env + Snapshot> Snapshot for FrameStack<E> {
    type State = FrameStackState<E::State>;

    fn snapshot(&self) -> Self::State {
        FrameStackState {
            inner: self.inner.snapshot(),
            history: self.history.clone(),
        }
    }

    fn restore(&mut self, state: Self::State) -> Result<(), EnvError> {
        self.inner.restore(state.inner)?;
        self.history = state.history;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oldest_first_and_the_first_frame_repeated() {
        let mut h = FrameHistory::new(3, 2);
        h.reset(&[1.0, 2.0]);
        assert_eq!(h.stacked(), [1.0, 2.0, 1.0, 2.0, 1.0, 2.0]);
        h.push(&[3.0, 4.0]);
        assert_eq!(h.stacked(), [1.0, 2.0, 1.0, 2.0, 3.0, 4.0]);
        h.push(&[5.0, 6.0]);
        h.push(&[7.0, 8.0]);
        assert_eq!(h.stacked(), [3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let mut one = FrameHistory::new(1, 2);
        one.reset(&[1.0, 2.0]);
        one.push(&[3.0, 4.0]);
        assert_eq!(one.stacked(), [3.0, 4.0]);
    }
}
