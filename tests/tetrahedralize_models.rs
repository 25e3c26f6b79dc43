//! Tetrahedralization of every shared model: volume equals the surface's enclosed volume,
//! the boundary is the input surface, ids 0..n are the input vertices, tets are positive.

#![cfg(feature = "tetgen")]

use stardec::geometry::predicates::{orient3d, Sign};
use stardec::mesh::Surface;
use stardec::tetrahedralize::{tetrahedralize, Options};
use std::path::{Path, PathBuf};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

fn models() -> Vec<PathBuf> {
    let dir = Path::new(MODELS);
    assert!(
        dir.is_dir(),
        "shared test models not found at {} (tests need ../shared/models)",
        dir.display()
    );
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read models dir")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    v.sort();
    assert_eq!(
        v.len(),
        8,
        "expected the 8 shared models in {}",
        dir.display()
    );
    v
}

fn canonical(t: [u32; 3]) -> [u32; 3] {
    let m = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
}

fn check(name: &str, s: &Surface, options: &Options) -> usize {
    let m = tetrahedralize(s, options).unwrap_or_else(|e| panic!("{name}: {e}"));
    let vs = s.signed_volume();
    let vm = m.volume();
    let rel = ((vm - vs) / vs).abs();
    assert!(
        rel < 1e-9,
        "{name}: volume {vm} vs surface {vs} (rel {rel:e})"
    );
    assert_eq!(
        &m.positions[..s.positions.len()],
        &s.positions[..],
        "{name}: ids kept"
    );
    for t in 0..m.tets.len() {
        let c = m.corners(t);
        assert_eq!(
            orient3d(c[0], c[1], c[2], c[3]),
            Sign::Positive,
            "{name}: tet {t}"
        );
    }
    let adj = m.adjacency().unwrap();
    let mut got: Vec<[u32; 3]> = adj
        .boundary_faces
        .iter()
        .map(|&(t, i)| canonical(m.face(t as usize, i as usize)))
        .collect();
    let mut want: Vec<[u32; 3]> = s.triangles.iter().map(|&t| canonical(t)).collect();
    got.sort_unstable();
    want.sort_unstable();
    assert_eq!(got, want, "{name}: boundary equals input surface");
    let mut m = m;
    let r = stardec::mesh::validate::tet_mesh(&mut m).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        r.warnings.is_empty() && !r.flipped,
        "{name}: {:?}",
        r.warnings
    );
    assert_eq!(r.boundary_vertices, s.positions.len(), "{name}");
    assert_eq!(
        r.interior_vertices,
        m.positions.len() - s.positions.len(),
        "{name}"
    );
    println!(
        "{name}: {} boundary vertices, {} vertices, {} tets",
        s.positions.len(),
        m.positions.len(),
        m.tets.len()
    );
    m.tets.len()
}

#[test]
fn tetrahedralize_models() {
    for path in models() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let s = stardec::io::read_surface(&path).unwrap();
        let n = check(&name, &s, &Options::default());
        assert!(
            (50_000..=400_000).contains(&n),
            "{name}: {n} tets with default options"
        );
    }
}

/// TetGen's failures come back as errors, never as an abort of the process.
#[test]
fn bad_input_is_an_error_not_an_abort() {
    let bad = |name: &str| {
        let p = Path::new(MODELS).join("bad").join(name);
        assert!(p.is_file(), "missing {}", p.display());
        stardec::io::read_surface(&p).unwrap()
    };
    // Self-intersecting: TetGen detects it (it throws) or our boundary check refuses.
    let e = tetrahedralize(&bad("self-intersecting-cow.obj"), &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("tetrahedralize:"), "{e}");
    println!("cow: {e}");
    // Open surface: no enclosed solid with the input boundary.
    let e = tetrahedralize(&bad("open-alligator.obj"), &Options::default())
        .unwrap_err()
        .to_string();
    println!("alligator: {e}");
    // A cube with a missing triangle: TetGen's mesh cannot have the input as boundary.
    let mut open = stardec::shapes::cube(2);
    open.triangles.remove(5);
    let e = tetrahedralize(&open, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("tetrahedralize:"), "{e}");
    println!("open cube: {e}");
    // Inside-out: refused before TetGen (validation flips it first).
    let e = tetrahedralize(&bad("inside-out-horse.obj"), &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("outward-oriented"), "{e}");
    // Bad options.
    let o = Options {
        radius_edge_ratio: Some(f64::NAN),
        ..Options::default()
    };
    let s = stardec::shapes::cube(1);
    assert!(matches!(
        tetrahedralize(&s, &o),
        Err(stardec::Error::Option(_))
    ));
}

