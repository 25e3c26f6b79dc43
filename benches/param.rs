//! Ball-map throughput on a 130k-tet model (target: all parts ≤ 5 s on 2 cores).
//!
//! (0) comes first: frame invariance. A generated solid (a Kuhn-grid ball squashed to an
//! ellipsoid 1 × 0.5 × 0.3, one star part, guard at the centre) and its copies translated by
//! 1e3 and 1e6 and scaled by 1e-3 and 1e3 are mapped; the repaired tets and the ball-map time
//! of each copy are reported as ratios to the origin copy's, measured in the same run, and
//! written to `benches/RESULTS.md` (the param section). `STARDEC_BENCH_FRAME_ONLY=1` stops
//! after (0).
//!
//! (0b) the same for the whole pipeline: the ellipsoid as a surface, tetrahedralized, guarded
//! and decomposed per copy (untimed; tets, guards and parts reported), then the ball maps of
//! all its parts timed. `STARDEC_BENCH_QUICK=1` uses a coarser TetGen volume bound.
//!
//! (0c) the same with copies exact in binary (coordinates on a 2⁻²⁰ grid, translations by
//! 1e3 and 1e6, scalings by 2^∓10): every copy gives TetGen the same local-frame input.
//!
//! (c) comes first and is the real case: the shared models rocker-arm (125k tets) and bunny
//! (146k tets) run through the pipeline up to the decomposition (untimed), then the ball maps
//! of all their parts are timed, against a baseline measured in the same run (one exact
//! orientation pass over every tet of the decomposition mesh).
//!
//! Synthetic meshes (Kuhn grids, no shared data needed): (a) one star part, the blob
//! deformed 28³-cell cube (131,712 tets); (b) the same volume as 8 parts (octants of the
//! cube, 14³ cells each, guard at each octant's centre), mapped in parallel over parts as the
//! pipeline will. Baselines measured in the same run: the FEM variant on the same mesh, and a
//! plain evaluation pass of the fitted field at every vertex. Figures are printed as times
//! and ratios to the baselines (the machine is shared; ratios are the stable figures).

#[path = "results/mod.rs"]
mod results;

use rayon::prelude::*;
use stardec::param::{ball_map, fem_ball_map, grid, Options};
use std::time::Instant;

/// A map of coordinates (a translation or a scaling of every axis).
type Frame = Box<dyn Fn(f64) -> f64>;

fn time<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

