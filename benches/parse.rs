//! Parse throughput: `io::medit::parse` on ../shared/tetmeshes/rocker-arm.mesh (5.5 MB),
//! against a baseline measured in the same run: a naive `split_ascii_whitespace` +
//! `str::parse::<f64>` pass over the same bytes (no structure, no checks). Also the other
//! tet formats, written from the same mesh into a temp dir. Target: Medit ≥ 100 MB/s.
//!
//! Run: `cargo bench --bench parse`.

use stardec::io;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

/// Best-of-runs seconds per call of `f`, running for about `budget`.
fn time<F: FnMut()>(mut f: F, budget: Duration) -> f64 {
    f(); // warm up
    let mut best = f64::INFINITY;
    let start = Instant::now();
    let mut runs = 0;
    while runs < 3 || start.elapsed() < budget {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
        runs += 1;
    }
    best
}

fn naive(bytes: &[u8]) -> f64 {
    let text = std::str::from_utf8(bytes).expect("UTF-8");
    let mut sum = 0.0;
    for tok in text.split_ascii_whitespace() {
        if let Ok(v) = tok.parse::<f64>() {
            sum += v;
        }
    }
    sum
}

fn main() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/tetmeshes/rocker-arm.mesh"
    ));
    let bytes = std::fs::read(path).unwrap_or_else(|e| {
        panic!(
            "benchmark input {} is missing ({e}): it needs the team's ../shared directory",
            path.display()
        )
    });
    let mb = bytes.len() as f64 / 1e6;
    let budget = Duration::from_secs(2);
    let t_naive = time(
        || {
            black_box(naive(black_box(&bytes)));
        },
        budget,
    );
    let t_medit = time(
        || {
            black_box(io::medit::parse(path, black_box(&bytes)).expect("parses"));
        },
        budget,
    );
    println!("input: {} ({:.2} MB)", path.display(), mb);
    println!(
        "baseline  split_whitespace+parse::<f64>: {:7.1} MB/s ({:.2} ms)",
        mb / t_naive,
        t_naive * 1e3
    );
    println!(
        "medit::parse                          : {:7.1} MB/s ({:.2} ms)  ratio vs baseline {:.2}x  [target >= 100 MB/s: {}]",
        mb / t_medit,
        t_medit * 1e3,
        t_naive / t_medit,
        if mb / t_medit >= 100.0 { "met" } else { "NOT met" }
    );

    // The same mesh in the other tet formats.
    let mesh = io::medit::parse(path, &bytes).expect("parses");
    let dir = tempfile::tempdir().expect("temp dir");
    for ext in ["msh", "vtk", "vtu", "node"] {
        let p = dir.path().join(format!("rocker-arm.{ext}"));
        io::write_tet_mesh(&p, &mesh).expect("writes");
        let size: u64 = if ext == "node" {
            ["node", "ele"]
                .iter()
                .map(|e| std::fs::metadata(p.with_extension(e)).map_or(0, |m| m.len()))
                .sum()
        } else {
            std::fs::metadata(&p).map_or(0, |m| m.len())
        };
        let t = time(
            || {
                black_box(io::read_tet_mesh(&p).expect("reads"));
            },
            Duration::from_secs(1),
        );
        println!(
            "read .{ext:<4} (written by stardec, {:.2} MB): {:7.1} MB/s ({:.2} ms)  ratio vs baseline speed {:.2}x",
            size as f64 / 1e6,
            size as f64 / 1e6 / t,
            t * 1e3,
            (size as f64 / t) / (bytes.len() as f64 / t_naive)
        );
    }
}
