//! Shared oracles of the fuzz targets: what every reader promises about a mesh it accepts
//! (finite coordinates, indices in range, one label per tet), checked independently of the
//! readers, and the tiny-mesh builders of the validation targets.

use stardec::{Surface, TetMesh};

/// A surface accepted by a reader: finite coordinates, triangle indices in range.
pub fn check_surface(s: &Surface) {
    let n = s.positions.len();
    assert!(s.positions.iter().flatten().all(|c| c.is_finite()));
    assert!(s.triangles.iter().flatten().all(|&v| (v as usize) < n));
}

/// A tet mesh accepted by a reader: finite coordinates, indices in range, at least one tet,
/// one label per tet when labels are present.
pub fn check_tets(m: &TetMesh) {
    let n = m.positions.len();
    assert!(!m.tets.is_empty());
    assert!(m.positions.iter().flatten().all(|c| c.is_finite()));
    assert!(m.tets.iter().flatten().all(|&v| (v as usize) < n));
    if let Some(l) = &m.labels {
        assert_eq!(l.len(), m.tets.len());
    }
}

/// Vertices on the integer grid {0..side}^3 from the bytes (3 per vertex), so that
/// coincident, collinear and coplanar configurations are common.
fn grid_points(bytes: &[u8], count: usize, side: u8) -> Vec<[f64; 3]> {
    (0..count)
        .map(|i| {
            let c = |k: usize| (bytes.get(3 * i + k).copied().unwrap_or(0) % (side + 1)) as f64;
            [c(0), c(1), c(2)]
        })
        .collect()
}

/// A tiny surface from fuzz bytes: byte 0 picks 4..=11 vertices on a 0..=3 grid, the next
/// 3 per vertex their coordinates, then 3 bytes per triangle (indices modulo the vertex
/// count; at most 24 triangles).
pub fn grid_surface(data: &[u8]) -> Option<Surface> {
    let (&head, rest) = data.split_first()?;
    let nv = 4 + (head % 8) as usize;
    let side = if head & 0x80 != 0 { 2 } else { 3 };
    if rest.len() < 3 * nv {
        return None;
    }
    let positions = grid_points(rest, nv, side);
    let triangles: Vec<[u32; 3]> = rest[3 * nv..]
        .chunks_exact(3)
        .take(24)
        .map(|t| [0, 1, 2].map(|k| (t[k] as usize % nv) as u32))
        .collect();
    Some(Surface {
        positions,
        triangles,
    })
}

/// A tiny tet mesh from fuzz bytes: byte 0 picks 4..=11 vertices on a 0..=2 grid, then 4
/// bytes per tet (indices modulo the vertex count; at most 16 tets).
pub fn grid_tets(data: &[u8]) -> Option<TetMesh> {
    let (&head, rest) = data.split_first()?;
    let nv = 4 + (head % 8) as usize;
    if rest.len() < 3 * nv {
        return None;
    }
    let positions = grid_points(rest, nv, 2);
    let tets: Vec<[u32; 4]> = rest[3 * nv..]
        .chunks_exact(4)
        .take(16)
        .map(|t| [0, 1, 2, 3].map(|k| (t[k] as usize % nv) as u32))
        .collect();
    Some(TetMesh {
        positions,
        tets,
        labels: None,
    })
}

/// Independent check of what a successful surface validation promises: every directed edge
/// appears exactly once and its reverse exactly once (closed, edge-manifold, consistently
/// oriented), no triangle repeats a vertex.
pub fn check_valid_surface(s: &Surface) {
    use std::collections::HashMap;
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &s.triangles {
        assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "{t:?}");
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
        assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
    }
}