/// (c) Every part of a shared model, mapped as `stardec run` maps them.
fn real_model(name: &str, opt: &Options) -> String {
    use stardec::geometry::predicates::{orient3d, Sign};
    use stardec::pipeline::{self, RunOptions, Stage};
    let path = format!("{}/../shared/models/{name}.obj", env!("CARGO_MANIFEST_DIR"));
    assert!(
        std::path::Path::new(&path).exists(),
        "benchmark data missing: {path} (the shared test data must be present)"
    );
    let input = stardec::io::read(std::path::Path::new(&path)).expect("read model");
    let run_opts = RunOptions {
        until: Some(Stage::Decompose),
        ..RunOptions::default()
    };
    let progress = stardec::progress::Progress::hidden();
    let run = pipeline::run(input, &run_opts, &progress).expect("pipeline");
    let d = run.decomposition.as_ref().expect("decomposition");
    let guard_vertex: Vec<u32> = d.parts.iter().map(|p| p.guard_vertex).collect();
    let (positive, t_base) = time(|| {
        d.mesh
            .tets
            .par_iter()
            .filter(|t| {
                let c = |i: usize| &d.mesh.positions[t[i] as usize];
                orient3d(c(0), c(1), c(2), c(3)) == Sign::Positive
            })
            .count()
    });
    assert_eq!(positive, d.mesh.tets.len());
    let unsmoothed = Options {
        smooth: false,
        ..opt.clone()
    };
    let (plain, t_plain) = time(|| {
        pipeline::ball_maps(
            &d.mesh,
            &d.part_of_tet,
            &guard_vertex,
            &unsmoothed,
            &progress,
        )
        .expect("ball maps")
    });
    let (maps, t_maps) = time(|| {
        pipeline::ball_maps(&d.mesh, &d.part_of_tet, &guard_vertex, opt, &progress)
            .expect("ball maps")
    });
    let min_sj = |m: &[pipeline::PartMap]| {
        m.iter()
            .map(|m| m.map.distortion.scaled_jacobian.min)
            .fold(f64::INFINITY, f64::min)
    };
    let row = format!(
        "| {name} | {} | {} | {:.2e} | {:.2e} | {t_plain:.2} | {t_maps:.2} | {:.2} |\n",
        d.mesh.tets.len(),
        maps.len(),
        min_sj(&plain),
        min_sj(&maps),
        t_maps / t_plain
    );
    let ok = maps.iter().filter(|m| m.map.success).count();
    let inv0: usize = maps.iter().map(|m| m.map.initial_inverted).sum();
    let splits: usize = maps.iter().map(|m| m.map.splits.len()).sum();
    let slowest = maps
        .iter()
        .max_by(|a, b| a.map.seconds.total_cmp(&b.map.seconds))
        .expect("parts");
    println!(
        "{name}: {} tets, {} parts: ball maps {t_maps:.2} s ({ok}/{} bijective, {inv0} inverted before fixes, {splits} edges split; slowest part {} with {} tets, {:.2} s); orientation pass {t_base:.4} s; ratio {:.0}; target ≤ 5 s {}",
        d.mesh.tets.len(),
        maps.len(),
        maps.len(),
        slowest.part,
        slowest.mesh.tets.len(),
        slowest.map.seconds,
        t_maps / t_base,
        if t_maps <= 5.0 { "met" } else { "NOT met" }
    );
    assert_eq!(ok, maps.len(), "{name}: a part map failed");
    row
}

/// (0) The same solid at the origin, translated and scaled: repaired tets and time as ratios
/// to the origin copy (median of 3 timings each).
fn frame_invariance(opt: &Options) -> String {
    use stardec::mesh::{Point, TetMesh};
    let (ball, g) = grid::ball(16).expect("ball");
    let part = grid::deform(&ball, |p: &Point| [p[0], 0.5 * p[1], 0.3 * p[2]]).expect("ellipsoid");
    let copy = |f: &dyn Fn(f64) -> f64| -> TetMesh {
        let mut m = part.clone();
        for p in &mut m.positions {
            *p = [f(p[0]), f(p[1]), f(p[2])];
        }
        m
    };
    let cases: [(&str, Frame); 5] = [
        ("origin", Box::new(|x| x)),
        ("translated by 1e3", Box::new(|x| x + 1e3)),
        ("translated by 1e6", Box::new(|x| x + 1e6)),
        ("scaled by 1e-3", Box::new(|x| x * 1e-3)),
        ("scaled by 1e3", Box::new(|x| x * 1e3)),
    ];
    let mut rows = Vec::new();
    for (name, f) in &cases {
        let p = copy(f.as_ref());
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..3 {
            let (m, t) = time(|| ball_map(&p, g, opt).expect("ball_map"));
            times.push(t);
            last = Some(m);
        }
        times.sort_by(|a, b| a.total_cmp(b));
        let m = last.expect("three runs");
        rows.push((
            *name,
            m.initial_inverted + m.initial_flat,
            times[1],
            m.success,
            format!("{:?}", m.construction),
        ));
    }
    let (r0, t0) = (rows[0].1.max(1) as f64, rows[0].2);
    let mut out = format!(
        "Frame invariance: ellipsoid (Kuhn-grid ball 16, squashed 1 × 0.5 × 0.3), {} tets, one part, {} threads; ratios to the origin copy of the same run (time: median of 3).\n\n| copy | repaired tets | ratio | ball-map time (s) | ratio | bijective | construction |\n|---|---|---|---|---|---|---|\n",
        part.tets.len(),
        rayon::current_num_threads()
    );
    for (name, n, t, ok, c) in &rows {
        out += &format!(
            "| {name} | {n} | {:.2} | {t:.3} | {:.2} | {ok} | {c} |\n",
            *n as f64 / r0,
            t / t0
        );
    }
    print!("{out}");
    for (name, _, _, ok, _) in &rows {
        assert!(ok, "{name}: not bijective");
    }
    out
}