/// Concurrent calls are serialized and give the same result as sequential ones.
#[test]
fn concurrent_calls_are_safe_and_deterministic() {
    let s = stardec::shapes::torus_cone(20);
    let want = tetrahedralize(&s, &Options::default()).unwrap();
    let results: Vec<_> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..3)
            .map(|_| sc.spawn(|| tetrahedralize(&s, &Options::default()).unwrap()))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for m in results {
        assert_eq!(m, want);
    }
}

/// Unused input vertices keep their ids: one outside the solid is in no tet, one inside
/// becomes an interior vertex. A duplicated vertex (refused by validation) is an error here.
#[test]
fn unused_and_duplicated_input_vertices() {
    let mut s = stardec::shapes::cube(2);
    s.positions.push([5.0, 5.0, 5.0]);
    s.positions.push([0.3, 0.4, 0.6]);
    for t in &mut s.triangles {
        // Shift ids by 2 to put the unused vertices first.
        *t = t.map(|v| v + 2);
    }
    s.positions.rotate_right(2);
    let m = tetrahedralize(&s, &Options::default()).unwrap();
    assert_eq!(&m.positions[..s.positions.len()], &s.positions[..]);
    assert!(
        m.tets.iter().all(|t| !t.contains(&0)),
        "outside point unused"
    );
    assert!(m.tets.iter().any(|t| t.contains(&1)), "inside point used");
    assert!((m.volume() - 1.0).abs() < 1e-12);

    // A second copy of vertex 2's position, used by one triangle instead of vertex 2.
    let mut d = stardec::shapes::cube(2);
    let v = d.triangles[0][0];
    d.positions.push(d.positions[v as usize]);
    d.triangles[0][0] = d.positions.len() as u32 - 1;
    let e = tetrahedralize(&d, &Options::default()).unwrap_err();
    assert!(e.to_string().starts_with("tetrahedralize:"), "{e}");
}

/// Without boundary preservation TetGen may add boundary Steiner points: the volume and the
/// boundary's area are still the surface's (a flat-faced solid, so Steiner points on its
/// faces are exact up to rounding in the face plane); several shells are refused.
#[test]
fn without_boundary_preservation() {
    let o = Options {
        preserve_boundary: false,
        max_volume: stardec::tetrahedralize::MaxVolume::Absolute(0.01),
        ..Options::default()
    };
    let s = stardec::shapes::square_frame(2);
    let mut m = tetrahedralize(&s, &o).unwrap();
    let rel = ((m.volume() - s.signed_volume()) / s.signed_volume()).abs();
    println!(
        "without -Y: {} tets, relative volume difference {rel:e}",
        m.tets.len()
    );
    assert!(rel < 1e-9, "{rel}");
    let r = stardec::mesh::validate::tet_mesh(&mut m).unwrap();
    // TetGen split the boundary (Steiner points on the faces).
    assert!(r.boundary_vertices > s.positions.len());
    assert_eq!(r.boundary_genus, vec![1]);
    let adj = m.adjacency().unwrap();
    let area = m.boundary(&adj).surface.area();
    assert!(
        ((area - s.area()) / s.area()).abs() < 1e-9,
        "{area} vs {}",
        s.area()
    );
    // Two disjoint cubes.
    let two = stardec::shapes::voxel_union(&[[[0, 0, 0], [1, 1, 1]], [[2, 0, 0], [3, 1, 1]]], 1);
    assert!(matches!(
        tetrahedralize(&two, &o),
        Err(stardec::Error::Option(_))
    ));
}
