//! Skeletons and candidates on the built-in solids (src/shapes.rs), whose answers are known:
//! comb with k teeth (a branch in every tooth), square frame (genus 1), cube and L-block
//! (genus 0); plus candidates strictly inside, coverage repair with an independent
//! brute-force visibility, determinism across thread counts and bad input.

use stardec::geometry::locate::{Location, SolidLocator};
use stardec::geometry::segment::touches;
use stardec::mesh::{Point, Surface, NONE};
use stardec::progress::Progress;
use stardec::skeleton::{
    self, candidates, repair_coverage, CandidateOptions, CandidateSource, Options, Provenance,
    RepairOptions, Skeleton, TetInput,
};
use stardec::visibility::VisibilityMatrix;

fn skel(s: &Surface) -> Skeleton {
    skeleton::skeletonize(s, &Options::default(), &Progress::hidden()).unwrap()
}

fn components(n: usize, edges: &[[u32; 2]]) -> usize {
    skeleton::graph::components(n, edges)
}

fn assert_nodes_inside(s: &Surface, sk: &Skeleton) {
    let loc = SolidLocator::new(s);
    for (i, p) in sk.nodes.iter().enumerate() {
        assert_eq!(loc.locate(p), Location::Inside, "node {i} at {p:?}");
    }
}

/// Correspondence rows are sorted and partition the surface's vertices.
fn assert_partition(s: &Surface, sk: &Skeleton) {
    let mut seen = vec![0u32; s.positions.len()];
    for r in 0..sk.correspondence.rows() {
        let row = sk.correspondence.row(r);
        assert!(row.windows(2).all(|w| w[0] < w[1]), "row {r} not sorted");
        for &v in row {
            seen[v as usize] += 1;
        }
    }
    assert!(
        seen.iter().all(|&c| c == 1),
        "correspondence is not a partition"
    );
}

#[test]
fn comb_has_a_branch_in_every_tooth() {
    for k in [3u32, 5] {
        let s = stardec::shapes::comb(k, 4);
        let sk = skel(&s);
        assert_nodes_inside(&s, &sk);
        assert_partition(&s, &sk);
        assert_eq!(components(sk.nodes.len(), &sk.edges), 1, "comb-{k}");
        assert_eq!(sk.cycle_count(), 0, "comb-{k}");
        // Tooth i is [2i, 2i+1] x [1, 5] x [0, 1]. Its branch: the nodes in the tooth past
        // its root junction (y > 2) form one chain that reaches the tip region (y > 4); the
        // whole graph being connected, the chain joins the base.
        for i in 0..k as usize {
            let x0 = 2.0 * i as f64;
            let in_tooth = |p: &Point| p[0] > x0 && p[0] < x0 + 1.0 && p[1] > 2.0 && p[1] < 5.0;
            let tooth: Vec<usize> = (0..sk.nodes.len())
                .filter(|&u| in_tooth(&sk.nodes[u]))
                .collect();
            let high = tooth
                .iter()
                .map(|&u| sk.nodes[u][1])
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                high > 4.0,
                "comb-{k}: no skeleton node near the tip of tooth {i}"
            );
            let idx = |u: usize| tooth.iter().position(|&t| t == u);
            let sub: Vec<[u32; 2]> = sk
                .edges
                .iter()
                .filter_map(|e| Some([idx(e[0] as usize)? as u32, idx(e[1] as usize)? as u32]))
                .collect();
            assert_eq!(
                components(tooth.len(), &sub),
                1,
                "comb-{k}: tooth {i} nodes are not one branch"
            );
            // The branch has no cycle (a tree inside the tooth).
            assert_eq!(
                sub.len() + 1,
                tooth.len(),
                "comb-{k}: tooth {i} is not a tree"
            );
        }
        // No node is outside the comb's teeth and base boxes (guaranteed by strict
        // insideness, checked independently here on the known geometry).
        for p in &sk.nodes {
            let base = p[0] > 0.0 && p[0] < (2 * k - 1) as f64 && p[1] > 0.0 && p[1] <= 1.0;
            let tooth =
                p[1] >= 1.0 && p[1] < 5.0 && (p[0].floor() as i64) % 2 == 0 && p[0].fract() > 0.0;
            assert!(base || tooth, "node {p:?} outside the comb");
            assert!(p[2] > 0.0 && p[2] < 1.0);
        }
    }
}

