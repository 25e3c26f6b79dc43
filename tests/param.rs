//! Ball maps of star parts built in the tests (Kuhn grids): bijectivity (exact), boundary on
//! the sphere, closed ball, residuals, monotonicity along rays, guard at the origin, known
//! answers (ball ≈ identity), detection of a guard outside the kernel, independent verify.

use stardec::geometry::predicates::{orient3d, Sign};
use stardec::mesh::{Point, TetMesh};
use stardec::param::{ball_map, fem_ball_map, grid, verify, BallMap, Options};

fn summary(name: &str, m: &BallMap) {
    eprintln!(
        "{name}: {:?} tets {} inverted {}→{} flat {}→{} splits {} w_out {} nonmono {} res {:?} vol {:?} sj {:?} src {} off {} fixes {:?} {:.3}s",
        m.method,
        m.tets.len(),
        m.initial_inverted,
        m.inverted,
        m.initial_flat,
        m.flat,
        m.splits.len(),
        m.w_out_of_range,
        m.nonmonotone_vertices,
        m.residuals.map(|r| (r.fit_max, r.fit_mean, r.held_out_max, r.held_out_mean)),
        m.volume_ratio,
        m.scaled_jacobian,
        m.sources,
        m.offset,
        m.fixes,
        m.seconds
    );
}

/// Everything the task demands of a successful map, checked here independently of the
/// numbers the map reports about itself.
fn assert_bijective(part: &TetMesh, guard: u32, m: &BallMap) {
    assert!(
        m.success,
        "map reports failure: {} inverted, {} flat",
        m.inverted, m.flat
    );
    assert_eq!(m.inverted, 0);
    assert_eq!(m.flat, 0);
    // Exact orientation of every mapped tet, recomputed here.
    for t in &m.tets {
        let p = |i: usize| &m.positions[t[i] as usize];
        assert_eq!(orient3d(p(0), p(1), p(2), p(3)), Sign::Positive);
    }
    // Guard at the origin.
    assert_eq!(m.positions[guard as usize], [0.0; 3]);
    // Boundary vertices of the part on the sphere, all vertices in the closed ball.
    let adj = part.adjacency().unwrap();
    let b = part.boundary(&adj);
    for &v in &b.to_mesh {
        let p = m.positions[v as usize];
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((r - 1.0).abs() <= 1e-9, "boundary vertex {v} at radius {r}");
    }
    for (v, p) in m.positions.iter().enumerate() {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!(r <= 1.0 + 1e-9, "vertex {v} at radius {r}");
    }
    // Independent re-verification.
    let rep = verify(part, m);
    assert!(rep.ok, "verify: {rep:?}");
    assert_eq!(rep.inverted, 0);
}

/// w increases strictly along sampled rays from the guard, up to 90% of the way to the
/// boundary and as long as `1 − w` exceeds 20× the mean boundary residual (beyond that the
/// exact increase is below the fit error: in long arms the Green's function decays
/// exponentially and `w` is within 1e-3 of 1 well inside).
fn assert_monotone_rays(part: &TetMesh, guard: u32, m: &BallMap) {
    let field = m.field.as_ref().expect("MFS field");
    let resolved = 1.0 - 20.0 * m.residuals.unwrap().held_out_mean;
    let mut checked = 0;
    let g = part.positions[guard as usize];
    let adj = part.adjacency().unwrap();
    let b = part.boundary(&adj);
    let step = (b.to_mesh.len() / 60).max(1);
    for &v in b.to_mesh.iter().step_by(step) {
        let q = part.positions[v as usize];
        let mut prev = 0.0;
        for k in 1..=40 {
            // stop short of the boundary, where the fit residual (largest at re-entrant edges) lives
            let t = 0.9 * k as f64 / 40.0;
            let p: Point = [
                g[0] + t * (q[0] - g[0]),
                g[1] + t * (q[1] - g[1]),
                g[2] + t * (q[2] - g[2]),
            ];
            let w = field.w(&p);
            if prev > resolved {
                break;
            }
            assert!(
                w > prev,
                "w not increasing along ray to vertex {v} at t={t}: {w} <= {prev}"
            );
            checked += 1;
            prev = w;
        }
    }
    assert!(checked > 100, "only {checked} ray samples checked");
}

