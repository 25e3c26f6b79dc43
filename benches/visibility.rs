//! Throughput of the exact visibility engine on armadillo (20,000 boundary vertices):
//! 1,000 interior candidates (deterministic sample, strictly inside by exact point location)
//! × 20,000 vertices = 20M exact segment queries.
//!
//! Prints, from one run: exact queries/s on 1 thread, wall time of the whole matrix on 2
//! threads, the same queries (a subset of candidates) through a floating-point baseline
//! (parry3d-f64 `TriMesh` ray casts, closest hit, inexact) as a throughput ratio, and the matrix
//! memory per visible pair. `STARDEC_BENCH_CANDIDATES=n` changes the candidate count.

use stardec::geometry::locate::{Location, SolidLocator};
use stardec::mesh::Point;
use stardec::progress::Progress;
use stardec::visibility::{self, Options, Scene};
use std::time::Instant;

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/models/armadillo.obj"
);

fn sample_inside(surface: &stardec::Surface, n: usize, seed: u64) -> Vec<Point> {
    let loc = SolidLocator::new(surface);
    let bb = surface.bbox();
    let mut s = seed;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = [
            bb.min[0] + rnd() * (bb.max[0] - bb.min[0]),
            bb.min[1] + rnd() * (bb.max[1] - bb.min[1]),
            bb.min[2] + rnd() * (bb.max[2] - bb.min[2]),
        ];
        if loc.locate(&p) == Location::Inside {
            out.push(p);
        }
    }
    out
}

