//! Star decomposition on structured grid meshes with known answers, checked independently
//! (brute-force segment tests, own face matching), and the certifier's own behaviour.

mod decompose_common;

use decompose_common::*;
use stardec::decompose::{self, certify, Options, Rule};
use stardec::mesh::{Point, TetMesh};
use stardec::progress::Progress;

fn run(mesh: &TetMesh, guards: &[Point], opts: &Options) -> decompose::Decomposition {
    decompose::decompose(mesh, guards, opts, &Progress::hidden()).expect("decompose")
}

/// Growth from the given guards (the paper's seeding, not the cover's), no merging: these
/// tests pin down what the growth does from known guards.
fn no_merge() -> Options {
    Options {
        merge: false,
        seed_candidates: 0,
        ..Options::default()
    }
}

#[test]
fn cube_one_guard_one_part() {
    let m = voxel_mesh(&box_cells(4, 4, 4), 1.0);
    let d = run(&m, &[[2.1, 1.9, 2.05]], &no_merge());
    assert_eq!(d.parts.len(), 1);
    assert_eq!(d.leftover_rounds, 0);
    assert!(d.parts[0].certificate.strict);
    assert_eq!(d.guard_part, vec![Some(0)]);
    // The guard was inserted strictly inside one tet: one new vertex, 3 more tets.
    assert_eq!(d.mesh.positions.len(), m.positions.len() + 1);
    assert_eq!(d.mesh.tets.len(), m.tets.len() + 3);
    check_decomposition(&m, &d, 200);
}

#[test]
fn cube_without_guards_is_guarded_by_the_leftover_step() {
    let m = voxel_mesh(&box_cells(3, 3, 3), 0.5);
    let d = run(&m, &[], &no_merge());
    assert_eq!(d.parts.len(), 1, "a convex solid is one part");
    assert_eq!(d.leftover_rounds, 1);
    check_decomposition(&m, &d, 200);
}

#[test]
fn guard_at_grid_vertex_and_on_faces_and_edges() {
    let m = voxel_mesh(&box_cells(2, 2, 2), 1.0);
    // (1,1,1) is the interior grid vertex: reused, no insertion.
    let d = run(&m, &[[1.0, 1.0, 1.0]], &no_merge());
    assert_eq!(d.mesh.positions.len(), m.positions.len());
    assert_eq!(d.parts.len(), 1);
    check_decomposition(&m, &d, 100);
    // On an interior grid edge (x = 1, z = 1 line) and on an interior face.
    for g in [[1.0, 0.5, 1.0], [1.0, 0.6, 0.3]] {
        let d = run(&m, &[g], &no_merge());
        assert_eq!(d.parts.len(), 1);
        assert_eq!(d.mesh.positions.len(), m.positions.len() + 1);
        check_decomposition(&m, &d, 100);
    }
}

#[test]
fn guards_outside_or_on_the_boundary_are_refused() {
    let m = voxel_mesh(&box_cells(2, 2, 2), 1.0);
    for (g, word) in [
        ([3.0, 1.0, 1.0], "outside"),
        ([0.0, 1.0, 1.0], "boundary"),
        ([2.0, 2.0, 2.0], "boundary"),
        ([0.0, 0.5, 0.7], "boundary"),
    ] {
        let e = decompose::decompose(
            &m,
            &[[1.0, 1.0, 1.0], g],
            &Options::default(),
            &Progress::hidden(),
        )
        .expect_err("bad guard accepted");
        let msg = e.to_string();
        assert!(msg.contains("guard 1") && msg.contains(word), "{msg}");
    }
    let e = decompose::decompose(
        &m,
        &[[f64::NAN, 1.0, 1.0]],
        &Options::default(),
        &Progress::hidden(),
    )
    .expect_err("NaN guard accepted");
    assert!(e.to_string().contains("guard 0"));
}

#[test]
fn bad_meshes_are_refused_with_the_element() {
    let mut m = voxel_mesh(&box_cells(1, 1, 1), 1.0);
    m.tets[3].swap(0, 1);
    let e = decompose::decompose(&m, &[], &Options::default(), &Progress::hidden()).unwrap_err();
    assert!(e.to_string().contains("tet 3"), "{e}");
    let mut m = voxel_mesh(&box_cells(1, 1, 1), 1.0);
    m.tets[2][1] = 99;
    let e = decompose::decompose(&m, &[], &Options::default(), &Progress::hidden()).unwrap_err();
    assert!(e.to_string().contains("tet 2"), "{e}");
}

