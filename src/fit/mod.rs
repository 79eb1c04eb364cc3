//! Fitting a skeleton that was not made for the mesh (spec §13).

pub mod distance;
pub mod grid;
pub mod interior;
pub mod medial;
