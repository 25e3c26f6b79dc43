//! Validation of surfaces and tet meshes (placeholder: index checks only; full validation is
//! being built under issue 2).

use super::TetMesh;
use crate::error::{Error, Result};

/// Every tet index is in range.
pub fn check_tet_indices(mesh: &TetMesh) -> Result<()> {
    let n = mesh.positions.len();
    for (t, tet) in mesh.tets.iter().enumerate() {
        for &v in tet {
            if v as usize >= n {
                return Err(Error::invalid(
                    "tet mesh",
                    format!("tet {t} references vertex {v}, but there are only {n} vertices"),
                ));
            }
        }
    }
    Ok(())
}
