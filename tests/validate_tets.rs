//! Tet-mesh validation: valid meshes (from TetGen and by hand) and broken ones, each naming
//! the element at fault.

use stardec::mesh::{validate, TetMesh, TET_FACES};

/// Two positive tets sharing face (1, 2, 3), on opposite sides of it.
fn two_tets() -> TetMesh {
    TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ],
        tets: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
        labels: None,
    }
}

fn err(m: &mut TetMesh) -> String {
    validate::tet_mesh(m).unwrap_err().to_string()
}

#[test]
fn valid_pair_and_reports() {
    let mut m = two_tets();
    let r = validate::tet_mesh(&mut m).unwrap();
    assert_eq!(
        (r.tets, r.boundary_triangles, r.boundary_vertices),
        (2, 6, 5)
    );
    assert_eq!((r.boundary_shells, r.boundary_genus.clone()), (1, vec![0]));
    assert_eq!(r.interior_vertices, 0);
    assert!(
        (r.volume - (1.0 / 6.0 + 1.0 / 3.0)).abs() < 1e-15,
        "{}",
        r.volume
    );
    assert!(r.warnings.is_empty() && !r.flipped);
}

#[test]
fn all_negative_is_flipped() {
    let mut m = two_tets();
    for t in &mut m.tets {
        t.swap(0, 1);
    }
    let r = validate::tet_mesh(&mut m).unwrap();
    assert!(r.flipped && r.warnings[0].contains("negatively oriented"));
    assert!(r.volume > 0.0);
}

#[test]
fn mixed_orientation_names_the_minority() {
    let mut m = two_tets();
    m.positions.push([-1.0, -1.0, -1.0]);
    m.tets.push([0, 2, 1, 5]); // positive: below face (0, 1, 2)
    m.tets[1].swap(0, 1); // negative
    let e = err(&mut m);
    assert!(
        e.contains("1 of 3 are negative; tet 1 (2, 1, 3, 4) is negative"),
        "{e}"
    );
    let mut m = two_tets();
    m.tets[1].swap(0, 1);
    m.positions.push([-1.0, -1.0, -1.0]);
    m.tets.push([0, 1, 2, 5]); // negative too: 2 negative of 3, minority positive
    let e = err(&mut m);
    assert!(e.contains("tet 0 (0, 1, 2, 3) is positive"), "{e}");
}

#[test]
fn flat_and_repeated_and_out_of_range() {
    let mut m = two_tets();
    m.positions[4] = [0.5, 0.25, 0.25]; // exactly on the plane x + y + z = 1 of (1, 2, 3)
    let e = err(&mut m);
    assert!(e.contains("tet 1 (1, 2, 3, 4) is flat"), "{e}");
    let mut m = two_tets();
    m.tets[1] = [1, 2, 2, 4];
    assert!(err(&mut m).contains("tet 1 (1, 2, 2, 4) repeats vertex 2"));
    let mut m = two_tets();
    m.tets[0][3] = 7;
    assert!(err(&mut m).contains("tet 0 references vertex 7"));
    let mut m = two_tets();
    m.positions[0][0] = f64::INFINITY;
    assert!(err(&mut m).contains("vertex 0 has a non-finite"));
    let mut m = two_tets();
    m.labels = Some(vec![1]);
    assert!(err(&mut m).contains("1 labels for 2 tets"));
    let mut m = two_tets();
    m.tets.clear();
    assert!(err(&mut m).contains("no tets"));
}

#[test]
fn non_conforming_and_overlapping() {
    // A third tet on face (1, 2, 3), on the same side as tet 1.
    let mut m = two_tets();
    m.positions.push([0.9, 0.9, 0.9]);
    m.tets.push([1, 2, 3, 5]);
    let e = err(&mut m);
    assert!(e.contains("face (1, 2, 3) is shared by 3 tets"), "{e}");
    // Two tets on the same side of their shared face.
    let mut m = two_tets();
    m.tets[0] = [1, 2, 3, 4];
    m.positions[0] = [0.9, 0.9, 0.8];
    m.tets[0] = [1, 2, 3, 0];
    let e = err(&mut m);
    assert!(e.contains("tets 0 and 1 overlap"), "{e}");
}

#[test]
fn boundary_must_be_manifold() {
    // Two tets sharing only the edge (0, 1).
    let mut m = TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ],
        tets: vec![[0, 1, 2, 3], [0, 1, 4, 5]],
        labels: None,
    };
    let e = err(&mut m);
    assert!(
        e.contains("boundary is not edge-manifold: edge (0, 1) is shared by 4"),
        "{e}"
    );
    // Two tets sharing only vertex 0.
    let mut m = TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ],
        tets: vec![[0, 1, 2, 3], [0, 4, 6, 5]],
        labels: None,
    };
    let e = err(&mut m);
    assert!(e.contains("boundary vertex 0 is not manifold"), "{e}");
    // Two tets touching at a point without sharing a vertex id: boundary self-intersection.
    let mut m = two_tets();
    m.tets.pop();
    m.positions.truncate(4);
    let base = m.positions.len() as u32;
    for p in [
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, 1.0],
    ] {
        m.positions.push(p);
    }
    m.tets.push([base, base + 1, base + 2, base + 3]);
    let e = err(&mut m);
    assert!(e.contains("boundary intersects itself"), "{e}");
}

#[test]
fn unused_vertices_are_reported() {
    let mut m = two_tets();
    m.positions.push([5.0, 5.0, 5.0]);
    let r = validate::tet_mesh(&mut m).unwrap();
    assert_eq!(r.unused_vertices, 1);
    assert!(r.warnings[0].contains("1 vertices are not used by any tet (first: vertex 5)"));
    // TET_FACES are the boundary of a single positive tet.
    assert_eq!(TET_FACES.len(), 4);
}

#[cfg(feature = "tetgen")]
#[test]
fn tetgen_meshes_of_shapes_validate() {
    use stardec::shapes;
    for (name, s, genus) in [
        ("square-frame", shapes::square_frame(3), 1),
        ("comb-3", shapes::comb(3, 2), 0),
        ("torus-cone", shapes::torus_cone(32), 1),
    ] {
        let mut m = stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).unwrap();
        let r = validate::tet_mesh(&mut m).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.boundary_genus, vec![genus], "{name}");
        assert_eq!(r.boundary_vertices, s.positions.len(), "{name}");
        assert_eq!(r.boundary_triangles, s.triangles.len(), "{name}");
        assert!(
            r.warnings.is_empty() && !r.flipped,
            "{name}: {:?}",
            r.warnings
        );
        // Negate every tet: validation flips them back.
        let mut neg = m.clone();
        for t in &mut neg.tets {
            t.swap(1, 2);
        }
        let r2 = validate::tet_mesh(&mut neg).unwrap();
        assert!(r2.flipped);
        assert!((r2.volume - r.volume).abs() < 1e-12 * r.volume);
    }
}
