//! Table 1 of the paper on the shared models: #Tet, #B-Vert, candidates, guards by ILP,
//! greedy and HILP, the proven lower bound, and the time of each method (visibility time
//! separate), as Markdown on standard output and JSON in `target/bench-guard.json`.
//!
//! Pipeline per model: TetGen (boundary kept) → candidates → exact visibility with coverage
//! repair (`skeleton::ensure_coverage`) → guarding, with the candidates' graph as HILP's
//! neighbourhoods. One table per candidate source: `skeleton` (the paper's: skeleton nodes and
//! edge samples, ~1000) and `tet` (every k-th interior tet-mesh vertex, ~1000, plus a point
//! inside an incident tet of each vertex none sees — such a point sees it; HILP then uses
//! nearest candidates). Tet vertices are spread through the volume rather than on the medial
//! axis, so their visibility is less nested and the set-cover instances are much harder.
//! `both` is their union (~2000 candidates, 7–13M visible pairs: the regime of the brief's
//! 20k × 2k, 10^7-nonzero target). `generated`: the skeleton's candidates, then column
//! generation ([`stardec::guard::colgen`], default options) before the solvers; its
//! visibility time includes the pricing. `STARDEC_BENCH_SOURCES=skeleton` runs one.
//!
//! A summary (Table 1 by candidate set: ILP guards per source, the guarding time —
//! visibility, pricing and ILP — of `generated` over `skeleton`'s, every ILP cover re-verified
//! by single exact queries from the guards to every boundary vertex) is written to
//! `benches/RESULTS.md`, with the same figures for built-in solids of known guard counts and a
//! square frame as a CSG kernel writes it.
//!
//! Times are also printed as ratios to a baseline measured in the same run on the same data:
//! one O(nnz) pass that builds the visibility matrix from its rows (`from_candidate_rows`,
//! i.e. a CSR transpose), so figures stay comparable on a noisy shared machine.
//!
//! Targets checked (printed as PASS/FAIL): ILP proven optimal (gap 0) within 60 s; greedy and
//! HILP within 5 s; guard counts at most the paper's where the paper gives one.
//!
//! Run: `cargo bench --bench guard`, or `STARDEC_BENCH_MODELS=spot,bunny cargo bench --bench
//! guard`. Fails with a clear message if ../shared/models is missing.

#[path = "../tests/guard_common/mod.rs"]
mod guard_common;
#[path = "results/mod.rs"]
mod results;

use serde::Serialize;
use stardec::guard::{
    self, ColgenOptions, ColgenReport, GuardGeometry, GuardSet, Method, Options, Status,
};
use stardec::mesh::{Csr, Point, Surface, TetMesh};
use stardec::progress::Progress;
use stardec::skeleton::{self, CandidateOptions, CandidateSource, RepairOptions, TetInput};
use stardec::tetrahedralize;
use stardec::visibility::{self, VisibilityMatrix};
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

/// A row of the paper's Table 1 (only the models we share with the paper).
struct Paper {
    model: &'static str,
    greedy: Option<usize>,
    hilp: Option<usize>,
}

/// Paper Table 1 guard counts (its ILP did not run on these models).
const PAPER: [Paper; 4] = [
    Paper {
        model: "armadillo",
        greedy: Some(38),
        hilp: Some(33),
    },
    Paper {
        model: "bunny",
        greedy: Some(5),
        hilp: Some(5),
    },
    Paper {
        model: "horse",
        greedy: None,
        hilp: Some(19),
    },
    Paper {
        model: "rocker-arm",
        greedy: Some(7),
        hilp: Some(5),
    },
];

#[derive(Serialize)]
struct MethodRow {
    guards: usize,
    lower_bound: usize,
    status: Status,
    seconds: f64,
    per_baseline: f64,
}

#[derive(Serialize)]
struct Row {
    model: String,
    source: String,
    tets: usize,
    boundary_vertices: usize,
    candidates: usize,
    repair_candidates: usize,
    nnz: usize,
    tetrahedralize_seconds: f64,
    skeleton_seconds: f64,
    visibility_seconds: f64,
    baseline_seconds: f64,
    reduced: guard::Size,
    forced: usize,
    reduce_seconds: f64,
    ilp: MethodRow,
    greedy: MethodRow,
    hilp: MethodRow,
    paper_greedy: Option<usize>,
    paper_hilp: Option<usize>,
    targets_met: bool,
    column_generation: Option<ColgenReport>,
}