#[test]
fn square_frame_has_one_cycle_and_blocks_have_none() {
    let frame = stardec::shapes::square_frame(4);
    let sk = skel(&frame);
    assert_nodes_inside(&frame, &sk);
    assert_partition(&frame, &sk);
    assert_eq!(components(sk.nodes.len(), &sk.edges), 1);
    assert_eq!(sk.cycle_count(), 1);
    for s in [stardec::shapes::cube(4), stardec::shapes::l_block(4)] {
        let sk = skel(&s);
        assert_nodes_inside(&s, &sk);
        assert_partition(&s, &sk);
        assert_eq!(components(sk.nodes.len(), &sk.edges), 1);
        assert_eq!(sk.cycle_count(), 0);
    }
}

#[test]
fn two_disjoint_solids_give_one_graph_each() {
    // A cube and a square frame side by side, in one surface.
    let a = stardec::shapes::cube(4);
    let mut b = stardec::shapes::square_frame(4);
    for p in &mut b.positions {
        p[0] += 3.0;
    }
    let n = a.positions.len() as u32;
    let mut s = a.clone();
    s.positions.extend(b.positions.iter().copied());
    s.triangles
        .extend(b.triangles.iter().map(|t| [t[0] + n, t[1] + n, t[2] + n]));
    let sk = skel(&s);
    assert_eq!(sk.stats.components, 2);
    assert_nodes_inside(&s, &sk);
    assert_partition(&s, &sk);
    assert_eq!(components(sk.nodes.len(), &sk.edges), 2);
    assert_eq!(sk.cycle_count(), 1);
    // Nodes of component 0 are in the cube, of component 1 in the frame.
    for (u, p) in sk.nodes.iter().enumerate() {
        assert_eq!(sk.component[u], u32::from(p[0] > 2.0), "node {u} at {p:?}");
    }
}

/// Independent brute-force exact visibility: p sees v iff no triangle touches the open
/// segment (p, v) (the segment kernel per triangle, no BVH, no culling).
fn brute_visibility(s: &Surface, pts: &[Point]) -> VisibilityMatrix {
    let rows: Vec<Vec<u32>> = pts
        .iter()
        .map(|p| {
            (0..s.positions.len() as u32)
                .filter(|&v| {
                    let q = &s.positions[v as usize];
                    s.triangles.iter().all(|t| {
                        let [a, b, c] = s.tri(t);
                        !touches(p, q, a, b, c)
                    })
                })
                .collect()
        })
        .collect();
    VisibilityMatrix::from_candidate_rows(s.positions.len(), &rows)
}

#[test]
fn candidates_strictly_inside_and_repair_covers_comb() {
    let s = stardec::shapes::comb(3, 2);
    let sk = skel(&s);
    // Few candidates on purpose (nodes only), so that repair has work to do.
    let opts = CandidateOptions {
        target_count: 0,
        ..Default::default()
    };
    let mut c = candidates(&s, Some(&sk), None, &opts, &Progress::hidden()).unwrap();
    assert_eq!(c.len(), sk.nodes.len());
    assert!(c.source.iter().all(|&p| p == Provenance::SkeletonNode));
    let before = brute_visibility(&s, &c.points);
    let (m, st) = repair_coverage(
        &s,
        &mut c,
        None,
        &RepairOptions::default(),
        &Progress::hidden(),
        |pts| Ok(brute_visibility(&s, pts)),
    )
    .unwrap();
    assert_eq!(st.unseen_initially, before.unseen_vertices().len());
    assert!(m.unseen_vertices().is_empty());
    // The returned matrix is the visibility of all final candidates.
    assert_eq!(m, brute_visibility(&s, &c.points));
    assert_eq!(
        c.source
            .iter()
            .filter(|&&p| p == Provenance::Repair)
            .count(),
        st.added
    );
    let loc = SolidLocator::new(&s);
    for (i, p) in c.points.iter().enumerate() {
        assert_eq!(loc.locate(p), Location::Inside, "candidate {i}");
    }
    assert_eq!(c.adjacency.rows(), c.len());
}