/// `max_res`: bound on the largest held-out boundary residual (large at re-entrant edges,
/// where the exact Green's function has a singular gradient and MFS converges slowly).
fn check_shape(name: &str, part: &TetMesh, guard: u32, max_res: f64) -> BallMap {
    let opt = Options::default();
    let m = ball_map(part, guard, &opt).unwrap();
    summary(name, &m);
    assert_bijective(part, guard, &m);
    assert_monotone_rays(part, guard, &m);
    let r = m.residuals.unwrap();
    assert!(r.held_out_max < max_res && r.held_out_mean < 2e-2, "{r:?}");
    let f = fem_ball_map(part, guard, &opt).unwrap();
    summary(&format!("{name} (FEM)"), &f);
    m
}

#[test]
fn cube_guard_at_centre() {
    let (part, g) = grid::cube(8).unwrap();
    check_shape("cube", &part, g, 1.5e-2);
}

#[test]
fn ball_map_is_close_to_identity() {
    let (part, g) = grid::ball(10).unwrap();
    check_shape("ball", &part, g, 1.5e-2);
    // The harmonic map itself: smoothing (on by default) moves the vertices of the worst tets
    // off it.
    let unsmoothed = Options {
        smooth: false,
        ..Options::default()
    };
    let m = ball_map(&part, g, &unsmoothed).unwrap();
    // The exact map of a ball about its centre is p ↦ p/ρ (w = r/ρ, ρ = 1 up to the
    // polyhedral boundary): compare interior vertices.
    let rho = m.field.as_ref().unwrap().rho;
    let mut worst: f64 = 0.0;
    for (v, p) in part.positions.iter().enumerate() {
        let q = m.positions[v];
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if r > 0.9 {
            continue;
        }
        let d = ((q[0] - p[0] / rho).powi(2)
            + (q[1] - p[1] / rho).powi(2)
            + (q[2] - p[2] / rho).powi(2))
        .sqrt();
        worst = worst.max(d);
    }
    assert!(
        worst < 0.03,
        "ball map deviates from the identity by {worst}"
    );
    assert!((rho - 1.0).abs() < 0.02, "rho {rho}");
}

#[test]
fn l_block_guard_in_kernel() {
    let (part, g) = grid::l_block(4).unwrap();
    check_shape("L-block", &part, g, 0.2);
}

#[test]
fn plus_block_guard_at_centre() {
    let (part, g) = grid::plus_block(4).unwrap();
    // 0.30 measured with the default single source round (the bound was 0.3 with three
    // rounds driven by the largest error; the rounds now follow the mean, 0.013 here).
    check_shape("plus", &part, g, 0.35);
}

#[test]
fn star_blob_guard_at_centre() {
    let (part, g) = grid::star_blob(10, 0.15).unwrap();
    check_shape("blob", &part, g, 2e-2);
}

