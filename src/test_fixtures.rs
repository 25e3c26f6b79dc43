//! Small meshes shared by the unit tests (test builds only): one home for the fixtures that
//! several modules' tests build by hand.

use crate::mesh::{Surface, TetMesh};

/// The corner tet `(0, e_x, e_y, e_z)`, positively oriented.
pub(crate) fn unit_tet() -> TetMesh {
    TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        tets: vec![[0, 1, 2, 3]],
        labels: None,
    }
}

/// The corner tet and the tet `(1, 2, 3, (1, 1, 1))` across its face `(1, 2, 3)`, both
/// positively oriented.
pub(crate) fn two_tets() -> TetMesh {
    let mut m = unit_tet();
    m.positions.push([1.0, 1.0, 1.0]);
    m.tets.push([1, 2, 3, 4]);
    m
}

/// The boundary of the box `[0, 2]³`: 8 corners (bit 0 = x, bit 1 = y, bit 2 = z) and 12
/// outward triangles.
pub(crate) fn cube_surface() -> Surface {
    let positions = (0..8)
        .map(|i| {
            [
                (i & 1) as f64 * 2.0,
                ((i >> 1) & 1) as f64 * 2.0,
                ((i >> 2) & 1) as f64 * 2.0,
            ]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut triangles = Vec::new();
    for q in quads {
        triangles.push([q[0], q[1], q[2]]);
        triangles.push([q[0], q[2], q[3]]);
    }
    Surface {
        positions,
        triangles,
    }
}