/// Every k-th interior tet vertex (about `target`), then a point inside an incident tet for
/// each boundary vertex none of them sees. Returns points, matrix, repairs.
fn tet_candidates(
    surface: &Surface,
    mesh: &TetMesh,
    target: usize,
) -> (Vec<Point>, VisibilityMatrix, usize) {
    let nb = surface.positions.len();
    let interior = &mesh.positions[nb..];
    let step = (interior.len() / target.max(1)).max(1);
    let mut cands: Vec<Point> = interior.iter().step_by(step).copied().collect();
    let vis = |pts: &[Point]| {
        visibility::compute(
            surface,
            pts,
            &visibility::Options::default(),
            &Progress::hidden(),
        )
    };
    let m = vis(&cands);
    let unseen = m.unseen_vertices();
    if unseen.is_empty() {
        return (cands, m, 0);
    }
    let vt = mesh.vertex_tets();
    let extra: Vec<Point> = unseen
        .iter()
        .filter_map(|&v| vt.row(v as usize).first())
        .map(|&t| {
            let c = mesh.corners(t as usize);
            [0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4.0)
        })
        .collect();
    let mx = vis(&extra);
    let mut rows: Vec<Vec<u32>> = (0..m.n_candidates).map(|c| m.seen_by(c).to_vec()).collect();
    rows.extend((0..mx.n_candidates).map(|c| mx.seen_by(c).to_vec()));
    cands.extend(extra.iter().copied());
    let n = extra.len();
    (
        cands,
        VisibilityMatrix::from_candidate_rows(m.n_vertices, &rows),
        n,
    )
}

