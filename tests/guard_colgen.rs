//! Column generation ([`stardec::guard::colgen`]): on solids with known minimum guard counts
//! the generated candidates reach the minimum (built-in cube, L-block, square frame, combs,
//! and a square frame written as a CSG kernel writes it); from a fixed set that cannot reach
//! it, pricing finds the missing points; every priced point is strictly inside, every cover
//! is re-verified against exact visibility of every boundary vertex, and the result is the
//! same with 1 and 2 threads.

#[path = "guard_common/mod.rs"]
mod guard_common;

use stardec::geometry::locate::Location;
use stardec::guard::{self, ColgenOptions, Options, Status};
use stardec::io::Input;
use stardec::pipeline::{self, RunOptions, Stage};
use stardec::progress::Progress;
use stardec::visibility::{self, Scene};
use stardec::{shapes, Point, Surface};

/// Every boundary vertex seen by some guard, by single exact queries (the BVH path, not the
/// matrix).
fn assert_guards_see_everything(name: &str, surface: &Surface, guards: &[Point]) {
    let scene = Scene::new(surface);
    for v in 0..surface.positions.len() as u32 {
        assert!(
            guards.iter().any(|g| scene.sees_vertex(g, v)),
            "{name}: vertex {v} unseen by the guards {guards:?}"
        );
    }
}

fn guard_run(surface: Surface) -> pipeline::Run {
    let opts = RunOptions {
        column_generation: Some(ColgenOptions::default()),
        until: Some(Stage::Guard),
        ..Default::default()
    };
    pipeline::run(Input::Surface(surface), &opts, &Progress::hidden()).unwrap()
}

#[test]
fn generated_candidates_reach_the_known_minimum() {
    let cases: Vec<(&str, Surface, usize)> = vec![
        ("cube", shapes::cube(2), 1),
        ("l-block", shapes::l_block(2), 1),
        ("square-frame", shapes::square_frame(2), 2),
        ("csg-square-frame", guard_common::csg_square_frame(), 2),
        ("comb-3", shapes::comb(3, 1), 3),
        ("comb-5", shapes::comb(5, 1), 5),
    ];
    for (name, surface, known) in cases {
        let run = guard_run(surface);
        let g = run.guards.as_ref().unwrap();
        assert_eq!(g.objective, known, "{name}: guards");
        assert_eq!(g.status, Status::Optimal, "{name}");
        let cg = run.column_generation.as_ref().unwrap();
        assert_eq!(cg.ilp_status, Some(Status::Optimal), "{name}");
        assert!(
            cg.lp_bound <= known as f64 + 1e-9,
            "{name}: LP bound {}",
            cg.lp_bound
        );
        let cands = run.candidates.as_ref().unwrap();
        assert_eq!(
            cands.points.len(),
            cg.initial_columns + cg.generated_columns,
            "{name}"
        );
        assert_guards_see_everything(name, &run.boundary.surface, &run.guard_points());
    }
}

#[test]
fn pricing_finds_the_points_a_fixed_set_lacks() {
    // The built-in frame's four arm midpoints: each sees only its own arm and the corner
    // blocks next to it, so all four are needed; two points of opposite corner blocks
    // suffice, and pricing must find them in the continuous interior.
    let surface = shapes::square_frame(2);
    let fixed: Vec<Point> = vec![
        [1.5, 0.5, 0.5],
        [2.5, 1.5, 0.5],
        [1.5, 2.5, 0.5],
        [0.5, 1.5, 0.5],
    ];
    let vis = visibility::Options::default();
    let m = visibility::compute(&surface, &fixed, &vis, &Progress::hidden());
    let opts = Options {
        time_limit: None,
        ..Default::default()
    };
    let before = guard::guard(&m, &opts, &Progress::hidden()).unwrap();
    assert_eq!(before.objective, 4, "the fixed set needs all four");
    let scene = Scene::new(&surface);
    let g = guard::colgen::generate(
        &surface,
        &scene,
        &fixed,
        &m,
        &ColgenOptions::default(),
        &Progress::hidden(),
    )
    .unwrap();
    assert!(g.report.generated_columns > 0);
    assert_eq!(g.matrix.n_candidates, 4 + g.points.len());
    for p in &g.points {
        assert_eq!(scene.locator().locate(p), Location::Inside, "{p:?}");
    }
    // Each priced column is the exact visibility of its point.
    let again = visibility::compute(&surface, &g.points, &vis, &Progress::hidden());
    for (i, _) in g.points.iter().enumerate() {
        assert_eq!(g.matrix.seen_by(4 + i), again.seen_by(i));
    }
    let after = guard::guard(&g.matrix, &opts, &Progress::hidden()).unwrap();
    assert_eq!(after.objective, 2, "{:?}", g.report);
    let mut all = fixed.clone();
    all.extend(g.points.iter().copied());
    let guards: Vec<Point> = after.guards.iter().map(|&c| all[c as usize]).collect();
    assert_guards_see_everything("frame from arm midpoints", &surface, &guards);
    // The bound is over the generated columns: no cover drawn from them beats it.
    assert!(g.report.lp_bound <= after.objective as f64 + 1e-9);
    assert!(g.report.lp_integer_bound <= after.objective);
}