#[test]
fn candidate_sampling_and_graph() {
    let s = stardec::shapes::comb(4, 4);
    let sk = skel(&s);
    let c = candidates(
        &s,
        Some(&sk),
        None,
        &CandidateOptions::default(),
        &Progress::hidden(),
    )
    .unwrap();
    // About the target count (rounding per edge), nodes first.
    assert!(c.len() > 800 && c.len() < 1200, "{}", c.len());
    for u in 0..sk.nodes.len() {
        assert_eq!(c.points[u], sk.nodes[u]);
        assert_eq!(c.skeleton_node[u], u as u32);
    }
    let loc = SolidLocator::new(&s);
    for (i, p) in c.points.iter().enumerate() {
        assert_eq!(loc.locate(p), Location::Inside, "candidate {i}");
    }
    // Adjacency: symmetric, no self loops, connected like the skeleton (one component).
    let mut edges = Vec::new();
    for r in 0..c.adjacency.rows() {
        for &w in c.adjacency.row(r) {
            assert_ne!(w as usize, r);
            assert!(c.adjacency.row(w as usize).contains(&(r as u32)));
            if (r as u32) < w {
                edges.push([r as u32, w]);
            }
        }
    }
    assert_eq!(components(c.len(), &edges), 1);
    assert_eq!(edges, c.edges());
    // Edge samples lie on skeleton edges, next to their recorded node.
    for i in sk.nodes.len()..c.len() {
        assert_eq!(c.source[i], Provenance::EdgeSample);
        assert_ne!(c.skeleton_node[i], NONE);
    }
    // An explicit spacing gives the expected count: Σ round(len / spacing).
    let h = 0.05;
    let c2 = candidates(
        &s,
        Some(&sk),
        None,
        &CandidateOptions {
            spacing: Some(h),
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap();
    let want: usize = sk
        .edges
        .iter()
        .map(|e| {
            let (a, b) = (sk.nodes[e[0] as usize], sk.nodes[e[1] as usize]);
            let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            (l / h).round() as usize
        })
        .sum();
    assert_eq!(c2.len() + c2.stats.dropped_samples, sk.nodes.len() + want);
}

#[test]
fn tet_vertex_candidates_and_certified_repair() {
    let s = stardec::shapes::comb(2, 2);
    let tm = stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).unwrap();
    // Boundary preserved: surface vertex i is tet vertex i.
    let ids: Vec<u32> = (0..s.positions.len() as u32).collect();
    let ti = TetInput {
        mesh: &tm,
        surface_to_mesh: &ids,
    };
    let c = candidates(
        &s,
        None,
        Some(&ti),
        &CandidateOptions {
            source: CandidateSource::TetVertices,
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap();
    let interior = tm.positions.len() - s.positions.len();
    assert_eq!(c.len() + c.stats.dropped_tet_vertices, interior);
    assert!(c.source.iter().all(|&p| p == Provenance::TetVertex));
    let loc = SolidLocator::new(&s);
    assert!(c.points.iter().all(|p| loc.locate(p) == Location::Inside));
    // Repair from a single skeleton node with the tet certificate: every added point is the
    // centroid of a tet incident to the vertex it was made for, and coverage is complete.
    let sk = skel(&s);
    let mut one = candidates(
        &s,
        Some(&sk),
        None,
        &CandidateOptions {
            target_count: 0,
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap();
    // Keep one node only: it cannot see both teeth's tips.
    one.points.truncate(1);
    one.source.truncate(1);
    one.skeleton_node.truncate(1);
    one.adjacency = stardec::mesh::Csr::from_rows([Vec::<u32>::new()]);
    assert!(!brute_visibility(&s, &one.points)
        .unseen_vertices()
        .is_empty());
    let (m, st) = repair_coverage(
        &s,
        &mut one,
        Some(&ti),
        &RepairOptions::default(),
        &Progress::hidden(),
        |pts| Ok(brute_visibility(&s, pts)),
    )
    .unwrap();
    assert!(m.unseen_vertices().is_empty());
    assert!(st.added > 0);
    assert_eq!(
        st.rounds, 1,
        "tet centroids see their vertex: one round suffices"
    );
    // Both sources together.
    let both = candidates(
        &s,
        Some(&sk),
        Some(&ti),
        &CandidateOptions {
            source: CandidateSource::Both,
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap();
    assert_eq!(
        both.len(),
        both.stats.skeleton_nodes + both.stats.edge_samples + both.stats.tet_vertices
    );
    assert!(both.stats.skeleton_nodes > 0 && both.stats.tet_vertices > 0);
}

#[test]
fn deterministic_across_thread_counts() {
    let s = stardec::shapes::square_frame(3);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let sk = skel(&s);
                let c = candidates(
                    &s,
                    Some(&sk),
                    None,
                    &CandidateOptions::default(),
                    &Progress::hidden(),
                )
                .unwrap();
                (sk, c)
            })
    };
    let (a, ca) = run(1);
    let (b, cb) = run(2);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(
        serde_json::to_string(&ca).unwrap(),
        serde_json::to_string(&cb).unwrap()
    );
}

#[test]
fn bad_surfaces_are_errors_not_panics() {
    let good = stardec::shapes::cube(1);
    let mut open = good.clone();
    open.triangles.pop();
    let e = skeleton::skeletonize(&open, &Options::default(), &Progress::hidden())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no opposite triangle"), "{e}");
    let mut bad_index = good.clone();
    bad_index.triangles[0][1] = 99;
    let e = skeleton::skeletonize(&bad_index, &Options::default(), &Progress::hidden())
        .unwrap_err()
        .to_string();
    assert!(e.contains("triangle 0") && e.contains("99"), "{e}");
    let mut nan = good.clone();
    nan.positions[3][2] = f64::NAN;
    let e = skeleton::skeletonize(&nan, &Options::default(), &Progress::hidden())
        .unwrap_err()
        .to_string();
    assert!(e.contains("vertex 3"), "{e}");
    let mut flipped = good.clone();
    flipped.triangles[0].swap(1, 2);
    assert!(skeleton::skeletonize(&flipped, &Options::default(), &Progress::hidden()).is_err());
    let bad_opts = Options {
        max_iterations: 0,
        ..Default::default()
    };
    assert!(skeleton::skeletonize(&good, &bad_opts, &Progress::hidden()).is_err());
    // A candidate source without its input is an option error.
    let sk = skel(&good);
    let e = candidates(
        &good,
        Some(&sk),
        None,
        &CandidateOptions {
            source: CandidateSource::TetVertices,
            ..Default::default()
        },
        &Progress::hidden(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("tet mesh"), "{e}");
}

#[test]
fn polyline_file_round_trip() {
    let s = stardec::shapes::l_block(3);
    let sk = skel(&s);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("skeleton.obj");
    stardec::io::polyline::write_skeleton(&p, &sk).unwrap();
    let (nodes, edges) = stardec::io::polyline::read(&p).unwrap();
    assert_eq!(nodes, sk.nodes);
    assert_eq!(edges, sk.edges);
}
