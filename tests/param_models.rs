//! Ball maps of star parts carved from TetGen meshes of the shared models (irregular tets,
//! slivers, sharp CAD features), until the decomposition stage provides real parts.
//!
//! A part is grown greedily from the star of a guard vertex: a face neighbour is added when
//! every face it would add to the boundary has the guard strictly on its inner side (exact
//! `orient3d`), so the part is star-shaped with the guard strictly inside its kernel by
//! construction. Each part is mapped with MFS (must succeed, verify must agree) and FEM (for
//! the comparison counts, printed).
//!
//! The models are read from `../shared/models`; the test fails with a clear message when they
//! are absent.

use std::collections::BinaryHeap;

use stardec::geometry::predicates::{orient3d, Sign};
use stardec::mesh::{Point, TetMesh, NONE, TET_FACES};
use stardec::param::{ball_map, fem_ball_map, verify, Options};
use stardec::tetrahedralize::{tetrahedralize, MaxVolume, Options as TetOptions};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

fn load(name: &str) -> TetMesh {
    let path = std::path::Path::new(MODELS).join(name);
    assert!(
        path.exists(),
        "shared test model {} is missing: these tests need ../shared/models",
        path.display()
    );
    let surface = stardec::io::read_surface(&path).expect("read model");
    let opt = TetOptions {
        max_volume: MaxVolume::FractionOfSolid(1.0 / 20_000.0),
        ..TetOptions::default()
    };
    tetrahedralize(&surface, &opt).expect("tetrahedralize")
}

/// Greedy star part around vertex `g` of `mesh`, at most `max_tets` tets, compacted.
/// Returns the part and the guard's id in it.
fn carve(mesh: &TetMesh, g: u32, max_tets: usize) -> Option<(TetMesh, u32)> {
    let adj = mesh.adjacency().ok()?;
    let vt = mesh.vertex_tets();
    let gp = mesh.positions[g as usize];
    let mut in_part = vec![false; mesh.tets.len()];
    let mut count = 0;
    let dist = |t: usize| {
        let c = mesh.corners(t);
        let m = [
            (c[0][0] + c[1][0] + c[2][0] + c[3][0]) / 4.0 - gp[0],
            (c[0][1] + c[1][1] + c[2][1] + c[3][1]) / 4.0 - gp[1],
            (c[0][2] + c[1][2] + c[2][2] + c[3][2]) / 4.0 - gp[2],
        ];
        m[0] * m[0] + m[1] * m[1] + m[2] * m[2]
    };
    // Min-heap on distance (negated, as integer bits of a non-negative float keep order).
    let mut heap: BinaryHeap<(std::cmp::Reverse<u64>, u32)> = BinaryHeap::new();
    for &t in vt.row(g as usize) {
        in_part[t as usize] = true;
        count += 1;
    }
    let push_neighbours =
        |t: usize, heap: &mut BinaryHeap<(std::cmp::Reverse<u64>, u32)>, in_part: &[bool]| {
            for &n in &adj.neighbors[t] {
                if n != NONE && !in_part[n as usize] {
                    heap.push((std::cmp::Reverse(dist(n as usize).to_bits()), n));
                }
            }
        };
    for &t in vt.row(g as usize) {
        push_neighbours(t as usize, &mut heap, &in_part);
    }
    while let Some((_, t)) = heap.pop() {
        if count >= max_tets {
            break;
        }
        let t = t as usize;
        if in_part[t] {
            continue;
        }
        let ok = (0..4).all(|i| {
            let n = adj.neighbors[t][i];
            if n != NONE && in_part[n as usize] {
                return true;
            }
            let f = TET_FACES[i];
            let v = &mesh.tets[t];
            let p = |k: usize| &mesh.positions[v[f[k]] as usize];
            orient3d(p(0), p(1), p(2), &gp) == Sign::Negative
        });
        if ok {
            in_part[t] = true;
            count += 1;
            push_neighbours(t, &mut heap, &in_part);
        }
    }
    let mut id = vec![u32::MAX; mesh.positions.len()];
    let mut positions: Vec<Point> = Vec::new();
    let mut tets = Vec::with_capacity(count);
    for (t, tet) in mesh.tets.iter().enumerate() {
        if !in_part[t] {
            continue;
        }
        let mut nt = [0u32; 4];
        for k in 0..4 {
            let v = tet[k] as usize;
            if id[v] == u32::MAX {
                id[v] = positions.len() as u32;
                positions.push(mesh.positions[v]);
            }
            nt[k] = id[v];
        }
        tets.push(nt);
    }
    Some((
        TetMesh {
            positions,
            tets,
            labels: None,
        },
        id[g as usize],
    ))
}

