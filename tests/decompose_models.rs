//! Star decomposition on TetGen meshes of the built-in shapes (known answers) and on the
//! shared tet meshes, each result checked independently (brute-force segment tests, own face
//! matching; see `decompose_common::check_decomposition`).

mod decompose_common;

use decompose_common::*;
use stardec::decompose::{self, Options};
use stardec::mesh::{Point, TetMesh};
use stardec::progress::Progress;
use stardec::tetrahedralize::{self, MaxVolume};
use std::path::{Path, PathBuf};

fn tets_of(surface: &stardec::Surface, fraction: f64) -> TetMesh {
    let opts = tetrahedralize::Options {
        max_volume: MaxVolume::FractionOfSolid(fraction),
        ..tetrahedralize::Options::default()
    };
    tetrahedralize::tetrahedralize(surface, &opts).expect("tetrahedralize")
}

fn run(mesh: &TetMesh, guards: &[Point], opts: &Options) -> decompose::Decomposition {
    decompose::decompose(mesh, guards, opts, &Progress::hidden()).expect("decompose")
}

fn shared(rel: &str) -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/")).join(rel);
    assert!(
        p.exists(),
        "shared test data missing: {} (tests read ../shared; it must be present)",
        p.display()
    );
    p
}

fn read_tets(rel: &str) -> TetMesh {
    let m = stardec::io::read_tet_mesh(&shared(rel)).expect("read tet mesh");
    stardec::pipeline::prepare(
        stardec::io::Input::Tets(m),
        &tetrahedralize::Options::default(),
    )
    .expect("valid tet mesh")
    .mesh
}

#[test]
fn tetgen_cube_and_l_block_are_one_part() {
    let m = tets_of(&stardec::shapes::cube(2), 1.0 / 2000.0);
    let d = run(&m, &[[0.51, 0.49, 0.47]], &Options::default());
    assert_eq!(d.parts.len(), 1);
    assert_eq!(d.leftover_rounds, 0);
    check_decomposition(&m, &d, 100);
    // Kernel of the L-block: the corner cube [0,1]^3.
    let m = tets_of(&stardec::shapes::l_block(2), 1.0 / 3000.0);
    let d = run(&m, &[[0.43, 0.47, 0.52]], &Options::default());
    assert_eq!(d.parts.len(), 1);
    check_decomposition(&m, &d, 60);
    // Without a guard, the leftover step finds one part for the convex cube.
    let m = tets_of(&stardec::shapes::cube(1), 1.0 / 500.0);
    let d = run(&m, &[], &Options::default());
    assert_eq!(d.parts.len(), 1);
    check_decomposition(&m, &d, 60);
}

#[test]
fn tetgen_comb_gives_one_part_per_tooth() {
    for k in [2u32, 3, 5] {
        let m = tets_of(&stardec::shapes::comb(k, 1), 1.0 / (1500.0 * k as f64));
        // One guard in the base under each tooth root: it sees the (convex) base and its
        // (convex) tooth.
        let guards: Vec<Point> = (0..k)
            .map(|i| [2.0 * i as f64 + 0.51, 0.53, 0.47])
            .collect();
        let d = run(&m, &guards, &Options::default());
        assert_eq!(d.parts.len(), k as usize, "comb with {k} teeth");
        check_decomposition(&m, &d, 40);
    }
}

#[test]
fn tetgen_square_frame_with_two_corner_guards() {
    let m = tets_of(&stardec::shapes::square_frame(1), 1.0 / 4000.0);
    let d = run(
        &m,
        &[[0.52, 0.47, 0.51], [2.49, 2.53, 0.48]],
        &Options::default(),
    );
    // Two guards see the frame (genus 1, not star-shaped): at least 2 parts.
    assert!(d.parts.len() >= 2);
    check_decomposition(&m, &d, 40);
}

#[test]
fn tetgen_torus_cone_from_stand_in_guards() {
    let m = tets_of(&stardec::shapes::torus_cone(16), 1.0 / 4000.0);
    let (guards, unseen) = greedy_guards(&m, 200);
    assert_eq!(unseen, 0);
    let d = run(&m, &guards, &Options::default());
    println!(
        "torus-cone: {} tets, {} guards -> {} parts (paper: 4), stats {:?}",
        m.tets.len(),
        guards.len(),
        d.parts.len(),
        d.stats
    );
    assert!(d.parts.len() >= 2, "genus 1: not star-shaped");
    check_decomposition(&m, &d, 30);
    // Seeded by the guards (the paper), relabelling dissolves small parts here, and without
    // it there are more parts.
    let paper = Options {
        seed_candidates: 0,
        ..Options::default()
    };
    let d = run(&m, &guards, &paper);
    check_decomposition(&m, &d, 30);
    let plain = run(
        &m,
        &guards,
        &Options {
            relabel: false,
            ..paper
        },
    );
    check_decomposition(&m, &plain, 30);
    assert!(d.stats.relabelled_parts > 0, "{:?}", d.stats);
    assert_eq!(plain.stats.relabelled_parts, 0);
    assert!(
        d.parts.len() < plain.parts.len(),
        "relabelling: {} parts, without: {}",
        d.parts.len(),
        plain.parts.len()
    );
    // The fast setting recentres after the first growth only, and stays certified.
    let fast = Options {
        recentre_later_rounds: 0,
        ..Options::default()
    };
    let df = run(&m, &guards, &fast);
    assert!(
        df.stats.recentre_rounds <= fast.recentre_rounds,
        "{:?}",
        df.stats
    );
    check_decomposition(&m, &df, 30);
    // Deterministic whatever the thread count.
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut d = pool.install(|| run(&m, &guards, &Options::default()));
        d.timings = Default::default();
        serde_json::to_string(&d).expect("json")
    };
    assert_eq!(go(1), go(2));
}

#[test]
fn shared_tet_meshes_are_decomposed_and_certified() {
    for rel in ["tetmeshes/spot.ele", "tetmeshes/fandisk.vtk"] {
        let m = read_tets(rel);
        let (guards, _) = greedy_guards(&m, 200);
        let d = run(&m, &guards, &Options::default());
        println!(
            "{rel}: {} tets, {} guards -> {} parts, leftover rounds {}, {:.2} s",
            m.tets.len(),
            guards.len(),
            d.parts.len(),
            d.leftover_rounds,
            d.timings.total
        );
        check_decomposition(&m, &d, 12);
        // The certificates re-derive from the result's data alone.
        let again = decompose::certify_with_centres(
            &d.mesh,
            &d.part_of_tet,
            &d.guard_positions(),
            &d.centres(),
        )
        .expect("certify");
        assert!(again
            .iter()
            .all(|c| c.certified && c.centre_strict == Some(true)));
    }
}

#[test]
fn missing_shared_data_fails_loudly() {
    let r = std::panic::catch_unwind(|| shared("tetmeshes/no-such-mesh.mesh"));
    assert!(r.is_err());
    assert!(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/tetmeshes")).exists());
}
