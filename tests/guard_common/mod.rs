//! Solids for the guard tests and the guard bench that are not built-in shapes.

use stardec::Surface;

/// A square frame as a CSG kernel writes it: the box `[0,3]²×[0,1]` minus the box
/// `[1,2]²×[0,1]`, 16 vertices, each flat face split into as few triangles as it takes (the
/// top and bottom rings 8 long triangles each, every wall 2) — not the voxel construction of
/// `shapes::square_frame`. 2 guards (one in each of two opposite corner blocks).
pub fn csg_square_frame() -> Surface {
    let outer = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]];
    let inner = [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]];
    let mut positions = Vec::new();
    for ring in [&outer, &inner] {
        for z in [0.0, 1.0] {
            for p in ring.iter() {
                positions.push([p[0], p[1], z]);
            }
        }
    }
    // Vertex ids: outer bottom 0..4, outer top 4..8, inner bottom 8..12, inner top 12..16.
    let (o0, o1, i0, i1) = (0u32, 4u32, 8u32, 12u32);
    let mut triangles = Vec::new();
    for a in 0..4u32 {
        let b = (a + 1) % 4;
        // Outer walls (normal away from the centre), inner walls (normal toward it).
        triangles.push([o0 + a, o0 + b, o1 + b]);
        triangles.push([o0 + a, o1 + b, o1 + a]);
        triangles.push([i0 + a, i1 + b, i0 + b]);
        triangles.push([i0 + a, i1 + a, i1 + b]);
        // Top ring (+z) and bottom ring (−z).
        triangles.push([o1 + a, o1 + b, i1 + b]);
        triangles.push([o1 + a, i1 + b, i1 + a]);
        triangles.push([o0 + a, i0 + b, o0 + b]);
        triangles.push([o0 + a, i0 + a, i0 + b]);
    }
    Surface {
        positions,
        triangles,
    }
}