fn run_model(name: &str, parts_wanted: usize, max_tets: usize) {
    let mesh = load(name);
    let adj = mesh.adjacency().unwrap();
    let b = mesh.boundary(&adj);
    let interior: Vec<u32> = (0..mesh.positions.len() as u32)
        .filter(|&v| b.of_mesh[v as usize] == NONE)
        .collect();
    assert!(!interior.is_empty());
    eprintln!(
        "{name}: {} tets, {} interior vertices",
        mesh.tets.len(),
        interior.len()
    );
    let opt = Options::default();
    let mut done = 0;
    let mut tried = 0;
    let mut fem_inverted = Vec::new();
    let mut mfs_inverted = Vec::new();
    let mut splits = 0;
    let step = (interior.len() / (4 * parts_wanted)).max(1);
    for &g in interior.iter().step_by(step) {
        if done >= parts_wanted {
            break;
        }
        tried += 1;
        let Some((part, pg)) = carve(&mesh, g, max_tets) else {
            continue;
        };
        if part.tets.len() < 1000 {
            continue;
        }
        let m = ball_map(&part, pg, &opt).unwrap();
        let rep = verify(&part, &m);
        let f = fem_ball_map(&part, pg, &opt).unwrap();
        let r = m.residuals.unwrap();
        eprintln!(
            "  part {done} (guard {g}): {} tets; MFS inverted {}→{} flat {}→{} splits {} fixes {} residual held-out max {:.2e} mean {:.2e} vol ratio min {:.2e} sj min {:.2e} mean {:.2e} {:.2}s | FEM inverted {}→{} splits {} {:.2}s",
            part.tets.len(),
            m.initial_inverted,
            m.inverted,
            m.initial_flat,
            m.flat,
            m.splits.len(),
            m.fixes.len(),
            r.held_out_max,
            r.held_out_mean,
            m.volume_ratio.min,
            m.scaled_jacobian.min,
            m.scaled_jacobian.mean,
            m.seconds,
            f.initial_inverted,
            f.inverted,
            f.splits.len(),
            f.seconds
        );
        assert!(
            m.success,
            "MFS map of part around vertex {g} of {name} failed: {:?}",
            m.fixes
        );
        assert!(rep.ok, "verify disagrees: {rep:?}");
        assert_eq!(verify(&part, &f).ok, f.success);
        mfs_inverted.push(m.initial_inverted);
        splits += m.splits.len();
        fem_inverted.push(f.initial_inverted);
        done += 1;
    }
    eprintln!("{name}: {done} parts of {tried} tried; initial inverted MFS {mfs_inverted:?} FEM {fem_inverted:?}");
    assert_eq!(
        done, parts_wanted,
        "could not carve {parts_wanted} parts of ≥ 1000 tets from {name}"
    );
    // These parts need refinement: the edge bisections were replayed by verify above.
    assert!(splits > 0, "expected refinement on {name}");
}

#[test]
fn spot_parts() {
    run_model("spot.obj", 3, 15_000);
}

#[test]
fn fandisk_parts() {
    run_model("fandisk.obj", 3, 15_000);
}