/// (0b) The whole pipeline on the issue-24 ellipsoid surface (icosphere 3, 1 × 0.5 × 0.3) and
/// its translated and scaled copies: tets, guards and parts (untimed stages), then the ball
/// maps of all parts timed (median of 3), as ratios to the origin copy's in the same run.
fn pipeline_frame_invariance(opt: &Options) -> String {
    let cases: [(&str, Frame); 5] = [
        ("origin", Box::new(|x| x)),
        ("translated by 1e3", Box::new(|x| x + 1e3)),
        ("translated by 1e6", Box::new(|x| x + 1e6)),
        ("scaled by 1e-3", Box::new(|x| x * 1e-3)),
        ("scaled by 1e3", Box::new(|x| x * 1e3)),
    ];
    pipeline_copies(
        opt,
        &|x| x,
        &cases,
        "Pipeline frame invariance: ellipsoid surface (icosphere 3, 1 × 0.5 × 0.3, 1,280 triangles)",
    )
}

/// (0c) As (0b), with copies that are exact in binary: the ellipsoid's coordinates rounded
/// to multiples of 2⁻²⁰, translated by 1e3 and 1e6 (exact: at most 40 significant bits) and
/// scaled by 2⁻¹⁰ and 2¹⁰ (the powers of two nearest 1e∓3). Every copy then has the same
/// coordinates in its local frame (centred, scaled by a power of two), so TetGen meshes the
/// same input; what differs is only the rounding of the Steiner points mapped back to each
/// copy's place. A decimal scaling (1e-3) cannot be exact in binary, which is why (0b)'s
/// copies get TetGen meshes that differ by up to 0.5 % in tets.
fn pipeline_exact_copies(opt: &Options) -> String {
    let q = 2f64.powi(20);
    let cases: [(&str, Frame); 5] = [
        ("origin", Box::new(|x| x)),
        ("translated by 1e3", Box::new(|x| x + 1e3)),
        ("translated by 1e6", Box::new(|x| x + 1e6)),
        ("scaled by 2^-10", Box::new(|x| x * 2f64.powi(-10))),
        ("scaled by 2^10", Box::new(|x| x * 2f64.powi(10))),
    ];
    pipeline_copies(
        opt,
        &move |x: f64| (x * q).round() / q,
        &cases,
        "Pipeline frame invariance, copies exact in binary: the same ellipsoid, coordinates rounded to multiples of 2^-20",
    )
}

