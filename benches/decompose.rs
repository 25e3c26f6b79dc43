//! Star decomposition benchmark (paper Table 2: Rocker-arm, 130k tets, 72.3 s, 7 parts).
//!
//! Input: /work/shared/tetmeshes/rocker-arm.mesh (Medit, 132,510 tets). Guards: a stand-in
//! for the guarding stage (exact visibility from tet-centroid candidates to the boundary
//! vertices + greedy cover), computed once and *not* timed. Timed: `decompose` with the
//! default options (median of 3 runs), and one run of every variant of the growth (rule,
//! strictness, priority, merging) with its part count and repairs. Every figure is also given
//! as a ratio to a baseline measured in the same run: one pass of `TetMesh::adjacency()` over
//! the same mesh (median of 5), so the numbers survive a noisy shared machine.
//!
//! Also timed (median of 3): the fast setting, `recentre_later_rounds = 0` (recentring only
//! after the first growth); one run without relabelling (`relabel = false`) and one without
//! unblocking (`unblock = false`: recentring to the Chebyshev centre only), and one seeded by
//! the cover of the tets (`seed_candidates = 2000`, module doc of `decompose::seeds`).
//!
//! Run: `cargo bench --bench decompose` (`STARDEC_BENCH_QUICK=1` skips the variants).

#[path = "../tests/decompose_common/mod.rs"]
mod decompose_common;

