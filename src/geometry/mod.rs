//! Geometry kernels: exact predicates (the one room where signs are decided), the
//! bounding-volume hierarchy, and the exact tests built from them.

pub mod bvh;
pub mod predicates;
pub mod tritri;
