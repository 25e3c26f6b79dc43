//! The library end to end, one stage at a time: a surface in, guards, star-shaped parts and
//! ball maps out; then the same in one call with a result directory, re-verified from its
//! files.
//!
//! ```text
//! cargo run --release --example pipeline [SHAPE]   # a built-in shape, default l-block
//! ```

use stardec::io::Input;
use stardec::progress::Progress;
use stardec::{check, decompose, guard, output, param, pipeline, shapes, skeleton};

fn main() -> stardec::Result<()> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "l-block".into());
    let progress = Progress::hidden();

    // A closed triangle surface (here a built-in shape; `stardec::io::read` reads files).
    let surface = shapes::by_name(&name, 4)?.surface;
    println!("{name}: {} triangles", surface.triangles.len());

    // Validate and tetrahedralize (TetGen; the input surface is kept exactly).
    let prepared = pipeline::prepare(Input::Surface(surface), &Default::default())?;
    let mesh = &prepared.mesh;
    let boundary = mesh.boundary(&mesh.adjacency()?);
    println!(
        "tet mesh: {} vertices, {} tets",
        mesh.positions.len(),
        mesh.tets.len()
    );

    // Guard candidates along the curve skeleton, and the exact visibility of every boundary
    // vertex from every candidate (candidates are added until every vertex is seen).
    let sk = skeleton::skeletonize(&boundary.surface, &Default::default(), &progress)?;
    let tets = skeleton::TetInput {
        mesh,
        surface_to_mesh: &boundary.to_mesh,
    };
    let mut cands = skeleton::candidates(
        &boundary.surface,
        Some(&sk),
        Some(&tets),
        &Default::default(),
        &progress,
    )?;
    let (matrix, _repair) = skeleton::ensure_coverage(
        &boundary.surface,
        &mut cands,
        Some(&tets),
        &Default::default(),
        &progress,
    )?;
    println!(
        "skeleton: {} nodes; {} candidates see {} (vertex, candidate) pairs",
        sk.nodes.len(),
        cands.points.len(),
        matrix.nnz()
    );

    // The fewest candidates that see every boundary vertex (exact ILP).
    let geometry = guard::GuardGeometry {
        surface: &boundary.surface,
        candidates: &cands.points,
        candidate_graph: Some(&cands.adjacency),
    };
    let opts = guard::Options {
        method: guard::Method::Ilp,
        ..Default::default()
    };
    let guards = guard::guard_with_geometry(&matrix, &geometry, &opts, &progress)?;
    let points: Vec<_> = guards
        .guards
        .iter()
        .map(|&c| cands.points[c as usize])
        .collect();
    println!(
        "guards: {} ({:?}, lower bound {})",
        points.len(),
        guards.status,
        guards.lower_bound
    );
    for p in &points {
        println!("  guard at [{:.4}, {:.4}, {:.4}]", p[0], p[1], p[2]);
    }

    // Star decomposition: every part is certified star-shaped w.r.t. its guard, exactly.
    let d = decompose::decompose(mesh, &points, &Default::default(), &progress)?;
    for p in &d.parts {
        println!(
            "  part {}: {} tets, certified {}, guard vertex {}",
            p.id, p.tets, p.certificate.certified, p.guard_vertex
        );
    }

    // A bijective map of every part onto the unit ball, verified tet by tet.
    let guard_vertex: Vec<u32> = d.parts.iter().map(|p| p.guard_vertex).collect();
    let maps = pipeline::ball_maps(
        &d.mesh,
        &d.part_of_tet,
        &guard_vertex,
        &param::Options::default(),
        &progress,
    )?;
    for m in &maps {
        println!(
            "  ball map {}: {} tets, bijective {}, inverted {}, sphere error {:.1e}",
            m.part,
            m.map.tets.len(),
            m.map.success,
            m.map.inverted,
            m.map.sphere_error
        );
    }

    // The same in one call, written to a result directory and re-verified from its files.
    let (input, input_name) = pipeline::load_input(&format!("builtin:{name}"))?;
    let run = pipeline::run(input, &pipeline::RunOptions::default(), &progress)?;
    let dir = std::env::temp_dir().join(format!("stardec-example-{}", std::process::id()));
    let out = output::OutputOptions {
        input_name,
        ..Default::default()
    };
    let files = output::write_run(&dir, &run, &out)?;
    let report = check::check_dir(&dir)?;
    println!(
        "pipeline::run wrote {} files to {}; check: {}",
        files.len(),
        dir.display(),
        if report.ok {
            "every check passed"
        } else {
            "FAILED"
        }
    );
    std::fs::remove_dir_all(&dir).map_err(|e| stardec::Error::io(&dir, e))?;
    Ok(())
}
