//! Validation of surfaces and tet meshes (placeholder: index checks only; full validation is
//! being built under issue 2).

use super::{Surface, TetMesh};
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

/// Every triangle index is in range.
pub fn check_surface_indices(surface: &Surface) -> Result<()> {
    let n = surface.positions.len();
    for (f, tri) in surface.triangles.iter().enumerate() {
        for &v in tri {
            if v as usize >= n {
                return Err(Error::invalid(
                    "surface",
                    format!("triangle {f} references vertex {v}, but there are only {n} vertices"),
                ));
            }
        }
    }
    Ok(())
}

/// The surface without the vertices no triangle uses, and for each old vertex id its new id
/// (or [`NONE`](super::NONE) for a dropped vertex). Indices must be in range.
pub fn compact_surface(surface: &Surface) -> (Surface, Vec<u32>) {
    let mut map = vec![super::NONE; surface.positions.len()];
    let mut positions = Vec::new();
    let mut triangles = Vec::with_capacity(surface.triangles.len());
    for t in &surface.triangles {
        let mut nt = [0u32; 3];
        for k in 0..3 {
            let v = t[k] as usize;
            if map[v] == super::NONE {
                map[v] = positions.len() as u32;
                positions.push(surface.positions[v]);
            }
            nt[k] = map[v];
        }
        triangles.push(nt);
    }
    (
        Surface {
            positions,
            triangles,
        },
        map,
    )
}
