//! Validation of the shared models (good and broken) and of built-in shapes.

use stardec::geometry::tritri::mesh_triangles_intersect;
use stardec::mesh::validate;
use stardec::Surface;
use std::path::{Path, PathBuf};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

fn model(name: &str) -> PathBuf {
    let p = Path::new(MODELS).join(name);
    assert!(
        p.is_file(),
        "shared test model {} not found (tests need ../shared/models)",
        p.display()
    );
    p
}

fn read(name: &str) -> Surface {
    stardec::io::read_surface(&model(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// (file, vertices, faces, genus) from ../shared/models/README.md.
const GOOD: [(&str, usize, usize, u32); 8] = [
    ("armadillo.obj", 20_000, 39_996, 0),
    ("bunny.obj", 10_000, 19_996, 0),
    ("horse.obj", 20_000, 39_996, 0),
    ("rocker-arm.obj", 10_044, 20_088, 1),
    ("cheburashka.obj", 6_669, 13_334, 0),
    ("fandisk.obj", 6_475, 12_946, 0),
    ("homer.obj", 6_002, 12_000, 0),
    ("spot.obj", 2_930, 5_856, 0),
];

#[test]
fn good_models_validate_cleanly() {
    for (name, nv, nf, genus) in GOOD {
        let mut s = read(name);
        let before = s.clone();
        let r = validate::surface(&mut s).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((r.vertices, r.triangles), (nv, nf), "{name}: counts");
        assert_eq!(r.shells.len(), 1, "{name}: one shell");
        assert_eq!(r.genus, genus, "{name}: genus");
        assert_eq!(r.shells[0].genus, genus, "{name}: shell genus");
        assert!(r.warnings.is_empty(), "{name}: warnings {:?}", r.warnings);
        assert!(!r.flipped, "{name}: not flipped");
        assert_eq!(s, before, "{name}: unchanged");
        assert_eq!(r.edges, 3 * nf / 2, "{name}: edges");
        assert!(r.volume > 0.0 && r.area > 0.0);
        assert_eq!(r.solids, 1);
        assert_eq!(r.cavities, 0);
        println!(
            "{name}: genus {}, volume {:.6}, area {:.6}",
            r.genus, r.volume, r.area
        );
    }
}

#[test]
fn open_models_fail_with_hole_counts() {
    // Boundary-edge components counted independently from the files (see the report).
    for (name, holes, edges) in [
        ("bad/open-bunny.obj", 5, 223),
        ("bad/open-alligator.obj", 1, 433),
    ] {
        let mut s = read(name);
        let e = validate::surface(&mut s).unwrap_err().to_string();
        let plural = if holes == 1 { "hole" } else { "holes" };
        let want = format!("surface is not closed: {holes} {plural} ({edges} boundary edges");
        assert!(e.contains(&want), "{name}: {e}");
        println!("{name}: {e}");
    }
}

/// Brute force over all pairs (no BVH) for the smallest intersecting pair.
fn brute_force_first_pair(s: &Surface) -> Option<(u32, u32)> {
    let n = s.triangles.len();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (s.triangles[i], s.triangles[j]);
            if mesh_triangles_intersect(a, s.tri(&a), b, s.tri(&b)) {
                return Some((i as u32, j as u32));
            }
        }
    }
    None
}

#[test]
fn self_intersecting_cow_names_the_smallest_pair() {
    let s = read("bad/self-intersecting-cow.obj");
    let (i, j) = brute_force_first_pair(&s).expect("the cow intersects itself");
    let want = format!("triangles {i} (");
    let want_j = format!(") and {j} (");
    // Same answer whatever the thread count.
    for threads in [1, 2, 4] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut s = s.clone();
        let e = pool
            .install(|| validate::surface(&mut s))
            .unwrap_err()
            .to_string();
        assert!(e.contains("surface intersects itself"), "{e}");
        assert!(
            e.contains(&want) && e.contains(&want_j),
            "{e} (want {i}, {j})"
        );
        if threads == 1 {
            println!("self-intersecting-cow: {e}");
        }
    }
}

#[test]
fn inside_out_horse_is_flipped_and_proceeds() {
    let mut s = read("bad/inside-out-horse.obj");
    let v0 = s.signed_volume();
    assert!(v0 < 0.0);
    let r = validate::surface(&mut s).unwrap();
    assert!(r.flipped);
    assert_eq!(r.warnings.len(), 1);
    assert!(r.warnings[0].contains("inside-out"), "{:?}", r.warnings);
    assert!((s.signed_volume() + v0).abs() < 1e-12 * v0.abs());
    // Validating again is clean.
    let r2 = validate::surface(&mut s).unwrap();
    assert!(!r2.flipped && r2.warnings.is_empty());
    #[cfg(feature = "tetgen")]
    {
        let m = stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).unwrap();
        assert!(((m.volume() - r.volume) / r.volume).abs() < 1e-9);
        let mut m = m;
        let t = validate::tet_mesh(&mut m).unwrap();
        assert!(t.warnings.is_empty() && !t.flipped);
        assert_eq!(t.boundary_vertices, s.positions.len());
    }
}

#[test]
fn builtin_shapes_validate() {
    use stardec::shapes;
    let cases = [
        ("cube", shapes::cube(3), 0),
        ("l-block", shapes::l_block(3), 0),
        ("square-frame", shapes::square_frame(3), 1),
        ("comb-6", shapes::comb(6, 2), 0),
        ("torus-cone-24", shapes::torus_cone(24), 1),
        ("torus-cone-48", shapes::torus_cone(48), 1),
    ];
    for (name, mut s, genus) in cases {
        let r = validate::surface(&mut s).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.genus, genus, "{name}");
        assert_eq!(r.shells.len(), 1, "{name}");
        assert!(
            !r.flipped && r.warnings.is_empty(),
            "{name}: {:?}",
            r.warnings
        );
    }
    for k in [1, 2, 7] {
        let mut s = shapes::comb(k, 1);
        let r = validate::surface(&mut s).unwrap();
        assert_eq!(r.genus, 0);
    }
}