/// The pipeline on the issue-24 ellipsoid surface with `snap` applied to its coordinates, and
/// on its copies `cases` (the first the origin): see (0b).
fn pipeline_copies(
    opt: &Options,
    snap: &dyn Fn(f64) -> f64,
    cases: &[(&str, Frame)],
    title: &str,
) -> String {
    use stardec::pipeline::{self, RunOptions, Stage};
    use stardec::tetrahedralize::{MaxVolume, Options as TetOptions};
    let quick = std::env::var_os("STARDEC_BENCH_QUICK").is_some();
    let fraction = if quick { 1.0 / 8_000.0 } else { 1.0 / 60_000.0 };
    let progress = stardec::progress::Progress::hidden();
    let mut rows = Vec::new();
    for (name, f) in cases {
        let mut s = stardec::shapes::ellipsoid(3, [1.0, 0.5, 0.3]);
        for p in &mut s.positions {
            *p = p.map(snap).map(f.as_ref());
        }
        let run_opts = RunOptions {
            tetrahedralize: TetOptions {
                max_volume: MaxVolume::FractionOfSolid(fraction),
                ..TetOptions::default()
            },
            until: Some(Stage::Decompose),
            ..RunOptions::default()
        };
        let run =
            pipeline::run(stardec::io::Input::Surface(s), &run_opts, &progress).expect("pipeline");
        let d = run.decomposition.as_ref().expect("decomposition");
        let guard_vertex: Vec<u32> = d.parts.iter().map(|p| p.guard_vertex).collect();
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..3 {
            let (m, t) = time(|| {
                pipeline::ball_maps(&d.mesh, &d.part_of_tet, &guard_vertex, opt, &progress)
                    .expect("ball maps")
            });
            times.push(t);
            last = Some(m);
        }
        times.sort_by(|a, b| a.total_cmp(b));
        let maps = last.expect("three runs");
        let repaired: usize = maps
            .iter()
            .map(|m| m.map.initial_inverted + m.map.initial_flat)
            .sum();
        let ok = maps.iter().filter(|m| m.map.success).count();
        rows.push((
            *name,
            d.mesh.tets.len(),
            run.guards.as_ref().map_or(0, |g| g.guards.len()),
            maps.len(),
            repaired,
            times[1],
            ok == maps.len(),
        ));
    }
    let (r0, t0) = (rows[0].4.max(1) as f64, rows[0].5);
    let mut out = format!(
        "{title}; TetGen volume bound 1/{:.0} of the solid, whole pipeline; ball maps of all parts timed (median of 3), {} threads; ratios to the origin copy of the same run.\n\n| copy | tets | guards | parts | repaired tets | ratio | ball-map time (s) | ratio | bijective |\n|---|---|---|---|---|---|---|---|---|\n",
        1.0 / fraction,
        rayon::current_num_threads()
    );
    for (name, tets, guards, parts, n, t, ok) in &rows {
        out += &format!(
            "| {name} | {tets} | {guards} | {parts} | {n} | {:.2} | {t:.3} | {:.2} | {ok} |\n",
            *n as f64 / r0,
            t / t0
        );
    }
    print!("{out}");
    for (name, .., ok) in &rows {
        assert!(ok, "{name}: a part is not bijective");
    }
    out
}

/// Replace the param section of `benches/RESULTS.md` with `body`.
fn write_results(body: &str) {
    results::write_section("param", "param (`cargo bench --bench param`)", body);
}

