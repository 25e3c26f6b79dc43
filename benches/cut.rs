//! Shadow cuts, one guard at a time (issue "cut cells", step 2): what a guard can take on the
//! input tets and on the tets cut along its shadow planes, against what it sees.
//!
//! Inputs: the shared tet meshes (../shared/tetmeshes). Guards: the stand-in guarding of the
//! decompose bench (greedy cover over tet-centroid candidates), not timed. Per guard:
//! - *visible*: the fraction of the solid's volume the guard sees, estimated from 4000 points
//!   drawn uniformly in the solid (fixed seed), each tested exactly (`Scene::segment_is_clear`);
//! - *reach*: the volume of the tets a lone guard could take by the growth's exact face rule
//!   (`decompose::lone_reach`), on the input mesh and after `decompose::shadow::cut_shadows`;
//! - tets before and after, cut planes, edge splits; the cut's time as a ratio to one pass of
//!   `TetMesh::adjacency()` over the same mesh measured in the same run.
//!
//! Run: `cargo bench --bench cut` (`STARDEC_BENCH_QUICK=1`: 3 guards per mesh;
//! `STARDEC_BENCH_MODES_ONLY=1`: only the decomposition modes table;
//! `STARDEC_BENCH_ONLY=spot.node,fandisk.vtk`: those meshes only; `STARDEC_FULLY_VISIBLE=1`:
//! cut behind silhouette edges with both ends visible only; `STARDEC_KEEP_BOUNDARY=1`: never
//! split a boundary edge). `STARDEC_DIAG=1` also prints, per guard, why the tets whose four
//! vertices it sees are still out of its reach on the cut mesh: walking upstream across entry
//! faces, the first tet met that has a hidden vertex (a *blocker*) or a boundary entry face;
//! and for the first blockers the boundary edge nearest the ray through the point where
//! visibility changes on one of their edges (`STARDEC_DIAG_SIDES=1`: also the sides of
//! their vertices for each cut plane they straddle; `STARDEC_NIN=` the input vertex count
//! marks cut vertices with `*`).

#[path = "../tests/decompose_common/mod.rs"]
mod decompose_common;
#[path = "results/mod.rs"]
mod results;

use stardec::decompose::cut::Cutter;
use stardec::decompose::shadow::{cut_shadows, ShadowOptions};
use stardec::mesh::{tet_volume, Point, TetMesh};
use stardec::visibility::Scene;
use std::path::Path;
use std::time::Instant;

fn volume_of(mesh: &TetMesh, tets: &[u32]) -> f64 {
    tets.iter()
        .map(|&t| {
            let q = mesh.corners(t as usize);
            tet_volume(q[0], q[1], q[2], q[3])
        })
        .sum()
}

/// `n` points uniform in the solid (tets drawn by volume, then uniform barycentrics).
fn samples(mesh: &TetMesh, n: usize) -> Vec<Point> {
    let mut acc = Vec::with_capacity(mesh.tets.len());
    let mut total = 0.0;
    for t in 0..mesh.tets.len() {
        let q = mesh.corners(t);
        total += tet_volume(q[0], q[1], q[2], q[3]);
        acc.push(total);
    }
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let x = rnd() * total;
            let t = acc.partition_point(|&a| a < x).min(mesh.tets.len() - 1);
            let mut w = [rnd(), rnd(), rnd(), rnd()].map(|u: f64| -(u.max(1e-300)).ln());
            let s: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= s);
            let q = mesh.corners(t);
            std::array::from_fn(|k| (0..4).map(|i| w[i] * q[i][k]).sum())
        })
        .collect()
}

