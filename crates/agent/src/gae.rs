//! Generalised advantage estimation (Eq. 16) over a `[T, N]` rollout.

/// One rollout's per-step data for GAE, time-major (`index = t·N + i`).
pub struct GaeInput<'a> {
    pub num_envs: usize,
    pub rewards: &'a [f32],
    pub values: &'a [f32],
    /// The episode reached a terminal state at this step: no bootstrap.
    pub terminated: &'a [bool],
    /// The episode was cut (step limit) at this step: bootstrap from `bootstrap`.
    pub truncated: &'a [bool],
    /// V(final observation) where `truncated`, ignored elsewhere.
    pub bootstrap: &'a [f32],
    /// V of the observation after the last step, per env.
    pub last_values: &'a [f32],
}

/// Returns `(advantages, returns)`, `returns = advantages + values`.
///
/// `δ_t = r_t + γ·V_next − V(s_t)`, `A_t = δ_t + γλ·A_{t+1}`, where across an episode
/// end the chain is cut; `V_next` is 0 after a termination, V(final obs) after a
/// truncation, V(s_{t+1}) otherwise.
pub fn compute(input: &GaeInput, gamma: f32, lambda: f32) -> (Vec<f32>, Vec<f32>) {
    let n = input.num_envs;
    let len = input.rewards.len();
    assert_eq!(len % n, 0);
    let t_max = len / n;
    let mut adv = vec![0.0f32; len];
    for i in 0..n {
        let mut next_adv = 0.0f32;
        let mut next_value = input.last_values[i];
        for t in (0..t_max).rev() {
            let k = t * n + i;
            let ended = input.terminated[k] || input.truncated[k];
            let v_next = if input.terminated[k] {
                0.0
            } else if input.truncated[k] {
                input.bootstrap[k]
            } else {
                next_value
            };
            let delta = input.rewards[k] + gamma * v_next - input.values[k];
            let carry = if ended {
                0.0
            } else {
                gamma * lambda * next_adv
            };
            adv[k] = delta + carry;
            next_adv = adv[k];
            next_value = input.values[k];
        }
    }
    let returns = adv.iter().zip(input.values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One env, five steps: a termination at t = 1 and a truncation at t = 3,
    /// γ = 0.9, λ = 0.5, worked by hand.
    #[test]
    fn hand_computed_example_with_termination_and_truncation() {
        let rewards = [1.0, 2.0, 0.5, -1.0, 3.0];
        let values = [0.5, 1.0, 2.0, 0.0, 1.5];
        let terminated = [false, true, false, false, false];
        let truncated = [false, false, false, true, false];
        let bootstrap = [0.0, 0.0, 0.0, 4.0, 0.0];
        let (g, l) = (0.9f32, 0.5f32);
        let (adv, ret) = compute(
            &GaeInput {
                num_envs: 1,
                rewards: &rewards,
                values: &values,
                terminated: &terminated,
                truncated: &truncated,
                bootstrap: &bootstrap,
                last_values: &[2.0],
            },
            g,
            l,
        );
        // t = 4: δ = 3 + 0.9·2 − 1.5 = 3.3; A = 3.3.
        // t = 3 (truncated): δ = −1 + 0.9·4 − 0 = 2.6; the chain is cut: A = 2.6.
        // t = 2: δ = 0.5 + 0.9·0 − 2 = −1.5; A = −1.5 + 0.45·2.6 = −0.33.
        // t = 1 (terminated): δ = 2 + 0 − 1 = 1; A = 1.
        // t = 0: δ = 1 + 0.9·1 − 0.5 = 1.4; A = 1.4 + 0.45·1 = 1.85.
        let want = [1.85, 1.0, -0.33, 2.6, 3.3];
        for (a, w) in adv.iter().zip(want) {
            assert!((a - w).abs() < 1e-5, "{adv:?}");
        }
        for ((r, a), v) in ret.iter().zip(adv).zip(values) {
            assert!((r - (a + v)).abs() < 1e-6);
        }
    }

    #[test]
    fn envs_are_independent_in_time_major_layout() {
        // Two envs interleaved; env 1 is env 0's data shifted by a constant reward.
        let rewards = [1.0, 2.0, 0.0, 1.0, 1.0, 2.0];
        let values = [0.1, 0.1, 0.2, 0.2, 0.3, 0.3];
        let f = [false; 6];
        let (adv, _) = compute(
            &GaeInput {
                num_envs: 2,
                rewards: &rewards,
                values: &values,
                terminated: &f,
                truncated: &f,
                bootstrap: &[0.0; 6],
                last_values: &[0.0, 0.0],
            },
            1.0,
            1.0,
        );
        // With γ = λ = 1, A_t = Σ_{k≥t} r_k − V_t.
        assert!((adv[0] - (2.0 - 0.1)).abs() < 1e-6);
        assert!((adv[1] - (5.0 - 0.1)).abs() < 1e-6);
        assert!((adv[5] - (2.0 - 0.3)).abs() < 1e-6);
    }
}
