//! Geometry kernels: exact predicates (the one room where signs are decided), the
//! bounding-volume hierarchy, and the exact tests built from them (segment contacts, point
//! location).

pub mod bvh;
pub mod locate;
pub mod predicates;
pub mod segment;
pub mod tritri;