fn run(
    m: &VisibilityMatrix,
    geometry: &GuardGeometry,
    method: Method,
    baseline: f64,
) -> (GuardSet, MethodRow) {
    let opts = Options {
        method,
        time_limit: Some(60.0),
        ..Default::default()
    };
    let t = Instant::now();
    let g = guard::guard_with_geometry(m, geometry, &opts, &Progress::hidden())
        .unwrap_or_else(|e| panic!("{method:?} failed: {e}"));
    let s = t.elapsed().as_secs_f64();
    assert!(m.covers(&g.guards));
    let row = MethodRow {
        guards: g.objective,
        lower_bound: g.lower_bound,
        status: g.status,
        seconds: s,
        per_baseline: s / baseline,
    };
    (g, row)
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
    let sources: Vec<(String, CandidateSource)> = std::env::var("STARDEC_BENCH_SOURCES")
        .unwrap_or_else(|_| "skeleton,tet,both,generated".into())
        .split(',')
        .map(|s| match s {
            "skeleton" => (s.to_string(), CandidateSource::Skeleton),
            "tet" => (s.to_string(), CandidateSource::TetVertices),
            "both" | "generated" => (s.to_string(), CandidateSource::Both),
            other => panic!("unknown candidate source {other:?} (skeleton, tet, both, generated)"),
        })
        .collect();
    let mut tables: Vec<Vec<String>> = vec![Vec::new(); sources.len()];
    let mut rows = Vec::new();
    let p = Progress::hidden();
    for name in models {
        let path = dir.join(format!("{name}.obj"));
        let surface = stardec::io::read_surface(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let t = Instant::now();
        let mesh = tetrahedralize::tetrahedralize(&surface, &tetrahedralize::Options::default())
            .unwrap_or_else(|e| panic!("{name}: tetrahedralization failed: {e}"));
        let t_tet = t.elapsed().as_secs_f64();
        let nb = surface.positions.len();
        let identity: Vec<u32> = (0..nb as u32).collect();
        let tets = TetInput {
            mesh: &mesh,
            surface_to_mesh: &identity,
        };
        let mut t_skel = 0.0;
        // (points, graph, matrix, repairs, visibility seconds) per computed source.
        type Source = (Vec<Point>, Option<Csr>, VisibilityMatrix, usize, f64);
        let mut from_skeleton: Option<Source> = None;
        let mut from_tets: Option<Source> = None;
        for (k, (source_name, _)) in sources.iter().enumerate() {
            let want_skel = source_name != "tet";
            let want_tet = source_name == "tet" || source_name == "both";
            if want_skel && from_skeleton.is_none() {
                let t = Instant::now();
                let skel = skeleton::skeletonize(&surface, &skeleton::Options::default(), &p)
                    .unwrap_or_else(|e| panic!("{name}: skeleton failed: {e}"));
                t_skel = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let copts = CandidateOptions {
                    source: CandidateSource::Skeleton,
                    ..Default::default()
                };
                let mut cands =
                    skeleton::candidates(&surface, Some(&skel), Some(&tets), &copts, &p)
                        .unwrap_or_else(|e| panic!("{name}: candidates failed: {e}"));
                let (m, repair) = skeleton::ensure_coverage(
                    &surface,
                    &mut cands,
                    Some(&tets),
                    &RepairOptions::default(),
                    &p,
                )
                .unwrap_or_else(|e| panic!("{name}: visibility/coverage failed: {e}"));
                from_skeleton = Some((
                    cands.points,
                    Some(cands.adjacency),
                    m,
                    repair.added,
                    t.elapsed().as_secs_f64(),
                ));
            }
            if want_tet && from_tets.is_none() {
                let t = Instant::now();
                let (pts, m, n) = tet_candidates(&surface, &mesh, 1000);
                from_tets = Some((pts, None, m, n, t.elapsed().as_secs_f64()));
            }
            let mut colgen = None;
            let (points, graph, m, repaired, t_vis) = match source_name.as_str() {
                "skeleton" => from_skeleton.clone().expect("computed above"),
                "generated" => {
                    let (mut pts, _, m0, rep, t_vis) =
                        from_skeleton.clone().expect("computed above");
                    let t = Instant::now();
                    let scene = visibility::Scene::new(&surface);
                    let g = guard::colgen::generate(
                        &surface,
                        &scene,
                        &pts,
                        &m0,
                        &ColgenOptions::default(),
                        &p,
                    )
                    .unwrap_or_else(|e| panic!("{name}: column generation failed: {e}"));
                    pts.extend(g.points.iter().copied());
                    colgen = Some(g.report);
                    (pts, None, g.matrix, rep, t_vis + t.elapsed().as_secs_f64())
                }
                "tet" => from_tets.clone().expect("computed above"),
                _ => {
                    // The union: both candidate sets, rows concatenated (same vertices).
                    let (a, b) = (
                        from_skeleton.as_ref().expect("computed above"),
                        from_tets.as_ref().expect("computed above"),
                    );
                    let mut pts = a.0.clone();
                    pts.extend(b.0.iter().copied());
                    let mut rows: Vec<&[u32]> =
                        (0..a.2.n_candidates).map(|c| a.2.seen_by(c)).collect();
                    rows.extend((0..b.2.n_candidates).map(|c| b.2.seen_by(c)));
                    let m = VisibilityMatrix::from_candidate_rows(a.2.n_vertices, &rows);
                    (pts, None, m, a.3 + b.3, a.4 + b.4)
                }
            };
            // Baseline: one O(nnz) pass over the same matrix (build from rows = transpose).
            let rows_c: Vec<&[u32]> = (0..m.n_candidates).map(|c| m.seen_by(c)).collect();
            let t = Instant::now();
            let again = VisibilityMatrix::from_candidate_rows(m.n_vertices, &rows_c);
            let baseline = t.elapsed().as_secs_f64().max(1e-6);
            assert_eq!(again.nnz(), m.nnz());
            let geometry = GuardGeometry {
                surface: &surface,
                candidates: &points,
                candidate_graph: graph.as_ref(),
            };
            let (ilp_set, ilp) = run(&m, &geometry, Method::Ilp, baseline);
            verify_exactly(name, &surface, &ilp_set, &points);
            if let Some(r) = colgen.as_mut() {
                r.ilp_status = Some(ilp_set.status);
                let n0 = r.initial_columns as u32;
                r.priced_guards = ilp_set
                    .guards
                    .iter()
                    .copied()
                    .filter(|&g| g >= n0)
                    .collect();
            }
            let (_, greedy) = run(&m, &geometry, Method::Greedy, baseline);
            let (_, hilp) = run(&m, &geometry, Method::Hilp, baseline);
            let red = ilp_set.reduction.clone().unwrap_or_default();
            let paper = PAPER.iter().find(|p| p.model == name);
            let (pg, ph) = paper.map_or((None, None), |p| (p.greedy, p.hilp));
            let paper_best = [pg, ph].into_iter().flatten().min();
            let counts_ok = paper_best.map_or(true, |p| ilp.guards <= p);
            let targets_met = ilp.status == Status::Optimal
                && ilp.seconds <= 60.0
                && greedy.seconds <= 5.0
                && hilp.seconds <= 5.0
                && counts_ok;
            let fmt = |x: Option<usize>| x.map_or("—".to_string(), |v| v.to_string());
            tables[k].push(format!(
                "| {name} | {} | {nb} | {}{} | {} | {}×{} ({}) {:.2} s | {}{} | {} | {} | {} | {t_vis:.1} | {:.2} | {:.2} | {:.2} | {:.0} | {:.0} | {:.0} | {}/{} | {} |",
                mesh.tets.len(),
                points.len(),
                if repaired > 0 { format!(" (+{repaired} repair)") } else { String::new() },
                m.nnz(),
                red.after.rows,
                red.after.cols,
                red.forced,
                red.seconds,
                ilp.guards,
                if ilp.status == Status::Optimal { "" } else { " (unproven)" },
                greedy.guards,
                hilp.guards,
                ilp.lower_bound,
                ilp.seconds,
                greedy.seconds,
                hilp.seconds,
                ilp.per_baseline,
                greedy.per_baseline,
                hilp.per_baseline,
                fmt(pg),
                fmt(ph),
                if targets_met { "PASS" } else { "FAIL" },
            ));
            eprintln!("{}", tables[k].last().unwrap());
            rows.push(Row {
                model: name.to_string(),
                source: source_name.clone(),
                tets: mesh.tets.len(),
                boundary_vertices: nb,
                candidates: points.len(),
                repair_candidates: repaired,
                nnz: m.nnz(),
                tetrahedralize_seconds: t_tet,
                skeleton_seconds: if source_name != "tet" { t_skel } else { 0.0 },
                visibility_seconds: t_vis,
                baseline_seconds: baseline,
                reduced: red.after,
                forced: red.forced,
                reduce_seconds: red.seconds,
                ilp,
                greedy,
                hilp,
                paper_greedy: pg,
                paper_hilp: ph,
                targets_met,
                column_generation: colgen,
            });
        }
    }
    for (k, (source_name, _)) in sources.iter().enumerate() {
        println!("\n### Candidates: {source_name}\n");
        println!(
            "| model | #Tet | #B-Vert | cand. | nnz | reduced rows×cols (forced) time | G ILP | G Greedy | G HILP | bound | t vis s | t ILP s | t Greedy s | t HILP s | ILP / base | Greedy / base | HILP / base | paper Greedy/HILP | targets |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for line in &tables[k] {
            println!("{line}");
        }
    }
    let summary = summary(&rows, &sources);
    println!("{summary}");
    let shapes_table = shapes_table();
    println!("{shapes_table}");
    if filter.is_none() {
        results::write_section(
            "guard",
            "guard: Table 1 by candidate set (`cargo bench --bench guard`)",
            &format!("{summary}\n{shapes_table}"),
        );
    }
    let out = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/target/bench-guard.json"
    ));
    let json = serde_json::to_vec_pretty(&rows).expect("rows serialize");
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    }
    stardec::io::atomic::write_bytes(out, &json)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
    println!("\nJSON: {}", out.display());
}

