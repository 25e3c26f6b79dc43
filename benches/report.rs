//! Report benchmarks: the PNG preview of a 40k-triangle surface at 1024×768 (target ≤ 1 s) and
//! the HTML report of a 131k-tet mesh with ball maps of every part (target: a few MB).
//! Figures are printed with ratios against baselines measured in the same run (the machine is
//! shared and noisy): PNG encoding of an image of the same size, and plain `serde_json` of the
//! same scene.
//!
//! Run: `cargo bench --bench report`.

#[path = "../tests/report_support/mod.rs"]
mod report_support;

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use stardec::report::{self, PreviewOptions, Scene};

/// Median wall time of `runs` calls.
fn median(runs: usize, mut f: impl FnMut()) -> Duration {
    let mut t: Vec<Duration> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed()
        })
        .collect();
    t.sort();
    t[runs / 2]
}

fn main() {
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/models/armadillo.obj"
    );
    assert!(
        Path::new(model).exists(),
        "missing shared test model {model}: the shared data directory must be next to the checkout"
    );
    let surface = stardec::io::read_surface(Path::new(model)).expect("armadillo.obj reads");
    let scene = Scene::from_surface("armadillo", &surface).expect("scene");
    let opts = PreviewOptions::default();

    // Baseline: encode an image of the preview's size.
    let img = report::preview_image(&scene, &opts).expect("preview");
    let encode = median(7, || {
        black_box(report::png::encode_png(black_box(&img)).unwrap());
    });
    let preview = median(7, || {
        black_box(report::preview_png(black_box(&scene), &opts).unwrap());
    });
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            median(5, || {
                black_box(report::preview_png(black_box(&scene), &opts).unwrap());
            })
        });
    println!(
        "preview_png armadillo ({} triangles) {}x{} ss{}: {:.1} ms ({} threads), {:.1} ms (1 thread); \
         baseline PNG encode {:.1} ms; ratio preview/encode {:.2}; target <= 1 s: {}",
        surface.triangles.len(),
        opts.width,
        opts.height,
        opts.supersample,
        preview.as_secs_f64() * 1e3,
        rayon::current_num_threads(),
        single.as_secs_f64() * 1e3,
        encode.as_secs_f64() * 1e3,
        preview.as_secs_f64() / encode.as_secs_f64(),
        if single.as_secs_f64() <= 1.0 { "met (even on 1 thread)" } else if preview.as_secs_f64() <= 1.0 { "met" } else { "MISSED" }
    );

    // HTML of a 131k-tet mesh with four parts, each with a ball map.
    let mesh = report_support::grid_mesh([28, 28, 28], [1.0, 1.0, 1.0]);
    let parts = report_support::quadrant_parts(&mesh);
    let maps = (0..4)
        .map(|p| report_support::squash_ball_map(&mesh, &parts, p))
        .collect();
    let big = Scene::from_tet_mesh("grid", &mesh)
        .unwrap()
        .with_parts(parts)
        .unwrap()
        .with_ball_maps(maps)
        .unwrap();
    let mut json_len = 0;
    let json = median(3, || {
        let s = serde_json::to_string(black_box(&big)).unwrap();
        json_len = s.len();
        black_box(s);
    });
    let mut html_len = 0;
    let html = median(3, || {
        let s = report::html(black_box(&big)).unwrap();
        html_len = s.len();
        black_box(s);
    });
    println!(
        "html grid ({} tets, {} vertices, {} boundary triangles, 4 ball maps): {:.1} ms, {:.2} MB; \
         baseline serde_json of the scene {:.1} ms, {:.2} MB; ratios time {:.2}, size {:.2}",
        big.tets.len(),
        big.positions.len(),
        big.boundary.len(),
        html.as_secs_f64() * 1e3,
        html_len as f64 / 1e6,
        json.as_secs_f64() * 1e3,
        json_len as f64 / 1e6,
        html.as_secs_f64() / json.as_secs_f64(),
        html_len as f64 / json_len as f64
    );
    let surf_html = report::html(&scene).unwrap();
    println!(
        "html armadillo surface ({} vertices, {} triangles): {:.2} MB",
        surface.positions.len(),
        surface.triangles.len(),
        surf_html.len() as f64 / 1e6
    );
}