#[test]
fn l_block_with_guard_in_its_kernel_is_one_part() {
    let m = voxel_mesh(&l_cells(6, 2, 2), 1.0);
    let d = run(&m, &[[1.05, 0.95, 1.1]], &no_merge());
    assert_eq!(d.parts.len(), 1);
    check_decomposition(&m, &d, 150);
}

#[test]
fn l_block_with_guard_in_one_arm() {
    // A guard near the tip of one arm cannot see the other arm's tip: more parts, all
    // certified (without recentring and merging: the paper's growth).
    let m = voxel_mesh(&l_cells(8, 2, 2), 1.0);
    let paper = Options {
        recentre_rounds: 0,
        ..no_merge()
    };
    let d = run(&m, &[[7.3, 1.1, 0.9]], &paper);
    assert!(d.parts.len() >= 2);
    assert!(d.leftover_rounds >= 1);
    check_decomposition(&m, &d, 100);
    // Merging can only reduce the count and keeps every part certified.
    let dm = run(
        &m,
        &[[7.3, 1.1, 0.9]],
        &Options {
            recentre_rounds: 0,
            ..Options::default()
        },
    );
    assert!(dm.parts.len() <= d.parts.len());
    check_decomposition(&m, &dm, 100);
    // Recentring moves the guard to the centre of its part's kernel, which here lies in the
    // corner square (the L's kernel): regrown from there, one part covers the whole L.
    let dr = run(&m, &[[7.3, 1.1, 0.9]], &no_merge());
    assert_eq!(dr.parts.len(), 1, "{:?}", dr.stats);
    assert!(dr.stats.recentre_rounds >= 1);
    check_decomposition(&m, &dr, 100);
}

/// Seeding by cover: the first growth starts from the fewest candidates whose reaches cover
/// the tets. An L-block guarded from one arm's tip: without recentring that guard alone
/// cannot take the other arm, but the candidates include points of the corner square (the
/// L's kernel), one of which reaches every tet — one seed, one part, with a proven bound.
#[test]
fn cover_seeding_finds_one_seed_for_an_l_block() {
    let m = voxel_mesh(&l_cells(8, 2, 2), 1.0);
    let g = [[7.3, 1.1, 0.9]];
    let paper = Options {
        recentre_rounds: 0,
        seed_candidates: 0,
        ..no_merge()
    };
    let d = run(&m, &g, &paper);
    assert!(d.parts.len() >= 2, "{:?}", d.stats);
    assert_eq!(d.stats.seeds, 0);
    let covered = Options {
        seed_candidates: 400,
        ..paper
    };
    let d = run(&m, &g, &covered);
    assert_eq!(d.parts.len(), 1, "{:?}", d.stats);
    assert_eq!(d.stats.seeds, 1);
    assert_eq!(d.stats.input_seeds, 0, "the arm's tip is not the seed");
    assert_eq!(d.stats.seed_lower_bound, 1);
    assert!(d.stats.seed_cover_optimal);
    assert_eq!(d.stats.seed_uncoverable_tets, 0);
    assert_eq!(d.stats.first_leftover_tets, 0);
    assert_eq!(
        d.guard_part,
        vec![None],
        "the unchosen input guard has no part"
    );
    check_decomposition(&m, &d, 100);
}

fn comb_guards(k: i32, w: i32, d: i32, h: i32) -> Vec<Point> {
    (0..k)
        .map(|i| {
            let x = ((2 * i + 1) * w) as f64 + 0.5 * w as f64 + 0.013;
            [x, 0.5 * d as f64 + 0.011, h as f64 * 0.5 + 0.017]
        })
        .collect()
}

#[test]
fn comb_with_k_teeth_gives_k_parts() {
    for k in [1, 2, 3, 5] {
        let (w, dd, h, len) = (2, 2, 2, 5);
        let m = voxel_mesh(&comb_cells(k, w, dd, h, len), 1.0);
        let guards = comb_guards(k, w, dd, h);
        for opts in [no_merge(), Options::default()] {
            let d = run(&m, &guards, &opts);
            assert_eq!(
                d.parts.len(),
                k as usize,
                "comb with {k} teeth, merge {}",
                opts.merge
            );
            assert_eq!(d.leftover_rounds, 0);
            let gp: Vec<Option<u32>> = (0..k as u32).map(Some).collect();
            assert_eq!(d.guard_part, gp);
            check_decomposition(&m, &d, 80);
        }
    }
}

