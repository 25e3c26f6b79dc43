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
