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
    assert!(m.success, "map reports failure: {} inverted, {} flat", m.inverted, m.flat);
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
            assert!(w > prev, "w not increasing along ray to vertex {v} at t={t}: {w} <= {prev}");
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
    check_shape("cube", &part, g, 5e-3);
}

#[test]
fn ball_map_is_close_to_identity() {
    let (part, g) = grid::ball(10).unwrap();
    let m = check_shape("ball", &part, g, 1e-2);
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
        let d = ((q[0] - p[0] / rho).powi(2) + (q[1] - p[1] / rho).powi(2) + (q[2] - p[2] / rho).powi(2)).sqrt();
        worst = worst.max(d);
    }
    assert!(worst < 0.03, "ball map deviates from the identity by {worst}");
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
    check_shape("plus", &part, g, 0.3);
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
    let e = ball_map(&part, g, &Options::default()).unwrap_err().to_string();
    assert!(e.contains("not star-shaped"), "{e}");
    let e = fem_ball_map(&part, g, &Options::default()).unwrap_err().to_string();
    assert!(e.contains("not star-shaped"), "{e}");
}

#[test]
fn guard_on_boundary_is_reported() {
    let (part, _) = grid::cube(4).unwrap();
    let g = grid::vertex_at(&part, &[1.0, 0.0, 0.0]).unwrap();
    let e = ball_map(&part, g, &Options::default()).unwrap_err().to_string();
    assert!(e.contains("boundary"), "{e}");
}
