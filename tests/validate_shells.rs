//! Several shells in one surface: disjoint solids, cavities, solids inside cavities, and
//! wrongly oriented or touching shells; small hand-made broken inputs.

use stardec::mesh::validate;
use stardec::shapes::voxel_union;
use stardec::Surface;

/// Union of surfaces as one triangle soup (ids offset); `flip[i]` reverses surface i.
fn merge(parts: &[(Surface, bool)]) -> Surface {
    let mut out = Surface::default();
    for (s, flip) in parts {
        let off = out.positions.len() as u32;
        out.positions.extend_from_slice(&s.positions);
        for t in &s.triangles {
            let t = t.map(|v| v + off);
            out.triangles
                .push(if *flip { [t[0], t[2], t[1]] } else { t });
        }
    }
    out
}

fn cube(lo: i32, hi: i32, sub: u32) -> Surface {
    voxel_union(&[[[lo, lo, lo], [hi, hi, hi]]], sub)
}

#[test]
fn disjoint_solids_are_separate_components() {
    let a = cube(0, 1, 2);
    let b = voxel_union(&[[[3, 0, 0], [5, 1, 1]]], 2);
    let mut s = merge(&[(a, false), (b, false)]);
    let r = validate::surface(&mut s).unwrap();
    assert_eq!((r.shells.len(), r.solids, r.cavities), (2, 2, 0));
    assert!(r.shells.iter().all(|sh| sh.depth == 0 && sh.volume > 0.0));
    assert!((r.volume - 3.0).abs() < 1e-12);
    #[cfg(feature = "tetgen")]
    {
        let mut m = stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).unwrap();
        assert!((m.volume() - 3.0).abs() < 1e-9);
        let t = validate::tet_mesh(&mut m).unwrap();
        assert_eq!(t.boundary_shells, 2);
    }
}

#[test]
fn cavity_is_accepted_and_meshed_empty() {
    let mut s = merge(&[(cube(0, 3, 1), false), (cube(1, 2, 2), true)]);
    let r = validate::surface(&mut s).unwrap();
    assert_eq!((r.shells.len(), r.solids, r.cavities), (2, 1, 1));
    assert_eq!(r.shells[1].depth, 1);
    assert!(r.shells[1].cavity && r.shells[1].volume < 0.0);
    assert!((r.volume - 26.0).abs() < 1e-12, "{}", r.volume);
    assert!(!r.flipped && r.warnings.is_empty());
    #[cfg(feature = "tetgen")]
    {
        let mut m = stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).unwrap();
        assert!((m.volume() - 26.0).abs() < 1e-9, "{}", m.volume());
        let t = validate::tet_mesh(&mut m).unwrap();
        assert_eq!(t.boundary_shells, 2);
        assert_eq!(t.boundary_triangles, s.triangles.len());
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
        // No tet has its centroid inside the cavity (1, 2)³.
        for i in 0..m.tets.len() {
            let c = m.corners(i);
            let g: Vec<f64> = (0..3)
                .map(|k| (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4.0)
                .collect();
            assert!(
                !g.iter().all(|&x| x > 1.0 && x < 2.0),
                "tet {i} in the cavity"
            );
        }
    }
}

#[test]
fn solid_inside_a_cavity() {
    let mut s = merge(&[
        (cube(0, 5, 1), false),
        (cube(1, 4, 1), true),
        (cube(2, 3, 2), false),
    ]);
    let r = validate::surface(&mut s).unwrap();
    let depths: Vec<u32> = r.shells.iter().map(|sh| sh.depth).collect();
    assert_eq!(depths, vec![0, 1, 2]);
    assert_eq!((r.solids, r.cavities), (2, 1));
    assert!((r.volume - 99.0).abs() < 1e-12);
    #[cfg(feature = "tetgen")]
    {
        let m = stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).unwrap();
        assert!((m.volume() - 99.0).abs() < 1e-9, "{}", m.volume());
    }
    // The whole nest inside-out: flipped with a warning.
    let mut inv = s.clone();
    inv.flip();
    let r = validate::surface(&mut inv).unwrap();
    assert!(
        r.flipped && r.warnings[0].contains("all 3 shells"),
        "{:?}",
        r.warnings
    );
    assert_eq!(inv, s);
}

#[test]
fn wrongly_oriented_cavity_or_solid_is_an_error() {
    // Cavity facing outward.
    let mut s = merge(&[(cube(0, 3, 1), false), (cube(1, 2, 1), false)]);
    let e = validate::surface(&mut s).unwrap_err().to_string();
    assert!(
        e.contains("boundary of a cavity") && e.contains("faces outward"),
        "{e}"
    );
    // Outer shell inward, cavity correct (inward).
    let mut s = merge(&[(cube(0, 3, 1), true), (cube(1, 2, 1), true)]);
    let e = validate::surface(&mut s).unwrap_err().to_string();
    assert!(
        e.contains("outer boundary") && e.contains("faces inward"),
        "{e}"
    );
    // Two disjoint solids, one inside-out.
    let mut s = merge(&[(cube(0, 1, 1), false), (cube(2, 3, 1), true)]);
    let e = validate::surface(&mut s).unwrap_err().to_string();
    assert!(e.contains("containing triangle 12"), "{e}");
}

#[test]
fn touching_shells_intersect() {
    // Two unit cubes sharing the face x = 1 geometrically (distinct vertex ids).
    let a = cube(0, 1, 1);
    let b = voxel_union(&[[[1, 0, 0], [2, 1, 1]]], 1);
    let mut s = merge(&[(a, false), (b, false)]);
    let e = validate::surface(&mut s).unwrap_err().to_string();
    assert!(e.contains("surface intersects itself: triangles"), "{e}");
}

#[test]
fn pinched_vertex_is_not_manifold() {
    // Two tetrahedra sharing only vertex 0, on opposite sides of it.
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, -1.0],
    ];
    let mut triangles = Vec::new();
    for t in [[0u32, 1, 2, 3], [0, 4, 6, 5]] {
        for f in stardec::mesh::TET_FACES {
            triangles.push([t[f[0]], t[f[1]], t[f[2]]]);
        }
    }
    let mut s = Surface {
        positions: p,
        triangles,
    };
    let e = validate::surface(&mut s).unwrap_err().to_string();
    assert!(e.contains("vertex 0 is not manifold"), "{e}");
}

#[test]
fn folded_neighbours_and_coplanar_overlap() {
    // An octahedron, then with one apex pushed below the base plane. Straight down, the
    // surface stays embedded (it bounds the region between two pyramids, facing inward, so
    // it is flipped); pushed sideways, the moved faces pass through the lower pyramid.
    let mut p = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let tris = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    let mut ok = Surface {
        positions: p.clone(),
        triangles: tris.clone(),
    };
    let r = validate::surface(&mut ok).unwrap();
    assert!((r.volume - 4.0 / 3.0).abs() < 1e-15 && !r.flipped);
    let mut down = ok.clone();
    down.positions[4] = [0.1, 0.1, -2.0];
    let r = validate::surface(&mut down).unwrap();
    assert!(r.flipped && (r.volume - 2.0 / 3.0).abs() < 1e-15);
    p[4] = [1.5, 0.0, -0.5];
    let mut bad = Surface {
        positions: p,
        triangles: tris,
    };
    let e = validate::surface(&mut bad).unwrap_err().to_string();
    assert!(e.contains("surface intersects itself"), "{e}");
}