fn main() {
    let opt = Options::default();
    println!("threads: {}", rayon::current_num_threads());

    // (0) frame invariance.
    let frame = frame_invariance(&opt);
    let pipeline_frame = pipeline_frame_invariance(&opt);
    let exact = pipeline_exact_copies(&opt);
    let pipeline_frame = format!("{pipeline_frame}\n{exact}");
    write_results(&format!("{frame}\n{pipeline_frame}"));
    if std::env::var_os("STARDEC_BENCH_FRAME_ONLY").is_some() {
        return;
    }

    // (c) real models, with and without smoothing in the same run.
    let mut smoothing = String::from(
        "Smoothing of the worst tets (shared models through the pipeline; ball maps of all parts without, then with smoothing, same run).\n\n| model | tets | parts | min scaled Jacobian, unsmoothed | smoothed | time unsmoothed (s) | smoothed (s) | ratio |\n|---|---|---|---|---|---|---|---|\n",
    );
    for name in ["rocker-arm", "bunny"] {
        smoothing += &real_model(name, &opt);
    }
    write_results(&format!("{frame}\n{pipeline_frame}\n{smoothing}"));

    // (a) one 130k-tet star part.
    let (part, g) = grid::star_blob(28, 0.15).expect("blob");
    println!(
        "single part: {} tets, {} vertices",
        part.tets.len(),
        part.positions.len()
    );
    let (m, t_mfs) = time(|| ball_map(&part, g, &opt).expect("ball_map"));
    let (f, t_fem) = time(|| fem_ball_map(&part, g, &opt).expect("fem_ball_map"));
    let field = m.field.clone().expect("field");
    let (sum, t_eval) = time(|| part.positions.par_iter().map(|p| field.w(p)).sum::<f64>());
    assert!(sum.is_finite());
    println!(
        "  MFS ball_map   {t_mfs:.3} s  (success {}, inverted {}→{}, sources {}, residual max {:.2e} mean {:.2e})",
        m.success,
        m.initial_inverted,
        m.inverted,
        m.sources,
        m.residuals.map_or(0.0, |r| r.held_out_max),
        m.residuals.map_or(0.0, |r| r.held_out_mean)
    );
    println!(
        "  FEM ball_map   {t_fem:.3} s  (success {}, inverted {}→{}, splits {})",
        f.success,
        f.initial_inverted,
        f.inverted,
        f.splits.len()
    );
    println!(
        "  field eval pass {t_eval:.3} s ({} vertices, {} sources)",
        part.positions.len(),
        m.sources
    );
    println!(
        "  ratio MFS/FEM {:.2}, MFS/eval {:.1}",
        t_mfs / t_fem,
        t_mfs / t_eval
    );
    assert!(m.success, "single part map failed");

    // (b) 8 parts of 16k tets, in parallel over parts.
    let parts: Vec<_> = (0..8)
        .map(|k| {
            let lo = [
                if k & 1 == 0 { -1.0 } else { 0.0 },
                if k & 2 == 0 { -1.0 } else { 0.0 },
                if k & 4 == 0 { -1.0 } else { 0.0 },
            ];
            let hi = [lo[0] + 1.0, lo[1] + 1.0, lo[2] + 1.0];
            let mesh = stardec::shapes::kuhn_grid([14; 3], lo, hi, |_| true);
            let c = [lo[0] + 0.5, lo[1] + 0.5, lo[2] + 0.5];
            let g = grid::vertex_at(&mesh, &c).expect("octant centre vertex");
            (mesh, g)
        })
        .collect();
    let tets: usize = parts.iter().map(|p| p.0.tets.len()).sum();
    let (maps, t_parts) = time(|| {
        parts
            .par_iter()
            .map(|(p, g)| ball_map(p, *g, &opt).expect("part ball_map"))
            .collect::<Vec<_>>()
    });
    let (fems, t_parts_fem) = time(|| {
        parts
            .par_iter()
            .map(|(p, g)| fem_ball_map(p, *g, &opt).expect("part fem"))
            .collect::<Vec<_>>()
    });
    let ok = maps.iter().filter(|m| m.success).count();
    let inv0: usize = maps.iter().map(|m| m.initial_inverted).sum();
    let fem_inv0: usize = fems.iter().map(|m| m.initial_inverted).sum();
    let fem_inv: usize = fems.iter().map(|m| m.inverted).sum();
    println!("8 parts: {tets} tets");
    for (k, m) in maps.iter().enumerate() {
        println!(
            "  part {k}: {} tets, sources {}, residual max {:.2e} mean {:.2e}, {:.3} s (alone, in parallel)",
            m.tets.len(),
            m.sources,
            m.residuals.map_or(0.0, |r| r.held_out_max),
            m.residuals.map_or(0.0, |r| r.held_out_mean),
            m.seconds
        );
    }
    println!("  MFS all parts  {t_parts:.3} s  ({ok}/8 success, {inv0} inverted before fixes)");
    println!(
        "  FEM all parts  {t_parts_fem:.3} s  ({fem_inv0} inverted before fixes, {fem_inv} after)"
    );
    println!("  ratio MFS/FEM {:.2}", t_parts / t_parts_fem);
    println!(
        "target: ≤ 5 s for a 130k-tet model: single part {} ({t_mfs:.2} s), 8 parts {} ({t_parts:.2} s)",
        if t_mfs <= 5.0 { "met" } else { "NOT met" },
        if t_parts <= 5.0 { "met" } else { "NOT met" }
    );
    assert_eq!(ok, 8, "a part map failed");
}