/// Every boundary vertex seen by one of the chosen guards, by single exact queries (the BVH
/// path, independent of the matrix the solver used).
fn verify_exactly(name: &str, surface: &Surface, g: &GuardSet, points: &[Point]) {
    let scene = visibility::Scene::new(surface);
    let guards: Vec<Point> = g.guards.iter().map(|&c| points[c as usize]).collect();
    for v in 0..surface.positions.len() as u32 {
        assert!(
            guards.iter().any(|q| scene.sees_vertex(q, v)),
            "{name}: boundary vertex {v} is seen by none of the {} guards",
            guards.len()
        );
    }
}

/// Table 1 by candidate set: ILP guards per source, and the guarding time (visibility with
/// pricing, plus ILP) of `generated` against `skeleton`'s in the same run.
fn summary(rows: &[Row], sources: &[(String, CandidateSource)]) -> String {
    let names: Vec<&str> = sources.iter().map(|s| s.0.as_str()).collect();
    let mut out = String::from("Guards by the ILP (proven optimal for its candidates unless marked), per candidate set; `generated` = skeleton + column generation (priced columns, rounds, LP bound over the generated columns); guarding time = visibility (+ pricing) + ILP. Every ILP cover re-verified by exact single queries from the guards to every boundary vertex.\n\n| model |");
    for n in &names {
        out += &format!(" G {n} |");
    }
    out += " priced / rounds | LP bound (generated) | priced guards | t skeleton s | t generated s | ratio |\n|---|";
    for _ in &names {
        out += "---|";
    }
    out += "---|---|---|---|---|---|\n";
    let mut models: Vec<&str> = rows.iter().map(|r| r.model.as_str()).collect();
    models.dedup();
    for m in models {
        let get = |src: &str| rows.iter().find(|r| r.model == m && r.source == src);
        out += &format!("| {m} |");
        for n in &names {
            out += &match get(n) {
                Some(r) => format!(
                    " {}{} |",
                    r.ilp.guards,
                    if r.ilp.status == Status::Optimal {
                        ""
                    } else {
                        " (unproven)"
                    }
                ),
                None => " — |".into(),
            };
        }
        let t = |r: &Row| r.visibility_seconds + r.ilp.seconds;
        match (get("generated"), get("skeleton")) {
            (Some(g), sk) => {
                let c = g
                    .column_generation
                    .as_ref()
                    .expect("generated has a report");
                out += &format!(
                    " {} / {} | {:.2} | {} |",
                    c.generated_columns,
                    c.rounds.len(),
                    c.lp_bound,
                    c.priced_guards.len()
                );
                match sk {
                    Some(s) => {
                        out += &format!(" {:.1} | {:.1} | {:.2}× |\n", t(s), t(g), t(g) / t(s))
                    }
                    None => out += &format!(" — | {:.1} | — |\n", t(g)),
                }
            }
            _ => out += " — | — | — | — | — | — |\n",
        }
    }
    out
}