/// CPU time (user + system) of the whole process, in seconds, from /proc/self/stat; the
/// machine is shared, so per-thread throughput is also reported per CPU second.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn main() {
    let path = std::path::Path::new(MODEL);
    if !path.exists() {
        eprintln!("FAIL: benchmark model {MODEL} is missing (shared test data not present)");
        std::process::exit(1);
    }
    let surface = stardec::io::read_surface(path).unwrap_or_else(|e| {
        eprintln!("FAIL: cannot read {MODEL}: {e}");
        std::process::exit(1);
    });
    let n_cand: usize = std::env::var("STARDEC_BENCH_CANDIDATES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let nv = surface.positions.len();
    let t = Instant::now();
    let cands = sample_inside(&surface, n_cand, 0x9E37_79B9_7F4A_7C15);
    println!(
        "armadillo: {} vertices, {} triangles; sampled {} interior candidates in {:.2} s",
        nv,
        surface.triangles.len(),
        cands.len(),
        t.elapsed().as_secs_f64()
    );
    let queries = (cands.len() * nv) as f64;
    let opts = Options::default();

    let t = Instant::now();
    let scene = Scene::new(&surface);
    println!("scene build: {:.3} s", t.elapsed().as_secs_f64());

    // Exact, 1 thread.
    let pool1 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let t = Instant::now();
    let c0 = cpu_seconds();
    let m1 = pool1
        .install(|| visibility::compute_with_scene(&scene, &cands, &opts, &Progress::hidden()));
    let t1 = t.elapsed().as_secs_f64();
    let cpu1 = cpu_seconds() - c0;
    let exact_rate = queries / t1;
    println!(
        "exact, 1 thread: {:.0} queries in {:.2} s wall ({:.2} s CPU) = {:.2} M queries/s per thread wall, {:.2} M per CPU second; {} visible pairs ({:.1}%)",
        queries,
        t1,
        cpu1,
        exact_rate / 1e6,
        queries / cpu1.max(1e-9) / 1e6,
        m1.nnz(),
        100.0 * m1.nnz() as f64 / queries
    );

    if std::env::var("STARDEC_BENCH_EXACT_ONLY").is_ok() {
        return;
    }
    // Exact, 2 threads: the whole matrix including the scene build.
    let pool2 = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let t = Instant::now();
    let c0 = cpu_seconds();
    let m2 = pool2.install(|| visibility::compute(&surface, &cands, &opts, &Progress::hidden()));
    let t2 = t.elapsed().as_secs_f64();
    let cpu2 = cpu_seconds() - c0;
    println!(
        "exact, 2 threads: whole matrix (with scene build) in {:.2} s wall, {:.2} s CPU ({:.2} M queries/s wall); identical to 1 thread: {}",
        t2,
        cpu2,
        queries / t2 / 1e6,
        m1 == m2
    );
    if m1 != m2 {
        eprintln!("FAIL: results differ between thread counts");
        std::process::exit(1);
    }

    // The BVH engine (one any-hit traversal per query), 1 thread, on a subset.
    let n_sub = cands.len().min(100);
    let bvh_opts = Options {
        engine: visibility::Engine::Bvh,
        cull_back_faces: false,
    };
    let t = Instant::now();
    let c0 = cpu_seconds();
    let mb = pool1.install(|| {
        visibility::compute_with_scene(&scene, &cands[..n_sub], &bvh_opts, &Progress::hidden())
    });
    let tbv = t.elapsed().as_secs_f64();
    let cpubv = cpu_seconds() - c0;
    let sub_q = (n_sub * nv) as f64;
    let same = (0..n_sub).all(|c| mb.seen_by(c) == m1.seen_by(c));
    println!(
        "exact BVH engine, 1 thread: {:.0} queries in {:.2} s wall ({:.2} s CPU) = {:.2} M queries/s wall, {:.2} M per CPU second; same rows: {}",
        sub_q,
        tbv,
        cpubv,
        sub_q / tbv / 1e6,
        sub_q / cpubv.max(1e-9) / 1e6,
        same
    );
    if !same {
        eprintln!("FAIL: engines disagree");
        std::process::exit(1);
    }

    // Float baseline (parry3d-f64), 1 thread, on a subset of candidates.
    use parry3d_f64::math::Vector;
    use parry3d_f64::query::{Ray, RayCast};
    use parry3d_f64::shape::TriMesh;
    let verts: Vec<Vector> = surface
        .positions
        .iter()
        .map(|p| Vector::new(p[0], p[1], p[2]))
        .collect();
    let t = Instant::now();
    let mesh = TriMesh::new(verts.clone(), surface.triangles.clone()).expect("parry trimesh");
    println!("parry build: {:.3} s", t.elapsed().as_secs_f64());
    let n_base = cands.len().min(100);
    let t = Instant::now();
    let cb0 = cpu_seconds();
    let mut base_visible = 0usize;
    let mut agree = 0usize;
    for (ci, c) in cands[..n_base].iter().enumerate() {
        let o = Vector::new(c[0], c[1], c[2]);
        let seen = m1.seen_by(ci);
        let mut k = 0;
        for (v, q) in verts.iter().enumerate() {
            // Stop just short of v so that v's own triangles do not count.
            let ray = Ray::new(o, *q - o);
            let vis = !mesh.intersects_local_ray(&ray, 1.0 - 1e-9);
            while k < seen.len() && (seen[k] as usize) < v {
                k += 1;
            }
            let exact = k < seen.len() && seen[k] as usize == v;
            base_visible += vis as usize;
            agree += (vis == exact) as usize;
        }
    }
    let tb = t.elapsed().as_secs_f64();
    let cpub = cpu_seconds() - cb0;
    let base_q = (n_base * nv) as f64;
    let base_rate = base_q / tb;
    println!(
        "parry3d-f64 baseline, 1 thread: {:.0} queries in {:.2} s wall ({:.2} s CPU) = {:.2} M queries/s wall, {:.2} M per CPU second; agrees with exact on {:.3}% ({} visible)",
        base_q,
        tb,
        cpub,
        base_rate / 1e6,
        base_q / cpub.max(1e-9) / 1e6,
        100.0 * agree as f64 / base_q,
        base_visible
    );
    println!(
        "ratio exact / parry3d-f64 (queries/s, 1 thread): {:.2}x",
        exact_rate / base_rate
    );

    let bytes = (m1.by_candidate.indices.len() + m1.by_vertex.indices.len()) * 4
        + (m1.by_candidate.offsets.len() + m1.by_vertex.offsets.len()) * 8;
    println!(
        "matrix memory: {} bytes = {:.3} bytes per visible pair (indices alone: 8.000)",
        bytes,
        bytes as f64 / m1.nnz().max(1) as f64
    );
}
