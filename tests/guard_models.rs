//! Guarding a shared model end to end (TetGen → tet-vertex candidates → exact visibility →
//! guard): the ILP after reductions is proven optimal and equals HiGHS on the unreduced
//! matrix; greedy and HILP are valid covers no smaller than it; every bound is below it.
//! Reads ../shared/models and fails with a clear message when it is absent.

use stardec::guard::{self, GuardGeometry, Method, Options, ReduceOptions, Status};
use stardec::mesh::Point;
use stardec::progress::Progress;
use stardec::{tetrahedralize, visibility};
use std::path::Path;

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

#[test]
fn spot_ilp_is_optimal_and_bounds_hold() {
    let path = Path::new(MODELS).join("spot.obj");
    assert!(
        path.is_file(),
        "shared model {} not found: this test needs /work/shared/models",
        path.display()
    );
    let surface = stardec::io::read_surface(&path).expect("spot.obj reads");
    let mesh = tetrahedralize::tetrahedralize(
        &surface,
        &tetrahedralize::Options {
            max_volume: tetrahedralize::MaxVolume::FractionOfSolid(1.0 / 5000.0),
            ..Default::default()
        },
    )
    .expect("spot tetrahedralizes");
    let nb = surface.positions.len();
    // Every 4th interior (Steiner) vertex as a candidate.
    let mut cands: Vec<Point> = mesh.positions[nb..].iter().step_by(4).copied().collect();
    // One point inside an incident tet of each boundary vertex: every vertex is then seen.
    let vt = mesh.vertex_tets();
    for v in (0..nb).step_by(97) {
        let t = vt.row(v)[0] as usize;
        let c = mesh.corners(t);
        cands.push([0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4.0));
    }
    let m = visibility::compute(
        &surface,
        &cands,
        &visibility::Options::default(),
        &Progress::hidden(),
    );
    let unseen = m.unseen_vertices();
    let m = if unseen.is_empty() {
        m
    } else {
        for &v in &unseen {
            let t = vt.row(v as usize)[0] as usize;
            let c = mesh.corners(t);
            cands.push([0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4.0));
        }
        visibility::compute(
            &surface,
            &cands,
            &visibility::Options::default(),
            &Progress::hidden(),
        )
    };
    assert!(m.unseen_vertices().is_empty());
    let opts = |method| Options {
        method,
        time_limit: Some(120.0),
        ..Default::default()
    };
    let ilp = guard::guard(&m, &opts(Method::Ilp), &Progress::hidden()).unwrap();
    assert_eq!(ilp.status, Status::Optimal);
    assert!(m.covers(&ilp.guards));
    let r = ilp.reduction.as_ref().unwrap();
    assert!(
        r.after.nnz * 10 < r.initial.nnz,
        "reductions shrink a real matrix"
    );
    // Independent reference: HiGHS on the whole, unreduced matrix.
    let plain = guard::guard(
        &m,
        &Options {
            reduce: ReduceOptions::none(),
            ..opts(Method::Ilp)
        },
        &Progress::hidden(),
    )
    .unwrap();
    assert_eq!(plain.status, Status::Optimal);
    assert_eq!(plain.objective, ilp.objective);

    let greedy = guard::guard(&m, &opts(Method::Greedy), &Progress::hidden()).unwrap();
    assert!(greedy.objective >= ilp.objective);
    assert!(greedy.lower_bound <= ilp.objective);
    let geometry = GuardGeometry {
        surface: &surface,
        candidates: &cands,
        candidate_graph: None,
    };
    let mut hopts = opts(Method::Hilp);
    hopts.hilp.coarsest = 1000;
    hopts.hilp.step = 1000;
    let hilp = guard::guard_with_geometry(&m, &geometry, &hopts, &Progress::hidden()).unwrap();
    assert!(m.covers(&hilp.guards));
    assert!(hilp.objective >= ilp.objective);
    assert!(hilp.lower_bound <= ilp.objective);
    assert!(hilp.levels.len() >= 2, "{} levels", hilp.levels.len());
    assert!(guard::lower_bound(&m, &opts(Method::Ilp)).unwrap() <= ilp.objective);
}