#[test]
fn guard_outside_kernel_is_reported() {
    let (part, _) = grid::l_block(4).unwrap();
    // (1.5, 0.5, 0.5) is inside the L but sees the far side of the other arm's inner face x = 1.
    let g = grid::vertex_at(&part, &[1.5, 0.5, 0.5]).unwrap();
    let e = ball_map(&part, g, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not star-shaped"), "{e}");
    let e = fem_ball_map(&part, g, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not star-shaped"), "{e}");
}

#[test]
fn guard_on_boundary_is_reported() {
    let (part, _) = grid::cube(4).unwrap();
    let g = grid::vertex_at(&part, &[1.0, 0.0, 0.0]).unwrap();
    let e = ball_map(&part, g, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("boundary"), "{e}");
}

#[test]
fn fixes_are_real_and_replayable_by_verify() {
    // The FEM radial coordinate of a cube inverts tets near the boundary (a point Dirichlet
    // condition pushes every vertex towards the sphere); the fixes (radial repair + edge
    // bisection) must remove every inversion, and verify must replay the splits.
    let (part, g) = grid::cube(8).unwrap();
    let raw = fem_ball_map(
        &part,
        g,
        &Options {
            repair: false,
            ..Options::default()
        },
    )
    .unwrap();
    assert!(
        raw.initial_inverted > 0,
        "expected FEM inversions on the cube"
    );
    assert_eq!(raw.inverted, raw.initial_inverted);
    assert!(!raw.success);
    let rep = verify(&part, &raw);
    assert!(!rep.ok);
    assert_eq!(
        rep.inverted, raw.inverted,
        "verify must find the same inverted tets"
    );
    let fixed = fem_ball_map(&part, g, &Options::default()).unwrap();
    summary("cube FEM fixed", &fixed);
    assert!(!fixed.fixes.is_empty());
    assert_bijective(&part, g, &fixed);
    // Refinement (if any) keeps the part: the children of each tet fill exactly its volume.
    // (Refinement is exercised heavily, with verify replaying it, in tests/param_models.rs.)
    let mut child_volume = vec![0.0; part.tets.len()];
    // original-space positions of added vertices: replay midpoints
    let mut orig = part.positions.clone();
    for &[a, b] in &fixed.splits {
        let (p, q) = (orig[a as usize], orig[b as usize]);
        orig.push([
            0.5 * (p[0] + q[0]),
            0.5 * (p[1] + q[1]),
            0.5 * (p[2] + q[2]),
        ]);
    }
    for (t, tet) in fixed.tets.iter().enumerate() {
        let c = |i: usize| &orig[tet[i] as usize];
        child_volume[fixed.parent[t] as usize] += stardec::mesh::tet_volume(c(0), c(1), c(2), c(3));
    }
    for (t, v) in child_volume.iter().enumerate() {
        let c = part.corners(t);
        let v0 = stardec::mesh::tet_volume(c[0], c[1], c[2], c[3]);
        assert!(
            (v - v0).abs() <= 1e-12 * v0.abs().max(1.0),
            "tet {t}: {v} vs {v0}"
        );
    }
}

#[test]
fn poor_fit_is_repaired_not_hidden() {
    // Very few sources: a bad field with defects; the result must still be bijective (after
    // fixes) or report failure honestly — and verify must agree with the report.
    let (part, g) = grid::star_blob(8, 0.15).unwrap();
    let opt = Options {
        sources: 6,
        max_sources: 6,
        offsets: vec![4.0],
        ..Options::default()
    };
    let m = ball_map(&part, g, &opt).unwrap();
    summary("blob, 6 sources", &m);
    let rep = verify(&part, &m);
    assert_eq!(rep.ok, m.success, "{rep:?}");
    assert_eq!(rep.inverted, m.inverted);
    assert_eq!(rep.flat, m.flat);
    if m.success {
        assert_bijective(&part, g, &m);
    }
}

#[test]
fn verify_detects_tampering() {
    let (part, g) = grid::cube(6).unwrap();
    let m = ball_map(&part, g, &Options::default()).unwrap();
    assert!(verify(&part, &m).ok);
    // Swap two interior vertices' images: tets invert.
    let mut bad = m.clone();
    let interior: Vec<usize> = (0..part.positions.len())
        .filter(|&v| {
            let p = m.positions[v];
            v != g as usize && p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 0.5
        })
        .collect();
    bad.positions
        .swap(interior[0], interior[interior.len() - 1]);
    let rep = verify(&part, &bad);
    assert!(!rep.ok && rep.inverted > 0, "{rep:?}");
    // A boundary vertex pulled off the sphere.
    let mut bad = m.clone();
    let adj = part.adjacency().unwrap();
    let v = part.boundary(&adj).to_mesh[0] as usize;
    bad.positions[v] = [
        bad.positions[v][0] * 0.999,
        bad.positions[v][1] * 0.999,
        bad.positions[v][2] * 0.999,
    ];
    let rep = verify(&part, &bad);
    assert!(!rep.ok && rep.sphere_error > 1e-4, "{rep:?}");
    // A stored tet list that is not the part's.
    let mut bad = m.clone();
    bad.tets.swap(0, 1);
    assert!(!verify(&part, &bad).ok);
    // A split that is not an edge.
    let mut bad = m.clone();
    bad.splits.push([0, g]);
    assert!(!verify(&part, &bad).problems.is_empty());
}

#[test]
fn deterministic_across_thread_counts() {
    let (part, g) = grid::l_block(4).unwrap();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut m = ball_map(&part, g, &Options::default()).unwrap();
                m.seconds = 0.0;
                let mut f = fem_ball_map(&part, g, &Options::default()).unwrap();
                f.seconds = 0.0;
                (m, f)
            })
    };
    let a = run(1);
    let b = run(2);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    // The repair path (Gauss–Seidel radii, LP, refinement) too: FEM on a blob needs it.
    let (blob, bg) = grid::star_blob(6, 0.15).unwrap();
    let fem = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut f = fem_ball_map(&blob, bg, &Options::default()).unwrap();
                f.seconds = 0.0;
                f
            })
    };
    let (f1, f2) = (fem(1), fem(2));
    assert!(f1.initial_inverted > 0 && !f1.fixes.is_empty());
    assert_eq!(f1, f2);
}