use stardec::decompose::{self, Options, Priority, Rule};
use stardec::progress::Progress;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/tetmeshes/rocker-arm.mesh"
    );
    if !Path::new(path).exists() {
        eprintln!("benchmark data missing: {path} (the shared test data must be present)");
        std::process::exit(1);
    }
    let mesh = stardec::io::read_tet_mesh(Path::new(path)).expect("read rocker-arm.mesh");
    let prepared = stardec::pipeline::prepare(
        stardec::io::Input::Tets(mesh),
        &stardec::tetrahedralize::Options::default(),
    )
    .expect("valid tet mesh");
    let mesh = prepared.mesh;
    println!(
        "rocker-arm.mesh: {} vertices, {} tets, rayon threads {}",
        mesh.positions.len(),
        mesh.tets.len(),
        rayon::current_num_threads()
    );
    let t = Instant::now();
    let (guards, unseen) = decompose_common::greedy_guards(&mesh, 300);
    println!(
        "guards (stand-in guarding, not timed): {} ({} boundary vertices unseen by every candidate), {:.2} s",
        guards.len(),
        unseen,
        t.elapsed().as_secs_f64()
    );
    let base = median(
        (0..5)
            .map(|_| {
                let t = Instant::now();
                let a = mesh.adjacency().expect("adjacency");
                std::hint::black_box(&a);
                t.elapsed().as_secs_f64()
            })
            .collect(),
    );
    println!("baseline: TetMesh::adjacency() {:.4} s (median of 5)", base);
    let run = |opts: &Options| {
        let t = Instant::now();
        let d = decompose::decompose(&mesh, &guards, opts, &Progress::hidden()).expect("decompose");
        (t.elapsed().as_secs_f64(), d)
    };
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..3 {
        let (s, d) = run(&Options::default());
        times.push(s);
        last = Some(d);
    }
    let d = last.expect("ran");
    let t = median(times);
    let certified = d
        .parts
        .iter()
        .filter(|p| p.certificate.certified && p.certificate.centre_strict == Some(true))
        .count();
    println!(
        "default: {:.3} s (median of 3) = {:.1}x adjacency; {} guards -> {} parts ({:.2}x), leftover rounds {}, certified {}/{}",
        t,
        t / base,
        guards.len(),
        d.parts.len(),
        d.parts.len() as f64 / guards.len() as f64,
        d.leftover_rounds,
        certified,
        d.parts.len()
    );
    println!("  stats {:?}", d.stats);
    println!("  timings {:?}", d.timings);
    let relabelled = d.stats.relabelled_parts;
    let (parts_default, globals_default, recentred_default, first_default) = (
        d.parts.len(),
        d.stats.global_guards,
        d.stats.recentred_leftover_tets,
        d.stats.first_leftover_tets,
    );
    // The fast setting: recentring only after the first growth (target ≤ 2 s).
    let fast = Options {
        recentre_later_rounds: 0,
        ..Options::default()
    };
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..3 {
        let (s, d) = run(&fast);
        times.push(s);
        last = Some(d);
    }
    let d = last.expect("ran");
    let tf = median(times);
    assert!(d.parts.iter().all(|p| p.certificate.certified));
    println!(
        "fast (recentre_later_rounds 0): {:.3} s (median of 3) = {:.1}x adjacency, {:.2}x default; {} parts ({:.2}x guards), all certified; target ≤ 2 s {}",
        tf,
        tf / base,
        tf / t,
        d.parts.len(),
        d.parts.len() as f64 / guards.len() as f64,
        if tf <= 2.0 { "met" } else { "NOT met" }
    );
    // Without relabelling (module `relabel`): what it costs and what it gives.
    let (tn, d) = run(&Options {
        relabel: false,
        ..Options::default()
    });
    println!(
        "without relabelling (one run): {:.3} s = {:.2}x default; {} parts; relabelling dissolves {} parts in the default run",
        tn,
        tn / t,
        d.parts.len(),
        relabelled
    );
    // Without unblocking (recentring to the Chebyshev centre only): what it costs and gives.
    let (tu, du) = run(&Options {
        unblock: false,
        ..Options::default()
    });
    println!(
        "without unblocking (one run): {:.3} s = {:.2}x default; {} parts, {} global guards, {} tets left after the first growth's recentring (default run: {} parts, {} global guards, {} tets)",
        tu,
        tu / t,
        du.parts.len(),
        du.stats.global_guards,
        du.stats.recentred_leftover_tets,
        parts_default,
        globals_default,
        recentred_default
    );
    // Seeding by cover (2000 candidates): what it costs and gives, and its lower bound.
    let (tc, dc) = run(&Options {
        seed_candidates: 2000,
        ..Options::default()
    });
    println!(
        "seeded by cover (2000 candidates, one run): {:.3} s = {:.2}x default ({:.3} s choosing the seeds); {} parts; {} seeds of {} candidates ({} of them input guards), proven minimum: {} (lower bound {}), {} tets no candidate reaches; {} tets left after the first growth (default run: {} parts, {} tets)",
        tc,
        tc / t,
        dc.timings.seeds,
        dc.parts.len(),
        dc.stats.seeds,
        dc.stats.seed_candidates,
        dc.stats.input_seeds,
        dc.stats.seed_cover_optimal,
        dc.stats.seed_lower_bound,
        dc.stats.seed_uncoverable_tets,
        dc.stats.first_leftover_tets,
        parts_default,
        first_default
    );
    if std::env::var("STARDEC_BENCH_QUICK").is_ok() {
        return;
    }
    println!("\n| rule | strict | priority | merge | parts | parts/guards | leftover rounds | first leftover tets | repaired parts | repaired tets | s | x adjacency |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut variants = Vec::new();
    for rule in [Rule::Face, Rule::Vertex, Rule::FaceAndVertex] {
        variants.push((rule, true, Priority::Exclusive, true));
    }
    variants.push((Rule::Face, false, Priority::Exclusive, true));
    for pr in [
        Priority::CostDifference,
        Priority::Distance,
        Priority::Exclusive,
    ] {
        variants.push((Rule::Face, true, pr, false));
    }
    for (rule, strict, priority, merge) in variants {
        let opts = Options {
            rule,
            strict,
            priority,
            merge,
            ..Options::default()
        };
        let (s, d) = run(&opts);
        assert!(d.parts.iter().all(|p| p.certificate.certified));
        println!(
            "| {rule:?} | {strict} | {priority:?} | {merge} | {} | {:.2} | {} | {} | {} | {} | {:.2} | {:.1} |",
            d.parts.len(),
            d.parts.len() as f64 / guards.len() as f64,
            d.leftover_rounds,
            d.stats.first_leftover_tets,
            d.stats.repaired_parts,
            d.stats.repaired_tets,
            s,
            s / base
        );
    }
}
