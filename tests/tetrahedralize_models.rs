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
