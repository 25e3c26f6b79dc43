//! Guard stability under small boundary perturbations (paper Fig. 1, its argument for HILP).
//!
//! For each model: five smooth bumps (height 0.2% of the bounding-box diagonal D, radius
//! 5% of D, along the area-weighted vertex normal, a (1 − (d/R)²)² profile; seeds spread
//! deterministically over the vertex list) are added to the boundary, and the whole front of
//! the pipeline (validation, tetrahedralization, skeleton, candidates, exact visibility) is
//! re-run on the bumped solid. Greedy, ILP and HILP then guard both versions and the guard
//! sets are compared: change of the guard count; the symmetric mean nearest-guard distance
//! (Chamfer, in units of D); and how many guards have no counterpart within 1% of D. The
//! baseline is the perturbation itself (0.2% of D), so moves can be read against it.
//!
//! Run: `cargo bench --bench guard_stability` (`STARDEC_STABILITY_MODELS=rocker-arm,spot`).
//! Fails if ../shared/models is missing.

use stardec::guard::{self, GuardGeometry, Method};
use stardec::io::Input;
use stardec::mesh::{Aabb, Point, Surface};
use stardec::pipeline::{self, RunOptions, Stage};
use stardec::progress::Progress;

fn sub(a: &Point, b: &Point) -> Point {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: &Point) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn bumped(s: &Surface) -> (Surface, f64) {
    let diag = Aabb::of_points(&s.positions).diagonal();
    let mut normal = vec![[0.0f64; 3]; s.positions.len()];
    for t in &s.triangles {
        let [a, b, c] = t.map(|i| s.positions[i as usize]);
        let (u, v) = (sub(&b, &a), sub(&c, &a));
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        for &i in t {
            for k in 0..3 {
                normal[i as usize][k] += n[k];
            }
        }
    }
    let (h, r) = (0.002 * diag, 0.05 * diag);
    let n = s.positions.len();
    let seeds: Vec<Point> = (0..5).map(|i| s.positions[(i * n) / 5 + n / 10]).collect();
    let mut out = s.clone();
    for (i, p) in out.positions.iter_mut().enumerate() {
        let nl = norm(&normal[i]);
        if nl == 0.0 {
            continue;
        }
        let mut lift = 0.0;
        for c in &seeds {
            let d = norm(&sub(&s.positions[i], c)) / r;
            if d < 1.0 {
                lift += h * (1.0 - d * d).powi(2);
            }
        }
        for k in 0..3 {
            p[k] += lift * normal[i][k] / nl;
        }
    }
    (out, diag)
}

fn front(s: Surface) -> stardec::Result<pipeline::Run> {
    let opts = RunOptions {
        until: Some(Stage::Visibility),
        ..RunOptions::default()
    };
    pipeline::run(Input::Surface(s), &opts, &Progress::hidden())
}

fn guards(run: &pipeline::Run, method: Method) -> Vec<Point> {
    let cands = run.candidates.as_ref().expect("candidates");
    let geometry = GuardGeometry {
        surface: &run.boundary.surface,
        candidates: &cands.points,
        candidate_graph: Some(&cands.adjacency),
    };
    let o = guard::Options {
        method,
        time_limit: Some(60.0),
        ..guard::Options::default()
    };
    let g = guard::guard_with_geometry(
        run.visibility.as_ref().expect("visibility"),
        &geometry,
        &o,
        &Progress::hidden(),
    )
    .expect("guard");
    g.guards.iter().map(|&i| cands.points[i as usize]).collect()
}

fn nearest(p: &Point, set: &[Point]) -> f64 {
    set.iter()
        .map(|q| norm(&sub(p, q)))
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let models: Vec<String> = std::env::var("STARDEC_STABILITY_MODELS")
        .unwrap_or_else(|_| "rocker-arm,bunny,fandisk,spot".into())
        .split(',')
        .map(str::to_string)
        .collect();
    println!("| model | method | guards | guards bumped | Δ count | mean move / D | unmatched (> 1% D) | perturbation / D |");
    println!("|---|---|---|---|---|---|---|---|");
    for name in &models {
        let path = format!("{}/../shared/models/{name}.obj", env!("CARGO_MANIFEST_DIR"));
        let Input::Surface(s) = stardec::io::read(std::path::Path::new(&path))
            .unwrap_or_else(|e| panic!("{path}: {e} (the shared test data must be present)"))
        else {
            panic!("{path}: not a surface")
        };
        let (b, diag) = bumped(&s);
        let r0 = front(s).unwrap_or_else(|e| panic!("{name}: {e}"));
        // A bump can make a thin region self-intersect: the model is then reported, not run.
        let r1 = match front(b) {
            Ok(r) => r,
            Err(e) => {
                println!("| {name} | — | — | — | — | — | — | bumped surface refused: {e} |");
                continue;
            }
        };
        for (mname, m) in [
            ("greedy", Method::Greedy),
            ("ilp", Method::Ilp),
            ("hilp", Method::Hilp),
        ] {
            let g0 = guards(&r0, m);
            let g1 = guards(&r1, m);
            let d01: Vec<f64> = g0.iter().map(|p| nearest(p, &g1)).collect();
            let d10: Vec<f64> = g1.iter().map(|p| nearest(p, &g0)).collect();
            let mean = (d01.iter().sum::<f64>() + d10.iter().sum::<f64>())
                / (d01.len() + d10.len()) as f64;
            let unmatched = d01.iter().chain(&d10).filter(|&&d| d > 0.01 * diag).count();
            println!(
                "| {name} | {mname} | {} | {} | {:+} | {:.4} | {} of {} | 0.0020 |",
                g0.len(),
                g1.len(),
                g1.len() as i64 - g0.len() as i64,
                mean / diag,
                unmatched,
                g0.len() + g1.len()
            );
        }
    }
}