#[test]
fn invalid_parts_are_errors_naming_the_element() {
    let (mut part, g) = grid::cube(2).unwrap();
    part.tets[3].swap(0, 1);
    let e = ball_map(&part, g, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tet 3") && e.contains("positively oriented"),
        "{e}"
    );
    let (mut part, g) = grid::cube(2).unwrap();
    part.tets[0][2] = 999;
    let e = ball_map(&part, g, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("999"), "{e}");
    let (part, _) = grid::cube(2).unwrap();
    let e = ball_map(&part, 12345, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("12345"), "{e}");
}

#[test]
fn guard_on_kernel_boundary_is_moved_inside_and_verified() {
    // (1, ½, ½) lies on the plane x = 1 of the inner face of the L's y-arm: not strictly
    // inside the kernel. With move_guard the guard goes to the kernel's Chebyshev centre.
    let (part, _) = grid::l_block(4).unwrap();
    let g = grid::vertex_at(&part, &[1.0, 0.5, 0.5]).unwrap();
    let strict = Options {
        move_guard: false,
        ..Options::default()
    };
    let e = ball_map(&part, g, &strict).unwrap_err().to_string();
    assert!(e.contains("on its plane"), "{e}");
    let m = ball_map(&part, g, &Options::default()).unwrap();
    summary("L-block, guard moved", &m);
    assert!(
        matches!(m.fixes.first(), Some(stardec::param::Fix::MoveGuard { .. })),
        "{:?}",
        m.fixes
    );
    let p = m.guard_position;
    assert!(p[0] < 1.0 && p != part.positions[g as usize], "{p:?}");
    let mut moved = part.clone();
    moved.positions[g as usize] = p;
    assert_bijective(&moved, g, &m);
    let rep = verify(&part, &m);
    assert!(rep.ok && rep.guard_moved, "{rep:?}");
}

#[test]
fn json_round_trip_reverifies() {
    // `stardec check` re-verifies from files: the map must survive serialization exactly.
    let (part, g) = grid::star_blob(6, 0.15).unwrap();
    let m = fem_ball_map(&part, g, &Options::default()).unwrap();
    assert!(m.success);
    let text = serde_json::to_string(&m).unwrap();
    let back: BallMap = serde_json::from_str(&text).unwrap();
    // serde_json without its `float_roundtrip` feature may parse a float 1 ulp off: count.
    let off = back
        .positions
        .iter()
        .zip(&m.positions)
        .filter(|(a, b)| a != b)
        .count();
    eprintln!(
        "positions changed by the JSON round trip: {off} of {}",
        m.positions.len()
    );
    assert_eq!(back.tets, m.tets);
    assert_eq!(back.splits, m.splits);
    let rep = verify(&part, &back);
    assert!(rep.ok, "{rep:?}");
}

