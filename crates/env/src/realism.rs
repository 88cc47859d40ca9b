//! Realism filters between the commanded and the actual body velocity (§4.5.1,
//! Eq. 20–26): first-order inertia lag, Coulomb friction limit `μg` on translational
//! acceleration, and slip noise that grows with how far the demand exceeds grip.

use crate::validate::{ConfigError, require_non_negative, require_positive};
use omninav_kinematics::BodyTwist;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How the first-order lag of Eq. 20 is discretised over one control period.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LagModel {
    /// `a_des = (v_cmd − v_act)·(1 − e^{−dt/τ})/dt`: the mean acceleration of the exact
    /// first-order response over the step. Stable for every τ, including τ < dt (E4a
    /// sweeps τ down to 0.05 s with dt = 0.1 s). Our decision.
    Exact,
    /// `a_des = (v_cmd − v_act)/τ`, the literal Euler reading of Eq. 20 and 24. It
    /// overshoots when τ < dt.
    Euler,
}

/// Realism parameters. Off by default (ideal kinematics, `v_act = v_cmd`); when on,
/// the nominal physics are our decision (SPEC §6): τ 0.1 s, μ 0.7, σ 0.3.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealismConfig {
    pub enabled: bool,
    /// τ_v, linear time constant (s).
    pub tau_linear: f32,
    /// τ_ω, angular time constant (s).
    pub tau_angular: f32,
    /// μ, tyre–ground friction coefficient.
    pub mu: f32,
    /// g (m/s²).
    pub gravity: f32,
    /// σ of the slip noise on (v_x, v_y, v_ω) at full slip, in m/s and rad/s.
    pub slip_sigma: [f32; 3],
    pub lag: LagModel,
    /// Physics randomisation: when given, each episode draws one τ uniformly from
    /// `(low, high)` for both `tau_linear` and `tau_angular` (as E4a sweeps them) and
    /// `mu` from `mu_range`, from a stream of the episode's seed (see
    /// [`RealismConfig::for_episode`]). Left out of the serialised form when absent, so
    /// configs written before read and write as they did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_range: Option<(f32, f32)>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu_range: Option<(f32, f32)>,
}

impl Default for RealismConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            tau_linear: 0.1,
            tau_angular: 0.1,
            mu: 0.7,
            gravity: 9.81,
            slip_sigma: [0.3, 0.3, 0.3],
            lag: LagModel::Exact,
            tau_range: None,
            mu_range: None,
        }
    }
}

/// What the filter did in one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealismStep {
    pub velocity: BodyTwist,
    /// Slip intensity `S ∈ [0, 1)` of Eq. 23.
    pub slip: f32,
    /// Whether the friction limit cut the translational acceleration.
    pub friction_limited: bool,
}