fn main() {
    let quick = std::env::var("STARDEC_BENCH_QUICK").is_ok();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/tetmeshes");
    let all = [
        "spot.node",
        "fandisk.vtk",
        "cheburashka.msh",
        "rocker-arm.mesh",
    ];
    let only = std::env::var("STARDEC_BENCH_ONLY").ok();
    let files: Vec<&str> = all
        .into_iter()
        .filter(|f| {
            only.as_deref()
                .map_or(true, |o| o.split(',').any(|x| x == *f))
        })
        .collect();
    let mut table = String::from(
        "| mesh | guard | visible | reach before | reach after | tets before → after | planes | splits | straddling left | cut / adjacency |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let modes_only = std::env::var("STARDEC_BENCH_MODES_ONLY").is_ok();
    if !modes_only {
        print!("{table}");
    }
    for &f in files.iter().filter(|_| !modes_only) {
        let path = Path::new(dir).join(f);
        if !path.exists() {
            eprintln!(
                "benchmark data missing: {} (the shared test data must be present)",
                path.display()
            );
            std::process::exit(1);
        }
        let mesh = stardec::io::read_tet_mesh(&path).expect("read the tet mesh");
        let mesh = stardec::pipeline::prepare(
            stardec::io::Input::Tets(mesh),
            &stardec::tetrahedralize::Options::default(),
        )
        .expect("valid tet mesh")
        .mesh;
        let t0 = Instant::now();
        let adj = mesh.adjacency().expect("adjacency");
        let base = t0.elapsed().as_secs_f64();
        let boundary = mesh.boundary(&adj);
        let scene = Scene::new(&boundary.surface);
        let face_tets: Vec<u32> = boundary.faces.iter().map(|f| f.0).collect();
        let total = mesh.volume();
        let pts = samples(&mesh, 4000);
        let (guards, _) = decompose_common::greedy_guards(&mesh, 300);
        let take = if quick { 3 } else { guards.len().min(8) };
        for (gi, g) in guards.iter().take(take).enumerate() {
            let seen = scene.visible_points(g, &pts).iter().filter(|&&b| b).count();
            let before = stardec::decompose::lone_reach(&mesh, &adj.neighbors, g);
            let mut c = Cutter::new(mesh.clone(), adj.neighbors.clone());
            let t = Instant::now();
            let so = ShadowOptions {
                partly_visible: std::env::var("STARDEC_FULLY_VISIBLE").is_err(),
                ..ShadowOptions::default()
            };
            c.split_boundary = std::env::var("STARDEC_KEEP_BOUNDARY").is_err();
            let r = cut_shadows(&mut c, &scene, &face_tets, g, &so);
            let secs = t.elapsed().as_secs_f64();
            let after = stardec::decompose::lone_reach(&c.mesh, &c.neighbors, g);
            if std::env::var("STARDEC_DIAG").is_ok() {
                diag(&c.mesh, &c.neighbors, &scene, g, &after, &r.cut_planes);
            }
            let row = format!(
                "| {f} | {gi} | {:.1} % | {:.1} % | {:.1} % | {} → {} ({:.2}×) | {} | {} | {} | {:.1}× |\n",
                100.0 * seen as f64 / pts.len() as f64,
                100.0 * volume_of(&mesh, &before) / total,
                100.0 * volume_of(&c.mesh, &after) / total,
                mesh.tets.len(),
                c.mesh.tets.len(),
                c.mesh.tets.len() as f64 / mesh.tets.len() as f64,
                r.planes,
                r.cut.splits,
                r.cut.straddling,
                secs / base.max(1e-9),
            );
            print!("{row}");
            table += &row;
        }
    }
    let modes = decompose_modes(dir, &files);
    if only.is_none() {
        results::write_section(
            "cut-decompose",
            "cut: decomposition modes (`cargo bench --bench cut`)",
            &format!(
                "Paper Table 2 in three modes, same stand-in guards as above: `keep-mesh` (no plane cuts and no cone cells: `Options::interface_cuts = false`, `cone_cells = false`), the default (interface cuts of small parts, cone cells), and shadow cuts of every guard first (`shadow_cut`, within `max_tet_growth` 2). Small: parts under 0.5 % of the solid's volume; target: parts ≤ ⌈1.25 × guards⌉; s / adjacency: the decomposition's time over one `TetMesh::adjacency()` of the same mesh in the same run.\n\n{modes}"
            ),
        );
    }
    if only.is_none() && !modes_only {
        let what = if quick {
            "3 guards per mesh (`STARDEC_BENCH_QUICK=1`)"
        } else {
            "up to 8 guards per mesh"
        };
        results::write_section(
            "cut",
            "cut (`cargo bench --bench cut`)",
            &format!(
                "Shadow cuts one guard at a time, {what}; guards: the decompose bench's stand-in (greedy over tet centroids). Visible: share of the volume the guard sees (4000 uniform points, exact segment tests); reach: share of the volume a lone guard takes by the growth's exact face rule, on the input tets and on the cut tets; cut / adjacency: the cut's time over one `TetMesh::adjacency()` of the same mesh in the same run.\n\n{table}"
            ),
        );
    }
}

/// Table 2 rows: every mesh decomposed in each mode (see the section text in `main`).
fn decompose_modes(dir: &str, files: &[&str]) -> String {
    use stardec::decompose::{decompose, Options};
    let mut table = String::from(
        "| mesh | guards | mode | parts | target | small | tets in → out | s | s / adjacency |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    print!("{table}");
    for f in files {
        let path = Path::new(dir).join(f);
        let mesh = stardec::io::read_tet_mesh(&path).expect("read the tet mesh");
        let mesh = stardec::pipeline::prepare(
            stardec::io::Input::Tets(mesh),
            &stardec::tetrahedralize::Options::default(),
        )
        .expect("valid tet mesh")
        .mesh;
        let t0 = Instant::now();
        std::hint::black_box(mesh.adjacency().expect("adjacency"));
        let base = t0.elapsed().as_secs_f64();
        let total = mesh.volume();
        let (guards, _) = decompose_common::greedy_guards(&mesh, 300);
        let modes = [
            (
                "keep-mesh",
                Options {
                    interface_cuts: false,
                    cone_cells: false,
                    ..Options::default()
                },
            ),
            ("default", Options::default()),
            (
                "shadow cuts",
                Options {
                    shadow_cut: true,
                    ..Options::default()
                },
            ),
        ];
        for (name, opts) in &modes {
            let t = Instant::now();
            let d = decompose(&mesh, &guards, opts, &stardec::progress::Progress::hidden());
            let secs = t.elapsed().as_secs_f64();
            let row = match d {
                Ok(d) => {
                    let small = d.parts.iter().filter(|p| p.volume < 0.005 * total).count();
                    let target = (1.25 * guards.len() as f64).ceil() as usize;
                    format!(
                        "| {f} | {} | {name} | {} | {} | {small} | {} → {} | {secs:.2} | {:.1}× |\n",
                        guards.len(),
                        d.parts.len(),
                        if d.parts.len() <= target { format!("≤ {target} met") } else { format!("≤ {target} not met") },
                        mesh.tets.len(),
                        d.mesh.tets.len(),
                        secs / base.max(1e-9),
                    )
                }
                Err(e) => format!(
                    "| {f} | {} | {name} | failed: {e} | | | | {secs:.2} | |\n",
                    guards.len()
                ),
            };
            print!("{row}");
            table += &row;
        }
    }
    table
}

fn diag(
    mesh: &TetMesh,
    nb: &[[u32; 4]],
    scene: &Scene,
    g: &Point,
    reach: &[u32],
    planes: &[stardec::decompose::cut::Plane],
) {
    let mut blockers = std::collections::BTreeSet::new();
    use stardec::geometry::predicates::{orient3d, Sign};
    let n = mesh.tets.len();
    let mut inr = vec![false; n];
    for &t in reach {
        inr[t as usize] = true;
    }
    let vis: Vec<bool> = scene.visible_points(g, &mesh.positions);
    let full = |t: usize| mesh.tets[t].iter().all(|&v| vis[v as usize]);
    let entry = |t: usize, i: usize| {
        let f = mesh.face(t, i);
        let p = &mesh.positions;
        orient3d(&p[f[0] as usize], &p[f[1] as usize], &p[f[2] as usize], g) != Sign::Negative
    };
    let (mut a, mut bnd_vis, mut bnd_hidden, mut hidden_up, mut other) = (0, 0, 0, 0, 0);
    let mut depth_sum = 0usize;
    for t in 0..n {
        if inr[t] || !full(t) {
            continue;
        }
        a += 1;
        // BFS upstream
        let mut seen = std::collections::HashSet::new();
        let mut q = std::collections::VecDeque::new();
        q.push_back((t, 0usize));
        seen.insert(t);
        let mut found = 0;
        while let Some((u, d)) = q.pop_front() {
            for (i, &m) in nb[u].iter().enumerate() {
                if !entry(u, i) {
                    continue;
                }
                if m == u32::MAX {
                    let f = mesh.face(u, i);
                    if f.iter().all(|&v| vis[v as usize]) {
                        found = 1
                    } else {
                        found = 2
                    }
                } else if !inr[m as usize] && !full(m as usize) {
                    found = 3;
                    blockers.insert(m as usize);
                } else if !inr[m as usize] && seen.insert(m as usize) {
                    q.push_back((m as usize, d + 1));
                }
                if found > 0 {
                    depth_sum += d;
                    break;
                }
            }
            if found > 0 || seen.len() > 5000 {
                break;
            }
        }
        match found {
            1 => bnd_vis += 1,
            2 => bnd_hidden += 1,
            3 => hidden_up += 1,
            _ => other += 1,
        }
    }
    let nr = n - reach.len();
    let (mut straddle, mut bvert, mut nhid) = (0, 0, [0usize; 5]);
    let isb: Vec<bool> = {
        let mut v = vec![false; mesh.positions.len()];
        for (t, row) in nb.iter().enumerate() {
            for (i, &m) in row.iter().enumerate() {
                if m == u32::MAX {
                    for x in mesh.face(t, i) {
                        v[x as usize] = true;
                    }
                }
            }
        }
        v
    };
    let n_in = std::env::var("STARDEC_NIN")
        .ok()
        .and_then(|x| x.parse::<usize>().ok())
        .unwrap_or(0);
    for (k, &b) in blockers.iter().enumerate() {
        let vs = mesh.tets[b];
        if k < 12 {
            forensic(mesh, nb, scene, g, &vs, &vis, planes);
        }
        if k < 6 && std::env::var("STARDEC_DIAG_SIDES").is_ok() {
            for (pi, p) in planes.iter().enumerate() {
                let s: Vec<_> = vs
                    .iter()
                    .map(|&x| p.side(&mesh.positions[x as usize]))
                    .collect();
                if s.contains(&Sign::Positive) && s.contains(&Sign::Negative) {
                    let info: Vec<String> = vs
                        .iter()
                        .zip(&s)
                        .map(|(&x, sg)| {
                            format!(
                                "v{}{}:{:?}:{}",
                                x,
                                if (x as usize) >= n_in { "*" } else { "" },
                                sg,
                                if vis[x as usize] { "lit" } else { "HID" }
                            )
                        })
                        .collect();
                    println!("    blocker {b} plane {pi}: {}", info.join(" "));
                }
            }
        }
        if planes.iter().any(|p| {
            let s: Vec<_> = vs
                .iter()
                .map(|&x| p.side(&mesh.positions[x as usize]))
                .collect();
            s.contains(&Sign::Positive) && s.contains(&Sign::Negative)
        }) {
            straddle += 1;
        }
        if vs.iter().any(|&x| isb[x as usize] && !vis[x as usize]) {
            bvert += 1;
        }
        nhid[vs.iter().filter(|&&x| !vis[x as usize]).count()] += 1;
    }
    println!("  blockers {}: straddle a cut plane {straddle}, have a hidden boundary vertex {bvert}, hidden-vertex count histogram {:?}", blockers.len(), nhid);
    println!("  diag: not reached {nr}, of them all-4-vertices-visible {a}: first cause upstream: boundary entry face all-visible {bnd_vis}, boundary entry face w/ hidden vertex {bnd_hidden}, partially-hidden tet {hidden_up}, none/limit {other}; mean depth {:.1}", depth_sum as f64 / a.max(1) as f64);
}

/// For a blocker: the point X where visibility changes between a lit and a hidden vertex, the
/// boundary edge nearest the ray g → X, and whether that edge is a silhouette, visible, cut.
fn forensic(
    mesh: &TetMesh,
    nb: &[[u32; 4]],
    scene: &Scene,
    g: &Point,
    vs: &[u32; 4],
    vis: &[bool],
    planes: &[stardec::decompose::cut::Plane],
) {
    use stardec::geometry::predicates::{orient3d, Sign};
    let h = vs.iter().copied().find(|&x| !vis[x as usize]).unwrap();
    let l = vs.iter().copied().find(|&x| vis[x as usize]).unwrap();
    let (mut lo, mut hi) = (mesh.positions[l as usize], mesh.positions[h as usize]);
    for _ in 0..60 {
        let m = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        if scene.segment_is_clear(g, &m) {
            lo = m
        } else {
            hi = m
        }
    }
    let x = lo;
    // boundary edges with their two faces
    let mut edges: std::collections::BTreeMap<(u32, u32), Vec<[u32; 3]>> = Default::default();
    for (t, row) in nb.iter().enumerate() {
        for (i, &m) in row.iter().enumerate() {
            if m == u32::MAX {
                let f = mesh.face(t, i);
                for k in 0..3 {
                    let (a, b) = (f[k], f[(k + 1) % 3]);
                    edges.entry((a.min(b), a.max(b))).or_default().push(f);
                }
            }
        }
    }
    let d = [x[0] - g[0], x[1] - g[1], x[2] - g[2]];
    let dl = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let u = [d[0] / dl, d[1] / dl, d[2] / dl];
    // distance from segment ab to the segment g->x (sampled)
    let mut best = (f64::INFINITY, (0u32, 0u32));
    for &(a, b) in edges.keys() {
        let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        for s in 0..=20 {
            let t = s as f64 / 20.0;
            let p = [
                pa[0] + t * (pb[0] - pa[0]),
                pa[1] + t * (pb[1] - pa[1]),
                pa[2] + t * (pb[2] - pa[2]),
            ];
            let w = [p[0] - g[0], p[1] - g[1], p[2] - g[2]];
            let along = (w[0] * u[0] + w[1] * u[1] + w[2] * u[2]).clamp(0.0, dl);
            let q = [
                g[0] + along * u[0] - p[0],
                g[1] + along * u[1] - p[1],
                g[2] + along * u[2] - p[2],
            ];
            let dd = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
            if dd < best.0 {
                best = (dd, (a, b));
            }
        }
    }
    let (a, b) = best.1;
    let fs = &edges[&(a, b)];
    let p = &mesh.positions;
    let sides: Vec<Sign> = fs
        .iter()
        .map(|f| orient3d(&p[f[0] as usize], &p[f[1] as usize], &p[f[2] as usize], g))
        .collect();
    let (pa, pb) = (p[a as usize], p[b as usize]);
    let cut = planes
        .iter()
        .any(|pl| (pl.a == pa && pl.b == pb) || (pl.a == pb && pl.b == pa));
    println!(
        "    blocker: crossing at dist {:.4} of {:.4}; nearest boundary edge ({a},{b}) at {:.2e}: faces vs g {:?}, ends visible {}/{}, cut {}",
        dl, (0..3).map(|k| (p[h as usize][k]-g[k]).powi(2)).sum::<f64>().sqrt(), best.0, sides,
        scene.segment_is_clear(g, &pa), scene.segment_is_clear(g, &pb), cut
    );
}
