//! Artificial potential field.

use crate::command::omni_command;
use glam::Vec2;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_kinematics::BodyTwist;
use serde::{Deserialize, Serialize};

/// APF gains. Defaults: the paper's k_att 1.0 and k_rep 60.0 (§4.3.1); the influence
/// distance 3.0 m, the clearance floor and the yaw gain are ours.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApfConfig {
    pub k_att: f32,
    pub k_rep: f32,
    /// Points farther than this (m, from the robot's circumscribed circle) do not repel.
    pub influence: f32,
    /// Smallest clearance used in the repulsion (m), to keep it finite.
    pub min_clearance: f32,
    pub yaw_gain: f32,
}

impl Default for ApfConfig {
    fn default() -> Self {
        Self {
            k_att: 1.0,
            k_rep: 60.0,
            influence: 3.0,
            min_clearance: 0.05,
            yaw_gain: 2.0,
        }
    }
}

/// Gradient descent on `U = ½·k_att·d_goal² + Σ ½·k_rep·(1/ρ − 1/ρ₀)²`: the velocity
/// command is the negative gradient, saturated by the environment. Repulsion comes
/// from the nearest hit point of each LiDAR sector, so a wall counts per direction
/// it occupies rather than per beam that hits it. No escape from local minima: that
/// failure is what E2a shows.
pub struct Apf {
    pub config: ApfConfig,
    radius: f32,
    omega_max: f32,
}

impl Apf {
    pub fn new(config: ApfConfig) -> Self {
        Self {
            config,
            radius: 0.5,
            omega_max: 2.0,
        }
    }

    /// The force (negative potential gradient) at `p`.
    pub fn force(&self, p: Vec2, goal: Vec2, obstacles: &[Vec2]) -> Vec2 {
        let c = &self.config;
        let mut f = (goal - p) * c.k_att;
        for q in obstacles {
            let away = p - *q;
            let dist = away.length();
            let rho = (dist - self.radius).max(c.min_clearance);
            if rho < c.influence && dist > 0.0 {
                let mag = c.k_rep * (1.0 / rho - 1.0 / c.influence) / (rho * rho);
                f += away / dist * mag;
            }
        }
        f
    }
}

impl Controller for Apf {
    fn name(&self) -> String {
        "APF".into()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.radius = brief.footprint.circumradius();
        self.omega_max = brief.limits.angular;
        Ok(())
    }

    fn act(&mut self, p: &Percept) -> BodyTwist {
        let pos = p.pose.position();
        // The nearest hit point in each LiDAR sector, binned by its bearing.
        let s = p.scan.sectors.len().max(1);
        let mut nearest: Vec<Option<(f32, Vec2)>> = vec![None; s];
        for q in p.scan_points {
            let local = p.pose.to_body(*q);
            let bearing = local.y.atan2(local.x) + std::f32::consts::PI;
            let sector = ((bearing / std::f32::consts::TAU * s as f32) as usize).min(s - 1);
            let d = local.length();
            if nearest[sector].is_none_or(|(best, _)| d < best) {
                nearest[sector] = Some((d, *q));
            }
        }
        let points: Vec<Vec2> = nearest.into_iter().flatten().map(|(_, q)| q).collect();
        let f = self.force(pos, p.target, &points);
        omni_command(
            &p.pose,
            f,
            p.target - pos,
            self.config.yaw_gain,
            self.omega_max,
        )
    }
}
