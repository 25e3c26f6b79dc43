//! Every shared tet mesh (written by other tools, one per format) validates cleanly.

use stardec::mesh::validate;
use std::path::Path;

const TETMESHES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/tetmeshes");

/// (file, vertices, tets, boundary genus) from ../shared/models/README.md.
const MESHES: [(&str, usize, usize, u32); 4] = [
    ("rocker-arm.mesh", 30_670, 132_510, 1),
    ("cheburashka.msh", 20_896, 90_528, 0),
    ("fandisk.vtk", 9_693, 38_595, 0),
    ("spot.ele", 7_431, 31_775, 0),
];

#[test]
fn shared_tet_meshes_validate() {
    let dir = Path::new(TETMESHES);
    assert!(
        dir.is_dir(),
        "shared tet meshes not found at {} (tests need ../shared/tetmeshes)",
        dir.display()
    );
    for (name, nv, nt, genus) in MESHES {
        let path = dir.join(name);
        let mut m = stardec::io::read_tet_mesh(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let before = m.clone();
        let r = validate::tet_mesh(&mut m).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((r.vertices, r.tets), (nv, nt), "{name}: counts");
        assert_eq!(
            r.boundary_genus,
            vec![genus],
            "{name}: one boundary shell, genus"
        );
        assert!(r.warnings.is_empty(), "{name}: {:?}", r.warnings);
        assert!(!r.flipped, "{name}");
        assert_eq!(m, before, "{name}: unchanged");
        assert!(r.volume > 0.0);
        // The boundary is itself a valid surface of the same genus.
        let adj = m.adjacency().unwrap();
        let mut b = m.boundary(&adj).surface;
        let s = validate::surface(&mut b).unwrap_or_else(|e| panic!("{name} boundary: {e}"));
        assert_eq!(s.genus, genus);
        assert!(!s.flipped);
        assert!(
            ((s.volume - r.volume) / r.volume).abs() < 1e-9,
            "{name}: volumes"
        );
        println!(
            "{name}: {} boundary vertices, {} interior, {} boundary triangles, volume {:.6}",
            r.boundary_vertices, r.interior_vertices, r.boundary_triangles, r.volume
        );
    }
}