#[test]
fn generation_is_the_same_with_one_and_two_threads() {
    let run_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let run = guard_run(shapes::comb(4, 1));
                let c = run.candidates.unwrap();
                let bits: Vec<[u64; 3]> = c.points.iter().map(|p| p.map(f64::to_bits)).collect();
                let mut report = run.column_generation.unwrap();
                report.seconds = 0.0;
                for r in &mut report.rounds {
                    r.step_seconds = [0.0; 3];
                }
                (bits, run.guards.unwrap().guards, report)
            })
    };
    assert_eq!(run_with(1), run_with(2));
}

#[test]
fn mismatched_inputs_are_an_error_not_a_panic() {
    let surface = shapes::cube(1);
    let pts = vec![[0.5, 0.5, 0.5]];
    let m = visibility::compute(
        &surface,
        &pts,
        &visibility::Options::default(),
        &Progress::hidden(),
    );
    let scene = Scene::new(&surface);
    let opts = ColgenOptions::default();
    // One point too many for the matrix, and a scene of another surface.
    let two = vec![pts[0], pts[0]];
    assert!(
        guard::colgen::generate(&surface, &scene, &two, &m, &opts, &Progress::hidden()).is_err()
    );
    let other = Scene::new(&shapes::l_block(1));
    assert!(
        guard::colgen::generate(&surface, &other, &pts, &m, &opts, &Progress::hidden()).is_err()
    );
    // A matching input works, and the convex cube needs nothing priced.
    let g =
        guard::colgen::generate(&surface, &scene, &pts, &m, &opts, &Progress::hidden()).unwrap();
    assert_eq!(g.report.generated_columns, 0);
    assert_eq!(g.report.stopped, "no column prices out");
}

#[test]
fn grown_patches_find_one_guard_for_a_star_shaped_solid() {
    // A 3D cross: the unit cube with a unit-cube arm on each face. Its kernel is the open
    // central cube, so one point sees everything; the six arm midpoints each see their own
    // bar whole and need three. Only the grown-patch generator is on: the kernel of the
    // patch grown from a weighted vertex over the whole surface is the central cube.
    let mut boxes = vec![[[0, 0, 0], [1, 1, 1]]];
    for k in 0..3 {
        for s in [-1, 1] {
            let mut lo = [0, 0, 0];
            let mut hi = [1, 1, 1];
            lo[k] = if s < 0 { -1 } else { 1 };
            hi[k] = lo[k] + 1;
            boxes.push([lo, hi]);
        }
    }
    let surface = shapes::voxel_union(&boxes, 1);
    let fixed: Vec<Point> = (0..3)
        .flat_map(|k| {
            [-0.5, 1.5].map(|c| {
                let mut p = [0.5; 3];
                p[k] = c;
                p
            })
        })
        .collect();
    let vis = visibility::Options::default();
    let m = visibility::compute(&surface, &fixed, &vis, &Progress::hidden());
    let opts = Options {
        time_limit: None,
        ..Default::default()
    };
    assert_eq!(
        guard::guard(&m, &opts, &Progress::hidden())
            .unwrap()
            .objective,
        3
    );
    let scene = Scene::new(&surface);
    let only_grown = |grown: usize| ColgenOptions {
        move_starts: 0,
        merge_columns: 0,
        patch_seeds: 0,
        grown_patch_seeds: grown,
        ..Default::default()
    };
    let none = guard::colgen::generate(
        &surface,
        &scene,
        &fixed,
        &m,
        &only_grown(0),
        &Progress::hidden(),
    )
    .unwrap();
    assert_eq!(none.report.generated_columns, 0, "no generator, no column");
    let g = guard::colgen::generate(
        &surface,
        &scene,
        &fixed,
        &m,
        &only_grown(4),
        &Progress::hidden(),
    )
    .unwrap();
    let after = guard::guard(&g.matrix, &opts, &Progress::hidden()).unwrap();
    assert_eq!(after.objective, 1, "{:?}", g.report);
    let mut all = fixed.clone();
    all.extend(g.points.iter().copied());
    let guards: Vec<Point> = after.guards.iter().map(|&c| all[c as usize]).collect();
    assert_guards_see_everything("3D cross", &surface, &guards);
}