#[test]
fn square_frame_needs_several_parts() {
    let m = voxel_mesh(&frame_cells(6, 2, 1), 1.0);
    // No guards: the leftover step must find a certified decomposition on its own.
    let d = run(&m, &[], &no_merge());
    assert!(d.parts.len() >= 2, "a frame is not star-shaped");
    check_decomposition(&m, &d, 60);
    // Four guards at the corners.
    let g = [
        [1.02, 1.03, 0.51],
        [4.97, 1.04, 0.52],
        [4.96, 4.98, 0.49],
        [1.01, 4.99, 0.48],
    ];
    // Two L-shaped parts, each star-shaped w.r.t. its corner block, tile the frame: cone
    // cells may dissolve a corner's part into its neighbours even without merging.
    let d = run(&m, &g, &no_merge());
    assert!(
        d.parts.len() >= 2 && d.parts.len() <= 4,
        "{} parts",
        d.parts.len()
    );
    check_decomposition(&m, &d, 60);
    let d = run(&m, &g, &Options::default());
    assert!(d.parts.len() >= 2);
    check_decomposition(&m, &d, 60);
}

/// Paper Fig. 2 (guarding is not decomposing): two guards that together see the whole
/// boundary, one at the tip of each bar of a plus-shaped plate; neither sees it all. Both
/// contest the centre square; whichever takes it cuts the other guard off from the far arm
/// beyond it, so growing from these two guards needs a third part (the paper's Fig. 2 right).
/// This plate happens to be star-shaped w.r.t. its centre square, so merging (beyond the
/// paper) then finds a single part.
#[test]
fn fig2_two_guards_three_parts() {
    let (a, r) = (2, 2);
    let m = voxel_mesh(&plus_cells(a, r, 1), 1.0 / r as f64);
    let n = (2 * a + 1) as f64;
    let p = [0.26, a as f64 + 0.51, 0.23];
    let q = [a as f64 + 0.47, n - 0.27, 0.27];
    // The two guards see every boundary vertex (brute force over the boundary triangles).
    let all: Vec<u32> = (0..m.tets.len() as u32).collect();
    let bnd = boundary_of(&m, &all);
    let mut verts: Vec<u32> = bnd.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    let sees = |g: &Point, v: u32| {
        let pv = &m.positions[v as usize];
        bnd.iter().all(|f| {
            if f.contains(&v) {
                // Incident triangles: only a coplanar run along them could block; a guard
                // strictly inside sees its endpoint through them only if not coplanar.
                return stardec::geometry::predicates::orient3d(
                    &m.positions[f[0] as usize],
                    &m.positions[f[1] as usize],
                    &m.positions[f[2] as usize],
                    g,
                ) != stardec::geometry::predicates::Sign::Zero;
            }
            !segment_touches_triangle(
                g,
                pv,
                [
                    &m.positions[f[0] as usize],
                    &m.positions[f[1] as usize],
                    &m.positions[f[2] as usize],
                ],
            )
        })
    };
    for &v in &verts {
        assert!(sees(&p, v) || sees(&q, v), "vertex {v} unseen");
    }
    assert!(verts.iter().any(|&v| !sees(&p, v)));
    assert!(verts.iter().any(|&v| !sees(&q, v)));
    let d = run(&m, &[p, q], &no_merge());
    assert_eq!(d.parts.len(), 3, "Fig. 2: 2 guards, 3 parts");
    assert_eq!(d.leftover_rounds, 1);
    assert_eq!(d.guard_part, vec![Some(0), Some(1)]);
    check_decomposition(&m, &d, 80);
    let merged = Options {
        seed_candidates: 0,
        ..Options::default()
    };
    let dm = run(&m, &[p, q], &merged);
    assert_eq!(
        dm.parts.len(),
        1,
        "the plus is star-shaped w.r.t. its centre square"
    );
    assert_eq!(dm.guard_part, vec![Some(0), Some(0)]);
    check_decomposition(&m, &dm, 80);
    // Seeding by cover finds a point of the centre square at once: one seed (neither input
    // guard), one part, and a proof that one is the fewest.
    let dc = run(
        &m,
        &[p, q],
        &Options {
            seed_candidates: 2000,
            ..Options::default()
        },
    );
    assert_eq!(dc.parts.len(), 1);
    assert_eq!((dc.stats.seeds, dc.stats.input_seeds), (1, 0));
    assert_eq!(dc.stats.seed_lower_bound, 1);
    assert_eq!(dc.guard_part, vec![None, None]);
    assert_eq!(dc.leftover_rounds, 0);
    check_decomposition(&m, &dc, 80);
}