impl RealismConfig {
    pub(crate) fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        require_positive(file, "tau_linear", self.tau_linear)?;
        require_positive(file, "tau_angular", self.tau_angular)?;
        require_positive(file, "mu", self.mu)?;
        require_positive(file, "gravity", self.gravity)?;
        for (i, s) in self.slip_sigma.iter().enumerate() {
            require_non_negative(file, &format!("slip_sigma[{i}]"), *s)?;
        }
        for (field, range) in [("tau_range", self.tau_range), ("mu_range", self.mu_range)] {
            let Some((lo, hi)) = range else { continue };
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo) {
                return Err(ConfigError::invalid(
                    file,
                    field,
                    format!("needs 0 < low <= high, both finite, got ({lo}, {hi})"),
                ));
            }
            // A range with the filters off would be drawn and never used: say so rather
            // than train on ideal kinematics believing the physics random.
            if !self.enabled {
                return Err(ConfigError::invalid(
                    file,
                    field,
                    "randomises the realism filters, which are off: set `enabled: true`",
                ));
            }
        }
        Ok(())
    }

    /// The physics of the episode whose physics stream is seeded with `seed`: this
    /// config with τ and μ drawn from their ranges, or this config unchanged (no draw)
    /// where it has none.
    pub fn for_episode(&self, seed: u64) -> RealismConfig {
        if self.tau_range.is_none() && self.mu_range.is_none() {
            return *self;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut draw = |(lo, hi): (f32, f32)| {
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            }
        };
        let mut c = *self;
        if let Some(r) = self.tau_range {
            let tau = draw(r);
            c.tau_linear = tau;
            c.tau_angular = tau;
        }
        if let Some(r) = self.mu_range {
            c.mu = draw(r);
        }
        c
    }

    /// `a_max = μ·g` (Eq. 21).
    pub fn max_acceleration(&self) -> f32 {
        self.mu * self.gravity
    }

    fn lag_rate(&self, tau: f32, dt: f32) -> f32 {
        match self.lag {
            LagModel::Exact => (1.0 - (-dt / tau).exp()) / dt,
            LagModel::Euler => 1.0 / tau,
        }
    }

    /// The actual velocity after one control period of `dt` seconds from `v_act`
    /// under command `v_cmd`. With the filter off, the command is executed exactly.
    pub fn apply(
        &self,
        v_act: BodyTwist,
        v_cmd: BodyTwist,
        dt: f32,
        rng: &mut impl Rng,
    ) -> RealismStep {
        if !self.enabled {
            return RealismStep {
                velocity: v_cmd,
                slip: 0.0,
                friction_limited: false,
            };
        }
        // Eq. 20: desired acceleration of the first-order lag.
        let k_lin = self.lag_rate(self.tau_linear, dt);
        let k_ang = self.lag_rate(self.tau_angular, dt);
        let a_des = glam::Vec2::new(v_cmd.vx - v_act.vx, v_cmd.vy - v_act.vy) * k_lin;
        let alpha = (v_cmd.omega - v_act.omega) * k_ang;
        // Eq. 21–22: translational acceleration cut to μg keeping its direction.
        let a_max = self.max_acceleration();
        let norm = a_des.length();
        let (a_act, friction_limited) = if norm > a_max {
            (a_des * (a_max / norm), true)
        } else {
            (a_des, false)
        };
        // Eq. 23: slip intensity.
        let slip = if norm > a_max {
            1.0 - a_max / norm
        } else {
            0.0
        };
        // Eq. 24–26: ξ ~ N(0, diag(σ²)·S).
        let mut noise = [0.0f32; 3];
        if slip > 0.0 {
            let scale = slip.sqrt();
            for (n, s) in noise.iter_mut().zip(self.slip_sigma) {
                let z: f32 = StandardNormal.sample(rng);
                *n = z * s * scale;
            }
        }
        RealismStep {
            velocity: BodyTwist::new(
                v_act.vx + a_act.x * dt + noise[0],
                v_act.vy + a_act.y * dt + noise[1],
                v_act.omega + alpha * dt + noise[2],
            ),
            slip,
            friction_limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn off_means_ideal_kinematics() {
        let c = RealismConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let cmd = BodyTwist::new(2.0, -1.0, 0.5);
        assert_eq!(c.apply(BodyTwist::ZERO, cmd, 0.1, &mut rng).velocity, cmd);
    }

    #[test]
    fn exact_lag_follows_the_first_order_response() {
        let c = RealismConfig {
            enabled: true,
            mu: 100.0, // grip never limits
            ..Default::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let cmd = BodyTwist::new(1.0, 0.0, 1.0);
        let mut v = BodyTwist::ZERO;
        for k in 1..=10 {
            v = c.apply(v, cmd, 0.1, &mut rng).velocity;
            let expect = 1.0 - (-(k as f32) * 0.1 / 0.1).exp();
            assert!(
                (v.vx - expect).abs() < 1e-5,
                "step {k}: {} vs {expect}",
                v.vx
            );
            assert!((v.omega - expect).abs() < 1e-5);
        }
    }

    #[test]
    fn euler_lag_overshoots_below_dt() {
        let c = RealismConfig {
            enabled: true,
            mu: 100.0,
            tau_linear: 0.05,
            lag: LagModel::Euler,
            ..Default::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let v = c.apply(
            BodyTwist::ZERO,
            BodyTwist::new(1.0, 0.0, 0.0),
            0.1,
            &mut rng,
        );
        assert!((v.velocity.vx - 2.0).abs() < 1e-6);
    }

    #[test]
    fn a_range_is_written_some_low_high() {
        // The loader unwraps newtype variants, `Some` among them: `Some((0.05, 0.45))`
        // would be read as a tuple in the first place.
        let text = "(enabled: true, tau_range: Some(0.05, 0.45), mu_range: Some(0.2, 0.9))";
        let c: RealismConfig = crate::config::parse_ron(text, Path::new("r.ron")).unwrap();
        assert_eq!(
            (c.tau_range, c.mu_range),
            (Some((0.05, 0.45)), Some((0.2, 0.9)))
        );
    }

    fn random() -> RealismConfig {
        RealismConfig {
            enabled: true,
            tau_range: Some((0.05, 0.45)),
            mu_range: Some((0.2, 0.9)),
            ..Default::default()
        }
    }

    #[test]
    fn physics_draws_lie_in_range_and_follow_the_seed() {
        let c = random();
        let (mut taus, mut mus) = (vec![], vec![]);
        for seed in 0..500 {
            let e = c.for_episode(seed);
            assert_eq!(e, c.for_episode(seed));
            assert_eq!(e.tau_linear, e.tau_angular);
            assert!((0.05..=0.45).contains(&e.tau_linear), "{}", e.tau_linear);
            assert!((0.2..=0.9).contains(&e.mu), "{}", e.mu);
            assert_eq!(e.slip_sigma, c.slip_sigma);
            taus.push(e.tau_linear);
            mus.push(e.mu);
        }
        // Spread over the range, not stuck at an end.
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        assert!((mean(&taus) - 0.25).abs() < 0.03 && (mean(&mus) - 0.55).abs() < 0.05);
        assert_ne!(c.for_episode(1), c.for_episode(2));
    }

    #[test]
    fn without_ranges_the_episode_physics_are_the_config() {
        let c = RealismConfig {
            enabled: true,
            tau_linear: 0.2,
            ..Default::default()
        };
        assert_eq!(c.for_episode(9), c);
        let only_mu = RealismConfig {
            mu_range: Some((0.3, 0.3)),
            ..c
        };
        let e = only_mu.for_episode(9);
        assert_eq!((e.mu, e.tau_linear, e.tau_angular), (0.3, 0.2, 0.1));
    }

    #[test]
    fn bad_ranges_name_the_field() {
        let field = |c: RealismConfig| match c.validate(Path::new("r.ron")) {
            Err(ConfigError::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        random().validate(Path::new("r.ron")).unwrap();
        assert_eq!(
            field(RealismConfig {
                tau_range: Some((0.0, 0.4)),
                ..random()
            }),
            "tau_range"
        );
        assert_eq!(
            field(RealismConfig {
                mu_range: Some((0.9, 0.2)),
                ..random()
            }),
            "mu_range"
        );
        assert_eq!(
            field(RealismConfig {
                mu_range: Some((0.2, f32::INFINITY)),
                ..random()
            }),
            "mu_range"
        );
        assert_eq!(
            field(RealismConfig {
                enabled: false,
                ..random()
            }),
            "tau_range"
        );
    }
}
