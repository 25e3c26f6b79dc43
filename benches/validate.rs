//! Validation and tetrahedralization throughput on the shared models.
//!
//! Figures are ratios against baselines measured in the same run (the machine is shared):
//! - `validate / tetgen`: full exact surface validation against TetGen's tetrahedralization
//!   of the same model (the stage that follows it) — validation should be a small fraction;
//! - `brute / bvh`: all-pairs exact self-intersection search against the BVH-accelerated
//!   parallel one, on the models small enough for the brute force;
//! - `1 thread / all`: the BVH search on one thread against the default pool.
//!
//! Run: `cargo bench --bench validate`.

use stardec::geometry::tritri::mesh_triangles_intersect;
use stardec::mesh::validate;
use stardec::Surface;
use std::path::Path;
use std::time::{Duration, Instant};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut best = Duration::MAX;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}

fn brute_force(s: &Surface) -> Option<(u32, u32)> {
    let n = s.triangles.len();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (s.triangles[i], s.triangles[j]);
            if mesh_triangles_intersect(a, s.tri(&a), b, s.tri(&b)) {
                return Some((i as u32, j as u32));
            }
        }
    }
    None
}

fn main() {
    let dir = Path::new(MODELS);
    assert!(
        dir.is_dir(),
        "shared models not found at {} (the benchmark needs ../shared/models)",
        dir.display()
    );
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read models dir")
        .filter_map(|e| {
            let p = e.ok()?.path();
            let name = p.file_name()?.to_string_lossy().into_owned();
            (p.extension()? == "obj").then_some(name)
        })
        .collect();
    names.sort();
    assert!(!names.is_empty(), "no .obj models in {}", dir.display());
    println!(
        "{:<16} {:>8} {:>12} {:>12} {:>10} {:>12}",
        "model", "tris", "validate ms", "tetgen ms", "val/tetgen", "tets"
    );
    for name in &names {
        let s = stardec::io::read_surface(&dir.join(name)).expect("read model");
        let (tv, r) = best_of(3, || {
            let mut c = s.clone();
            validate::surface(&mut c).expect("valid model")
        });
        assert_eq!(r.triangles, s.triangles.len());
        let (tt, m) = best_of(1, || {
            stardec::tetrahedralize::tetrahedralize(&s, &Default::default()).expect("tetgen")
        });
        println!(
            "{:<16} {:>8} {:>12.1} {:>12.1} {:>10.3} {:>12}",
            name,
            s.triangles.len(),
            tv.as_secs_f64() * 1e3,
            tt.as_secs_f64() * 1e3,
            tv.as_secs_f64() / tt.as_secs_f64(),
            m.tets.len()
        );
    }
    println!();
    println!(
        "{:<16} {:>8} {:>12} {:>12} {:>10} {:>14}",
        "model", "tris", "bvh ms", "brute ms", "brute/bvh", "1 thread/all"
    );
    for name in ["spot.obj", "homer.obj"] {
        let s = stardec::io::read_surface(&dir.join(name)).expect("read model");
        let (tb, a) = best_of(3, || validate::self_intersection(&s));
        let (tf, b) = best_of(1, || brute_force(&s));
        assert_eq!(a, b, "{name}: BVH and brute force agree");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let (t1, c) = best_of(3, || pool.install(|| validate::self_intersection(&s)));
        assert_eq!(a, c);
        println!(
            "{:<16} {:>8} {:>12.2} {:>12.1} {:>10.0} {:>14.2}",
            name,
            s.triangles.len(),
            tb.as_secs_f64() * 1e3,
            tf.as_secs_f64() * 1e3,
            tf.as_secs_f64() / tb.as_secs_f64(),
            t1.as_secs_f64() / tb.as_secs_f64()
        );
    }
}
