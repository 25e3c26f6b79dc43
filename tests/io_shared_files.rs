//! Every file of ../shared/models and ../shared/tetmeshes loads with the counts listed in
//! ../shared/models/README.md. The shared data must be present: a missing file fails.

use stardec::io;
use std::path::{Path, PathBuf};

fn shared(rel: &str) -> PathBuf {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")).join(rel);
    assert!(
        p.exists(),
        "shared test data {} is missing: these tests need the team's ../shared directory",
        p.display()
    );
    p
}

#[test]
fn surface_models_have_readme_counts() {
    let cases = [
        ("armadillo.obj", 20_000, 39_996),
        ("bunny.obj", 10_000, 19_996),
        ("horse.obj", 20_000, 39_996),
        ("rocker-arm.obj", 10_044, 20_088),
        ("cheburashka.obj", 6_669, 13_334),
        ("fandisk.obj", 6_475, 12_946),
        ("homer.obj", 6_002, 12_000),
        ("spot.obj", 2_930, 5_856),
    ];
    for (name, nv, nf) in cases {
        let s = io::read_surface(&shared(&format!("models/{name}")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            (s.positions.len(), s.triangles.len()),
            (nv, nf),
            "{name}: vertex/face counts"
        );
    }
}

#[test]
fn bad_models_parse() {
    // Valid OBJ syntax with geometric faults: parsing must succeed (validation rejects them).
    for name in [
        "open-bunny.obj",
        "open-alligator.obj",
        "self-intersecting-cow.obj",
        "inside-out-horse.obj",
    ] {
        let s = io::read_surface(&shared(&format!("models/bad/{name}")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!s.triangles.is_empty(), "{name}");
        let n = s.positions.len() as u32;
        assert!(s.triangles.iter().flatten().all(|&v| v < n), "{name}");
    }
}

#[test]
fn tet_meshes_have_readme_counts() {
    let cases = [
        ("rocker-arm.mesh", 30_670, 132_510),
        ("cheburashka.msh", 20_896, 90_528),
        ("fandisk.vtk", 9_693, 38_595),
        ("spot.node", 7_431, 31_775),
        ("spot.ele", 7_431, 31_775),
    ];
    for (name, nv, nt) in cases {
        let m = io::read_tet_mesh(&shared(&format!("tetmeshes/{name}")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            (m.positions.len(), m.tets.len()),
            (nv, nt),
            "{name}: vertex/tet counts"
        );
        let n = m.positions.len() as u32;
        assert!(m.tets.iter().flatten().all(|&v| v < n), "{name}");
        if let Some(l) = &m.labels {
            assert_eq!(l.len(), m.tets.len(), "{name}");
        }
    }
}

/// The same solid read from two formats gives the same points (spot.node vs spot.obj is not
/// comparable, but the .node coordinates are the ones its header-less text states).
#[test]
fn tet_mesh_first_records_match_the_text() {
    let m = io::read_tet_mesh(&shared("tetmeshes/rocker-arm.mesh")).unwrap();
    // First vertex line of the file: -1.2445800000000000e-01 1.6887600000000000e-01 4.9948999999999999e-01 1
    assert_eq!(
        m.positions[0],
        [
            "-1.2445800000000000e-01".parse::<f64>().unwrap(),
            "1.6887600000000000e-01".parse::<f64>().unwrap(),
            "4.9948999999999999e-01".parse::<f64>().unwrap()
        ]
    );
    let g = io::read_tet_mesh(&shared("tetmeshes/cheburashka.msh")).unwrap();
    // First element: 1 4 2 0 0 671 670 1351 10724 (node tags 1-based, in file order).
    assert_eq!(g.tets[0], [670, 669, 1350, 10723]);
    assert_eq!(g.labels.as_ref().unwrap()[0], 0);
    let t = io::read_tet_mesh(&shared("tetmeshes/spot.ele")).unwrap();
    // First tet: 0 4352 4398 4556 5914 (0-based file).
    assert_eq!(t.tets[0], [4352, 4398, 4556, 5914]);
}