#[test]
fn all_rules_give_certified_parts() {
    let m = voxel_mesh(&comb_cells(3, 2, 2, 2, 4), 1.0);
    let guards = comb_guards(3, 2, 2, 2);
    for rule in [Rule::Face, Rule::Vertex, Rule::FaceAndVertex] {
        for strict in [true, false] {
            let opts = Options {
                rule,
                strict,
                merge: false,
                ..Options::default()
            };
            let d = run(&m, &guards, &opts);
            if rule != Rule::Vertex {
                assert_eq!(
                    d.stats.repaired_parts, 0,
                    "{rule:?} is certified by construction"
                );
            }
            check_decomposition(&m, &d, 60);
        }
    }
}

#[test]
fn certify_detects_a_non_star_part() {
    // The whole L-block as one part, guard at the tip of an arm: not star-shaped.
    let m = voxel_mesh(&l_cells(6, 2, 1), 1.0);
    let parts = vec![0u32; m.tets.len()];
    let bad = certify(&m, &parts, &[[5.5, 0.5, 0.5]]).unwrap();
    assert!(!bad[0].certified);
    assert!(bad[0].faces_violated > 0);
    assert!(bad[0].first_violation.is_some());
    // Guard in the corner square: star-shaped, strictly.
    let good = certify(&m, &parts, &[[1.1, 0.9, 0.5]]).unwrap();
    assert!(good[0].certified && good[0].strict, "{:?}", good[0]);
    assert_eq!(good[0].faces_violated, 0);
    // A guard on the plane of boundary faces (z = 0.5 is not; x = 1 is an interior plane, but
    // y = 2 contains the inner corner's faces): certified but not strict.
    let edge = certify(&m, &parts, &[[1.0, 2.0, 0.5]]).unwrap();
    assert!(edge[0].certified && !edge[0].strict, "{:?}", edge[0]);
    // Two separated parts in one id are not face-connected.
    let c = |t: usize| m.corners(t).iter().map(|p| p[0]).sum::<f64>() / 4.0;
    let split: Vec<u32> = (0..m.tets.len())
        .map(|t| u32::from(c(t) > 3.0 && c(t) < 4.0))
        .collect();
    let cs = certify(&m, &split, &[[0.9, 0.9, 0.5], [3.5, 0.5, 0.5]]).unwrap();
    assert!(!cs[0].face_connected && !cs[0].certified);
    assert!(cs[1].certified);
    // Malformed input.
    assert!(certify(&m, &parts[1..], &[[1.1, 0.9, 0.5]]).is_err());
    assert!(certify(&m, &split, &[[1.1, 0.9, 0.5]]).is_err());
}

#[test]
fn certify_rechecks_a_decomposition_from_its_data_alone() {
    let m = voxel_mesh(&comb_cells(2, 2, 2, 2, 4), 1.0);
    let d = run(&m, &comb_guards(2, 2, 2, 2), &Options::default());
    let again = decompose::certify_with_centres(
        &d.mesh,
        &d.part_of_tet,
        &d.guard_positions(),
        &d.centres(),
    )
    .unwrap();
    let stored: Vec<_> = d.parts.iter().map(|p| p.certificate.clone()).collect();
    assert_eq!(again, stored);
    // Tamper: move the tet of part 1 farthest from part 0 into part 0; part 0 is then not
    // face-connected and the certificate must say so.
    let mut tampered = d.part_of_tet.clone();
    let cx = |t: usize| d.mesh.corners(t).iter().map(|p| p[0]).sum::<f64>();
    let t = (0..tampered.len())
        .filter(|&t| tampered[t] == 1)
        .max_by(|&a, &b| cx(a).total_cmp(&cx(b)))
        .unwrap();
    tampered[t] = 0;
    let c = certify(&d.mesh, &tampered, &d.guard_positions()).unwrap();
    assert!(!c[0].face_connected && !c[0].certified, "{:?}", c[0]);
}

#[test]
fn deterministic_across_thread_counts() {
    let m = voxel_mesh(&frame_cells(7, 2, 2), 1.0);
    let guards = [[1.02, 1.03, 0.51], [5.97, 5.04, 1.52]];
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut d = pool.install(|| run(&m, &guards, &Options::default()));
        d.timings = Default::default();
        serde_json::to_string(&d).unwrap()
    };
    let one = go(1);
    assert_eq!(one, go(2));
    assert_eq!(one, go(2));
}
