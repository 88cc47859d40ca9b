//! The map: an axis-aligned rectangle whose edges are walls.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned map; its edges are walls.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub min: Vec2,
    pub max: Vec2,
}

impl Bounds {
    /// A `width × height` map centred on the origin.
    pub fn centred(width: f32, height: f32) -> Self {
        let h = Vec2::new(width, height) / 2.0;
        Self { min: -h, max: h }
    }

    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    pub fn diagonal(&self) -> f32 {
        self.size().length()
    }

    /// Whether `p` lies at least `margin` inside every wall.
    pub fn contains(&self, p: Vec2, margin: f32) -> bool {
        p.x >= self.min.x + margin
            && p.x <= self.max.x - margin
            && p.y >= self.min.y + margin
            && p.y <= self.max.y - margin
    }
}
