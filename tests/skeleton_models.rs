//! Skeletons and guard candidates on every shared model (../shared/models): the skeleton
//! graph is connected (one solid each), its cycle count E − V + C equals the genus listed in
//! the models' README (rocker-arm 1, the others 0), every node and candidate is strictly
//! inside (exact point-in-solid), the correspondence partitions the surface vertices, and
//! after coverage repair every boundary vertex is seen by some candidate — checked against
//! an independent recomputation of the visibility matrix. Fails if the models are absent.

use stardec::geometry::locate::{Location, SolidLocator};
use stardec::progress::Progress;
use stardec::skeleton::{self, candidates, ensure_coverage, CandidateOptions, Options};
use std::path::Path;

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

fn check(name: &str, genus: i64) {
    let path = Path::new(MODELS).join(format!("{name}.obj"));
    assert!(
        path.is_file(),
        "shared model {} not found: these tests need /work/shared/models",
        path.display()
    );
    let s = stardec::io::read_surface(&path).unwrap();
    let sk = skeleton::skeletonize(&s, &Options::default(), &Progress::hidden()).unwrap();
    assert_eq!(sk.stats.components, 1, "{name}");
    assert_eq!(
        skeleton::graph::components(sk.nodes.len(), &sk.edges),
        1,
        "{name}: skeleton not connected"
    );
    assert_eq!(sk.cycle_count(), genus, "{name}: cycles vs genus");
    assert!(
        sk.nodes.len() >= 20,
        "{name}: only {} nodes",
        sk.nodes.len()
    );
    let loc = SolidLocator::new(&s);
    for (i, p) in sk.nodes.iter().enumerate() {
        assert_eq!(loc.locate(p), Location::Inside, "{name}: node {i}");
    }
    let mut count = vec![0u8; s.positions.len()];
    for &v in &sk.correspondence.indices {
        count[v as usize] += 1;
    }
    assert!(
        count.iter().all(|&c| c == 1),
        "{name}: correspondence not a partition"
    );

    let mut c = candidates(
        &s,
        Some(&sk),
        None,
        &CandidateOptions::default(),
        &Progress::hidden(),
    )
    .unwrap();
    assert!(
        c.len() >= 900 && c.len() <= 1100,
        "{name}: {} candidates for a target of 1000",
        c.len()
    );
    let n0 = c.len();
    let (m, st) =
        ensure_coverage(&s, &mut c, None, &Default::default(), &Progress::hidden()).unwrap();
    assert_eq!(c.len(), n0 + st.added);
    assert!(
        m.unseen_vertices().is_empty(),
        "{name}: unseen vertices after repair"
    );
    for (i, p) in c.points.iter().enumerate() {
        assert_eq!(loc.locate(p), Location::Inside, "{name}: candidate {i}");
    }
    // Independent recomputation of rows of the returned matrix: every 20th initial
    // candidate and every added one.
    let rows: Vec<usize> = (0..c.len()).filter(|&i| i % 20 == 0 || i >= n0).collect();
    let pts: Vec<_> = rows.iter().map(|&i| c.points[i]).collect();
    let fresh = stardec::visibility::compute(&s, &pts, &Default::default(), &Progress::hidden());
    for (k, &i) in rows.iter().enumerate() {
        assert_eq!(
            fresh.seen_by(k),
            m.seen_by(i),
            "{name}: row {i} differs from a recomputation"
        );
    }
    eprintln!(
        "{name}: {} nodes, {} candidates ({} unseen before repair, {} added in {} rounds)",
        sk.nodes.len(),
        c.len(),
        st.unseen_initially,
        st.added,
        st.rounds
    );
}

#[test]
fn armadillo() {
    check("armadillo", 0);
}
#[test]
fn bunny() {
    check("bunny", 0);
}
#[test]
fn horse() {
    check("horse", 0);
}
#[test]
fn rocker_arm() {
    check("rocker-arm", 1);
}
#[test]
fn cheburashka() {
    check("cheburashka", 0);
}
#[test]
fn fandisk() {
    check("fandisk", 0);
}
#[test]
fn homer() {
    check("homer", 0);
}
#[test]
fn spot() {
    check("spot", 0);
}

/// A shared tet mesh (TetGen .node/.ele): skeleton of its boundary, tet-vertex and combined
/// candidates, and repair of a deliberately poor candidate set through the tet certificate
/// (the centroid of a tet incident to an unseen vertex sees it): one round, every vertex seen
/// according to the exact visibility engine.
#[test]
fn spot_tet_mesh_sources_and_certified_repair() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/tetmeshes/spot.node"
    ));
    assert!(
        path.is_file(),
        "shared tet mesh {} not found: this test needs /work/shared/tetmeshes",
        path.display()
    );
    let tm = stardec::io::read_tet_mesh(path).unwrap();
    let adj = tm.adjacency().unwrap();
    let b = tm.boundary(&adj);
    let s = &b.surface;
    let ti = skeleton::TetInput {
        mesh: &tm,
        surface_to_mesh: &b.to_mesh,
    };
    let sk = skeleton::skeletonize(s, &Options::default(), &Progress::hidden()).unwrap();
    assert_eq!(sk.cycle_count(), 0);
    let both = candidates(
        s,
        Some(&sk),
        Some(&ti),
        &CandidateOptions {
            source: skeleton::CandidateSource::Both,
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap();
    let interior = tm.positions.len() - s.positions.len();
    assert_eq!(
        both.stats.tet_vertices + both.stats.dropped_tet_vertices,
        interior
    );
    assert_eq!(
        both.stats.dropped_tet_vertices, 0,
        "interior tet vertices are inside"
    );
    let loc = SolidLocator::new(s);
    assert!(both
        .points
        .iter()
        .all(|p| loc.locate(p) == Location::Inside));
    // Ten skeleton nodes only: many vertices unseen; repair with the tet certificate.
    let mut few = candidates(
        s,
        Some(&sk),
        None,
        &CandidateOptions {
            target_count: 0,
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap();
    few.points.truncate(10);
    few.source.truncate(10);
    few.skeleton_node.truncate(10);
    few.adjacency = stardec::mesh::Csr::from_rows(vec![Vec::<u32>::new(); 10]);
    let (m, st) = ensure_coverage(
        s,
        &mut few,
        Some(&ti),
        &Default::default(),
        &Progress::hidden(),
    )
    .unwrap();
    assert!(st.unseen_initially > 0);
    assert_eq!(st.rounds, 1, "tet centroids see their vertex");
    assert!(m.unseen_vertices().is_empty());
    assert!(few.points.iter().all(|p| loc.locate(p) == Location::Inside));
}
