//! Skeleton + candidates for every shared model: nodes, cycles, candidates, repairs needed
//! and time per model, with a baseline measured in the same run (one sparse Cholesky
//! factorization + solve of the normal-equation system of the first contraction step on the
//! full-resolution surface, i.e. one "plain sparse solve of the same size"), so figures are
//! comparable on a noisy machine. Coverage (visibility of all candidates + repair) is timed
//! separately: its cost is the visibility engine's.
//!
//! Run: `cargo bench --bench skeleton` (all models) or
//! `STARDEC_BENCH_MODELS=armadillo,spot cargo bench --bench skeleton`.
//! Fails if ../shared/models is missing.

use stardec::progress::Progress;
use stardec::skeleton::{self, ensure_coverage, mcf, remesh, CandidateOptions, Options};
use std::path::Path;
use std::time::Instant;

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");
const ALL: [&str; 8] = [
    "armadillo",
    "bunny",
    "horse",
    "rocker-arm",
    "cheburashka",
    "fandisk",
    "homer",
    "spot",
];

/// Seconds of one plain solve of the first contraction step's system (symbolic + numeric
/// Cholesky + solve), on a fresh meso mesh of the surface.
fn baseline_solve(surface: &stardec::Surface) -> f64 {
    let n = surface.positions.len();
    let ids: Vec<u32> = (0..n as u32).collect();
    let mut m = remesh::MesoMesh::new(
        surface.positions.clone(),
        surface.triangles.clone(),
        &ids,
        vec![None; n],
    );
    let diag = surface.bbox().diagonal();
    let p = mcf::McfParams {
        max_angle: 110f64.to_radians(),
        omega_h: 0.1,
        omega_p: 0.2,
        medially_centered: false,
        area_variation_factor: 1e-4,
        max_iterations: 1,
        min_edge_length: 0.002 * diag,
        zero: 1e-7 * diag,
    };
    let t = Instant::now();
    mcf::Solver::default()
        .step(&mut m, &p)
        .expect("baseline solve");
    t.elapsed().as_secs_f64()
}

fn main() {
    let dir = Path::new(MODELS);
    assert!(
        dir.is_dir(),
        "shared models not found at {MODELS}: the benchmark needs /work/shared/models"
    );
    let filter = std::env::var("STARDEC_BENCH_MODELS").ok();
    let models: Vec<&str> = ALL
        .iter()
        .copied()
        .filter(|m| {
            filter
                .as_ref()
                .map_or(true, |f| f.split(',').any(|x| x == *m))
        })
        .collect();
    println!(
        "| model | verts | nodes | edges | cycles | iters | candidates | unseen | repairs | skeleton s | candidates s | skel+cand s | baseline solve s | (skel+cand) / baseline | coverage s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let progress = Progress::hidden();
    for name in models {
        let path = dir.join(format!("{name}.obj"));
        let surface = stardec::io::read_surface(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let base = baseline_solve(&surface);
        let t0 = Instant::now();
        let sk = skeleton::skeletonize(&surface, &Options::default(), &progress)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let t_sk = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let mut c = skeleton::candidates(
            &surface,
            Some(&sk),
            None,
            &CandidateOptions::default(),
            &progress,
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let t_c = t1.elapsed().as_secs_f64();
        let n_initial = c.len();
        let t2 = Instant::now();
        let (m, rep) = ensure_coverage(&surface, &mut c, None, &Default::default(), &progress)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let t_cov = t2.elapsed().as_secs_f64();
        assert!(m.unseen_vertices().is_empty());
        let iters: usize = sk.stats.contraction.iter().map(|s| s.iterations).sum();
        let total = t_sk + t_c;
        println!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.3} | {:.1} | {:.2} |",
            surface.positions.len(),
            sk.nodes.len(),
            sk.edges.len(),
            sk.cycle_count(),
            iters,
            n_initial,
            rep.unseen_initially,
            rep.added,
            t_sk,
            t_c,
            total,
            base,
            total / base,
            t_cov
        );
        if std::env::var("STARDEC_BENCH_VERBOSE").is_ok() {
            for (i, h) in sk.stats.contraction[0].history.iter().enumerate() {
                eprintln!(
                    "{i:4} free {:6} verts {:6} coll {:5} split {:5} fixed+ {:5} area {:.4e}",
                    h.free, h.vertices, h.collapses, h.splits, h.newly_fixed, h.area
                );
            }
            let mut st = sk.stats.clone();
            for c in &mut st.contraction {
                c.history.clear();
            }
            eprintln!("{name}: {st:#?}");
            eprintln!("{name}: {:?}", c.stats);
        }
    }
}