/// Built-in solids with known guard counts and the CSG square frame: ILP guards from the
/// skeleton's and the tet vertices' candidates and from the generated ones.
fn shapes_table() -> String {
    let cases: Vec<(&str, Surface, usize)> = vec![
        ("cube", stardec::shapes::cube(2), 1),
        ("l-block", stardec::shapes::l_block(2), 1),
        (
            "square-frame (built-in)",
            stardec::shapes::square_frame(2),
            2,
        ),
        ("square-frame (CSG)", guard_common::csg_square_frame(), 2),
        ("comb-3", stardec::shapes::comb(3, 2), 3),
        ("comb-5", stardec::shapes::comb(5, 1), 5),
    ];
    let p = Progress::hidden();
    let mut out = String::from("\nBuilt-in solids (known minimum) and a square frame as a CSG kernel writes it (16 vertices; `tests/guard_common`): ILP guards per candidate set, each cover re-verified exactly.\n\n| solid | known | skeleton | tet | generated | priced columns | LP bound (generated) |\n|---|---|---|---|---|---|---|\n");
    for (name, surface, known) in cases {
        let mesh = tetrahedralize::tetrahedralize(&surface, &tetrahedralize::Options::default())
            .unwrap_or_else(|e| panic!("{name}: tetrahedralization failed: {e}"));
        let nb = surface.positions.len();
        let identity: Vec<u32> = (0..nb as u32).collect();
        let tets = TetInput {
            mesh: &mesh,
            surface_to_mesh: &identity,
        };
        let skel = skeleton::skeletonize(&surface, &skeleton::Options::default(), &p)
            .unwrap_or_else(|e| panic!("{name}: skeleton failed: {e}"));
        let mut cands = skeleton::candidates(
            &surface,
            Some(&skel),
            Some(&tets),
            &CandidateOptions::default(),
            &p,
        )
        .unwrap_or_else(|e| panic!("{name}: candidates failed: {e}"));
        let (m, _) = skeleton::ensure_coverage(
            &surface,
            &mut cands,
            Some(&tets),
            &RepairOptions::default(),
            &p,
        )
        .unwrap_or_else(|e| panic!("{name}: coverage failed: {e}"));
        let (tpts, tm, _) = tet_candidates(&surface, &mesh, 1000);
        let scene = visibility::Scene::new(&surface);
        let g = guard::colgen::generate(
            &surface,
            &scene,
            &cands.points,
            &m,
            &ColgenOptions::default(),
            &p,
        )
        .unwrap_or_else(|e| panic!("{name}: column generation failed: {e}"));
        let mut gpts = cands.points.clone();
        gpts.extend(g.points.iter().copied());
        let opts = Options {
            time_limit: Some(60.0),
            ..Default::default()
        };
        let mut counts = Vec::new();
        for (pts, mat) in [(&cands.points, &m), (&tpts, &tm), (&gpts, &g.matrix)] {
            let set = guard::guard(mat, &opts, &p).unwrap_or_else(|e| panic!("{name}: {e}"));
            verify_exactly(name, &surface, &set, pts);
            counts.push(set.objective);
        }
        out += &format!(
            "| {name} | {known} | {} | {} | {} | {} | {:.2} |\n",
            counts[0], counts[1], counts[2], g.report.generated_columns, g.report.lp_bound
        );
    }
    out
}