/// The hard part of the shared tet mesh `cheburashka.msh` (part 8): decomposed with
/// recentring to Chebyshev centres only (`unblock: false`, the decomposition this part was
/// found in) from the guards the default pipeline chose for it then
/// ([`CHEBURASHKA_MSH_GUARDS`], pinned so that skeleton and guarding changes do not move it),
/// the part whose guard is nearest to where that part's guard is. Read from `../shared/`
/// (never copied into the repository); panics when it is missing.
fn cheburashka_msh_part() -> (TetMesh, u32) {
    use stardec::pipeline;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/tetmeshes/cheburashka.msh"
    );
    let path = std::path::Path::new(path);
    assert!(
        path.exists(),
        "shared test data missing: {}",
        path.display()
    );
    let mesh = stardec::io::read_tet_mesh(path).unwrap();
    let prepared = pipeline::prepare(stardec::io::Input::Tets(mesh), &Default::default()).unwrap();
    // The fixture is the part that this decomposition (the guards as seeds, no unblocking)
    // has.
    let opts = stardec::decompose::Options {
        unblock: false,
        seed_candidates: 0,
        ..Default::default()
    };
    let d = stardec::decompose::decompose(
        &prepared.mesh,
        &CHEBURASHKA_MSH_GUARDS,
        &opts,
        &stardec::progress::Progress::hidden(),
    )
    .unwrap();
    let want = [0.3495, 0.3346, 0.4944];
    let dist = |p: &Point| (0..3).map(|k| (p[k] - want[k]).powi(2)).sum::<f64>();
    let k = (0..d.parts.len())
        .min_by(|&a, &b| {
            dist(&d.parts[a].guard_position).total_cmp(&dist(&d.parts[b].guard_position))
        })
        .unwrap();
    let (part, global) = pipeline::part_mesh(&d.mesh, &d.part_of_tet, k as u32);
    let g = global
        .iter()
        .position(|&v| v == d.parts[k].guard_vertex)
        .unwrap() as u32;
    (part, g)
}

/// The guards of `cheburashka.msh` by the default pipeline at 3dbbac9.
const CHEBURASHKA_MSH_GUARDS: [Point; 10] = [
    [0.70160737948741, 0.3249755275203031, 0.4806845903972457],
    [0.28300710466881757, 0.33880782042888063, 0.4714343200261817],
    [0.8897133217634786, 0.7565485388555391, 0.4889559791333304],
    [0.5595670296146802, 0.7583729544198032, 0.46457816389032935],
    [0.7513314787767211, 0.6719759049013293, 0.4895755900994443],
    [0.19578586938513481, 0.739738766378436, 0.5019488967002443],
    [0.48288192005051644, 0.7235601103400445, 0.6479673919058477],
    [0.5366047692779996, 0.17193437108593335, 0.5598003831964941],
    [0.34827278398625783, 0.36311270432467363, 0.4791040943677683],
    [0.48620570201270064, 0.14730191182996502, 0.4312056578172218],
];

#[test]
fn coarse_thin_part_is_bijective_with_firm_lp() {
    // Part 8 of cheburashka.msh: 2923 vertices, most on the boundary, poor MFS fit (held-out
    // mean |w - 1| ~ 0.46). The default portfolio members leave tets inverted; with an
    // unlimited repair budget a firm-LP member must leave none, and verify must agree. With
    // the default budget the portfolio stops early and the cone fallback maps the part.
    let (part, g) = cheburashka_msh_part();
    let unlimited = Options {
        repair_budget: u64::MAX,
        ..Options::default()
    };
    let m = ball_map(&part, g, &unlimited).unwrap();
    summary("cheburashka.msh part 8", &m);
    assert!(m.initial_inverted > 0);
    assert!(
        m.fixes
            .iter()
            .any(|f| matches!(f, stardec::param::Fix::FirmLp { .. })),
        "expected a firm-LP attempt: {:?}",
        m.fixes
    );
    assert_eq!(m.construction, stardec::param::Construction::Harmonic);
    assert_bijective(&part, g, &m);
    let d = ball_map(&part, g, &Options::default()).unwrap();
    assert!(d.success, "default options: not bijective");
    assert!(verify(&part, &d).ok);
}
