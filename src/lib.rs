//! # stardec — exact guarding, certified star decomposition and bijective ball maps of solids
//!
//! The pipeline (see `DESIGN.md` of the team) is a sequence of plain functions over plain data:
//!
//! ```text
//!  input file ──► io ──► Surface | TetMesh ──► validate ──► tetrahedralize (surfaces)
//!      ──► skeleton ──► candidates ──► visibility (exact) ──► guard ──► decompose ──► param
//!      ──► report (result.json, parts.mesh, parts.vtu, param/, report.html, preview.png)
//! ```
//!
//! Every geometric decision goes through [`geometry::predicates`] (exact adaptive predicates).

#![allow(clippy::needless_range_loop)]

pub mod batch;
pub mod check;
pub mod decompose;
pub mod error;
pub mod geometry;
pub mod guard;
pub mod io;
pub mod kernel;
pub mod lp;
pub mod math;
pub mod memory;
pub mod mesh;
pub mod output;
pub mod param;
pub mod pipeline;
pub mod progress;
pub mod report;
pub mod result;
pub mod shapes;
pub mod skeleton;
#[cfg(test)]
pub(crate) mod test_fixtures;
pub mod tetrahedralize;
pub mod visibility;

pub use error::{Error, Result};
pub use mesh::{Point, Surface, TetMesh};
