//! Scale benchmark (issue 9): the whole pipeline on the torus-cone scale family
//! (`shapes::scale_family`: about 50k, 200k and 1M tets), time and peak resident memory per
//! stage (`pipeline::StageRecord`, measured by the pipeline through `stardec::memory`), and
//! the growth exponent of each stage between consecutive sizes (`log(t2/t1) / log(n2/n1)`
//! in the tet count n: 1 = linear).
//!
//! Times are also given as ratios to a baseline measured in the same run on the same mesh:
//! one `TetMesh::adjacency()` pass (face matching over all tets, O(n log n)), so a noisy
//! shared machine shifts both alike.
//!
//! Targets: 1M tets end to end ≤ 3 min on 2 cores and ≤ 8 GiB peak.
//! `STARDEC_SCALE_SIZES=0,1` runs only the first sizes; `STARDEC_SCALE_UNTIL=decompose` stops
//! the pipeline early. Output: Markdown on stdout and `target/bench-scale.json`.

use stardec::io::Input;
use stardec::pipeline::{self, RunOptions, Stage, StageStatus};
use stardec::progress::Progress;
use std::time::Instant;

/// (seconds, peak bytes) of one stage at one size.
type Cell = Option<(f64, u64)>;

fn main() {
    let family = stardec::shapes::scale_family();
    let sizes: Vec<usize> = std::env::var("STARDEC_SCALE_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| (0..family.len()).collect());
    let until = std::env::var("STARDEC_SCALE_UNTIL").ok().map(|s| {
        *Stage::ALL
            .iter()
            .find(|st| st.name() == s)
            .unwrap_or_else(|| panic!("unknown stage {s:?}"))
    });
    let progress = Progress::hidden();
    let mut rows = Vec::new();
    for &k in &sizes {
        let case = &family[k];
        let opts = RunOptions {
            tetrahedralize: case.options.clone(),
            until,
            ..RunOptions::default()
        };
        let t = Instant::now();
        let run = pipeline::run(Input::Surface(case.surface.clone()), &opts, &progress)
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let wall = t.elapsed().as_secs_f64();
        let mesh = &run.prepared.mesh;
        let t = Instant::now();
        let adj = mesh.adjacency().expect("adjacency");
        let baseline = t.elapsed().as_secs_f64();
        std::hint::black_box(&adj);
        let peak = run
            .stages
            .iter()
            .filter_map(|s| s.peak_rss_bytes)
            .max()
            .unwrap_or(0);
        let failed = run
            .ball_maps
            .as_ref()
            .map_or(0, |m| m.iter().filter(|p| !p.map.success).count());
        let parts = run.decomposition.as_ref().map_or(0, |d| d.parts.len());
        let guards = run.guards.as_ref().map_or(0, |g| g.guards.len());
        eprintln!(
            "{}: {} tets, {:.1} s, peak {:.2} GiB, {} guards, {} parts, {} ball maps failed",
            case.name,
            mesh.tets.len(),
            wall,
            peak as f64 / (1u64 << 30) as f64,
            guards,
            parts,
            failed
        );
        rows.push(serde_json::json!({
            "name": case.name,
            "tets": mesh.tets.len(),
            "boundary_vertices": run.boundary.surface.positions.len(),
            "wall_seconds": wall,
            "baseline_seconds": baseline,
            "peak_rss_bytes": peak,
            "guards": guards,
            "parts": parts,
            "ball_maps_failed": failed,
            "stages": run.stages.iter().filter(|s| s.status == StageStatus::Done).map(|s| serde_json::json!({
                "stage": s.stage.name(), "seconds": s.seconds, "peak_rss_bytes": s.peak_rss_bytes,
            })).collect::<Vec<_>>(),
        }));
    }
    // Markdown: one row per stage, per size time (ratio to baseline) and peak, exponents.
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    let mut header = "| stage |".to_string();
    let mut rule = "|---|".to_string();
    for r in &rows {
        header.push_str(&format!(" {} tets: s (×base) / peak GiB |", r["tets"]));
        rule.push_str("---|");
    }
    for w in rows.windows(2) {
        header.push_str(&format!(" exp {}→{} |", w[0]["tets"], w[1]["tets"]));
        rule.push_str("---|");
    }
    println!("{header}\n{rule}");
    let names: Vec<String> = rows
        .first()
        .map(|r| {
            r["stages"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["stage"].as_str().unwrap().to_string())
                .collect()
        })
        .unwrap_or_default();
    let stage_secs = |r: &serde_json::Value, name: &str| -> Option<(f64, u64)> {
        r["stages"]
            .as_array()?
            .iter()
            .find(|s| s["stage"] == name)
            .map(|s| {
                (
                    s["seconds"].as_f64().unwrap_or(0.0),
                    s["peak_rss_bytes"].as_u64().unwrap_or(0),
                )
            })
    };
    let mut table_rows: Vec<(String, Vec<Cell>)> = names
        .iter()
        .map(|n| (n.clone(), rows.iter().map(|r| stage_secs(r, n)).collect()))
        .collect();
    table_rows.push((
        "**total**".into(),
        rows.iter()
            .map(|r| {
                Some((
                    r["wall_seconds"].as_f64().unwrap(),
                    r["peak_rss_bytes"].as_u64().unwrap(),
                ))
            })
            .collect(),
    ));
    for (name, cells) in &table_rows {
        let mut line = format!("| {name} |");
        for (r, c) in rows.iter().zip(cells) {
            let base = r["baseline_seconds"].as_f64().unwrap();
            match c {
                Some((s, p)) => {
                    line.push_str(&format!(" {s:.2} ({:.0}) / {:.2} |", s / base, gib(*p)))
                }
                None => line.push_str(" — |"),
            }
        }
        for (i, w) in rows.windows(2).enumerate() {
            let n1 = w[0]["tets"].as_f64().unwrap();
            let n2 = w[1]["tets"].as_f64().unwrap();
            match (cells[i], cells[i + 1]) {
                (Some((a, _)), Some((b, _))) if a > 0.0 && b > 0.0 => {
                    line.push_str(&format!(" {:.2} |", (b / a).ln() / (n2 / n1).ln()))
                }
                _ => line.push_str(" — |"),
            }
        }
        println!("{line}");
    }
    let mut line = "| baseline (adjacency) |".to_string();
    for r in &rows {
        line.push_str(&format!(
            " {:.3} |",
            r["baseline_seconds"].as_f64().unwrap()
        ));
    }
    println!("{line}");
    if let Some(last) = rows.last() {
        let n = last["tets"].as_u64().unwrap();
        if n >= 900_000 {
            let wall = last["wall_seconds"].as_f64().unwrap();
            let peak = gib(last["peak_rss_bytes"].as_u64().unwrap());
            println!(
                "\ntargets at {n} tets: end to end {wall:.0} s (≤ 180: {}), peak {peak:.2} GiB (≤ 8: {})",
                if wall <= 180.0 { "PASS" } else { "FAIL" },
                if peak <= 8.0 { "PASS" } else { "FAIL" }
            );
        }
    }
    let out = concat!(env!("CARGO_MANIFEST_DIR"), "/target/bench-scale.json");
    std::fs::write(out, serde_json::to_string_pretty(&rows).unwrap()).expect("write json");
    println!("\nJSON: {out}");
}
