//! The pipeline as one library call per stage group, shared by every CLI command.
//!
//! [`prepare`] turns whatever the user gave (a surface or a tet mesh) into a validated,
//! positively oriented [`TetMesh`] whose boundary vertices keep the input's ids: a surface is
//! validated (an inside-out one is flipped, with a warning) and tetrahedralized with its
//! boundary preserved; a tet mesh is validated (an all-negative one is reoriented, with a
//! warning) and never renumbered.
//!
//! Cost: validation O(n log n); tetrahedralization as TetGen (roughly O(n log n) in the
//! output size).

use crate::error::Result;
use crate::io::Input;
use crate::mesh::validate::{self, SurfaceReport, TetReport};
use crate::mesh::{Surface, TetMesh};
use crate::tetrahedralize;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What the user's file held.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    Surface,
    TetMesh,
}

/// A validated tet mesh ready for the later stages, and what was learnt on the way.
#[derive(Clone, Debug)]
pub struct Prepared {
    pub kind: InputKind,
    /// The input surface (validated, outward) when the input was a surface.
    pub surface: Option<Surface>,
    pub surface_report: Option<SurfaceReport>,
    pub mesh: TetMesh,
    pub tet_report: TetReport,
    /// Number of vertices of the input file (surface or tet mesh); the mesh keeps them as
    /// its first vertices, in order.
    pub input_vertices: usize,
    pub warnings: Vec<String>,
    /// Seconds spent validating and tetrahedralizing.
    pub seconds_validate: f64,
    pub seconds_tetrahedralize: f64,
}

/// Validate the input and, for a surface, tetrahedralize it (see the module doc).
pub fn prepare(input: Input, tet_options: &tetrahedralize::Options) -> Result<Prepared> {
    let t0 = Instant::now();
    match input {
        Input::Surface(mut s) => {
            let report = validate::surface(&mut s)?;
            let mut warnings = report.warnings.clone();
            let seconds_validate = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let mut mesh = tetrahedralize::tetrahedralize(&s, tet_options)?;
            let seconds_tetrahedralize = t1.elapsed().as_secs_f64();
            let t2 = Instant::now();
            let tet_report = validate::tet_mesh_with(
                &mut mesh,
                &validate::TetOptions {
                    // The boundary is the validated input surface, already checked.
                    boundary_self_intersection: false,
                },
            )?;
            warnings.extend(tet_report.warnings.iter().cloned());
            Ok(Prepared {
                kind: InputKind::Surface,
                input_vertices: s.positions.len(),
                surface: Some(s),
                surface_report: Some(report),
                mesh,
                tet_report,
                warnings,
                seconds_validate: seconds_validate + t2.elapsed().as_secs_f64(),
                seconds_tetrahedralize,
            })
        }
        Input::Tets(mut mesh) => {
            let tet_report = validate::tet_mesh(&mut mesh)?;
            Ok(Prepared {
                kind: InputKind::TetMesh,
                input_vertices: mesh.positions.len(),
                surface: None,
                surface_report: None,
                warnings: tet_report.warnings.clone(),
                mesh,
                tet_report,
                seconds_validate: t0.elapsed().as_secs_f64(),
                seconds_tetrahedralize: 0.0,
            })
        }
    }
}
