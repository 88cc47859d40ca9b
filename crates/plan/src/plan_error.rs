//! Why a grid planner found no path: shared by the paper's A* and the fine-grid global
//! planner, which sits below it (A* plans on it when `fine` is set).

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlanError {
    #[error("no path from cell {from:?} to cell {to:?}")]
    NoPath {
        from: (usize, usize),
        to: (usize, usize),
    },
    #[error("{what} at ({x:.2}, {y:.2}) lies outside the grid")]
    OutsideGrid { what: &'static str, x: f32, y: f32 },
    #[error("the goal cell {0:?} is blocked (inside an inflated obstacle)")]
    GoalBlocked((usize, usize)),
}
