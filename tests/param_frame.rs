//! Ball maps do not depend on where the part sits or on its unit, and the cone fallback maps
//! a part bijectively when the harmonic portfolio is not allowed to (no timing here: timing
//! is the param bench's).

use stardec::geometry::predicates::{orient3d, Sign};
use stardec::mesh::{Point, TetMesh};
use stardec::param::{ball_map, grid, same_boundary, verify, Construction, Fix, Options};

/// A map of coordinates (a translation or a scaling of every axis).
type Frame = Box<dyn Fn(f64) -> f64>;

fn moved(part: &TetMesh, f: impl Fn(f64) -> f64) -> TetMesh {
    let mut m = part.clone();
    for p in &mut m.positions {
        *p = [f(p[0]), f(p[1]), f(p[2])];
    }
    m
}

/// A Kuhn-grid ball squashed to an ellipsoid 1 × 0.5 × 0.3 (guard at the centre): its
/// harmonic map has inverted tets to repair.
fn ellipsoid() -> (TetMesh, u32) {
    let (b, g) = grid::ball(12).unwrap();
    (
        grid::deform(&b, |p: &Point| [p[0], 0.5 * p[1], 0.3 * p[2]]).unwrap(),
        g,
    )
}

#[test]
fn translated_and_scaled_parts_repair_the_same_tets() {
    let (part, g) = ellipsoid();
    let base = ball_map(&part, g, &Options::default()).unwrap();
    let repaired = |m: &stardec::param::BallMap| m.initial_inverted + m.initial_flat;
    let n0 = repaired(&base);
    assert!(
        base.success && n0 > 0,
        "the fixture must need repairs: {n0}"
    );
    assert_eq!(base.construction, Construction::Harmonic);
    let cases: [(&str, Frame); 4] = [
        ("+1e3", Box::new(|x| x + 1e3)),
        ("+1e6", Box::new(|x| x + 1e6)),
        ("*1e-3", Box::new(|x| x * 1e-3)),
        ("*1e3", Box::new(|x| x * 1e3)),
    ];
    for (name, f) in cases {
        let p = moved(&part, f);
        let m = ball_map(&p, g, &Options::default()).unwrap();
        let n = repaired(&m);
        eprintln!("{name}: repaired {n} (origin {n0}), fixes {:?}", m.fixes);
        assert!(
            (n as f64 - n0 as f64).abs() <= 0.1 * n0 as f64,
            "{name}: {n} tets to repair instead of {n0}"
        );
        assert!(m.success, "{name}: not bijective");
        assert_eq!(m.construction, Construction::Harmonic, "{name}");
        assert!(verify(&p, &m).ok, "{name}: verify");
    }
}

/// Every check of a successful cone map, recomputed here.
fn assert_cone_bijective(part: &TetMesh, m: &stardec::param::BallMap) {
    assert!(
        m.success,
        "cone map failed: {} inverted, {} flat",
        m.inverted, m.flat
    );
    assert!(matches!(m.construction, Construction::Cone { .. }));
    assert!(m
        .fixes
        .iter()
        .any(|f| matches!(f, Fix::ConeFallback { .. })));
    let mesh = TetMesh {
        positions: m.mesh_positions.clone(),
        tets: m.tets.clone(),
        labels: None,
    };
    // Same solid: the part's own boundary triangles.
    same_boundary(part, &mesh).unwrap();
    for t in &m.tets {
        let o = |i: usize| &m.mesh_positions[t[i] as usize];
        assert_eq!(orient3d(o(0), o(1), o(2), o(3)), Sign::Positive);
        let b = |i: usize| &m.positions[t[i] as usize];
        assert_eq!(orient3d(b(0), b(1), b(2), b(3)), Sign::Positive);
    }
    assert_eq!(m.positions[m.mesh_guard_vertex() as usize], [0.0; 3]);
    for p in &m.positions {
        assert!((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= 1.0 + 1e-9);
    }
    let rep = verify(part, m);
    assert!(rep.ok, "verify: {rep:?}");
    let rep = stardec::param::verify_meshes(&mesh, &m.positions, m.mesh_guard_vertex());
    assert!(rep.ok, "verify_meshes: {rep:?}");
}

#[test]
fn cone_fallback_maps_a_part_the_portfolio_may_not_repair() {
    let (part, g) = ellipsoid();
    // No repair budget: the harmonic map keeps its inverted tets ...
    let none = Options {
        repair_budget: 0,
        fallback: false,
        ..Options::default()
    };
    let h = ball_map(&part, g, &none).unwrap();
    assert!(
        !h.success && h.inverted > 0,
        "the harmonic map must fail here"
    );
    // ... and the fallback replaces it by a bijective cone map.
    let opts = Options {
        repair_budget: 0,
        ..Options::default()
    };
    let m = ball_map(&part, g, &opts).unwrap();
    assert_cone_bijective(&part, &m);
    assert!(m.distortion.scaled_jacobian.min > 0.0);
    // The same far from the origin.
    let far = moved(&part, |x| x + 1e6);
    let m = ball_map(&far, g, &opts).unwrap();
    assert_cone_bijective(&far, &m);
}

#[test]
fn verify_rejects_a_tampered_cone_map() {
    let (part, g) = ellipsoid();
    let opts = Options {
        repair_budget: 0,
        ..Options::default()
    };
    let m = ball_map(&part, g, &opts).unwrap();
    assert!(verify(&part, &m).ok);
    // An inner vertex pushed through the apex inverts its tets.
    let mut bad = m.clone();
    let v = bad.positions.len() - 1;
    let p = bad.positions[v];
    bad.positions[v] = [-p[0], -p[1], -p[2]];
    assert!(!verify(&part, &bad).ok);
    // A cone over another boundary is not this part's.
    let mut other = m.clone();
    other.tets.swap(0, 1);
    assert!(!verify(&part, &other).ok);
    // The apex outside the kernel.
    let mut out = m.clone();
    out.guard_position = [10.0, 0.0, 0.0];
    assert!(!verify(&part, &out).ok);
}

#[test]
fn layered_cone_is_positive_in_both_spaces() {
    let (part, g) = ellipsoid();
    let opts = Options {
        repair_budget: 0,
        ..Options::default()
    };
    let m = ball_map(&part, g, &opts).unwrap();
    let Construction::Cone { layers, .. } = m.construction else {
        panic!("not a cone")
    };
    eprintln!(
        "layers {layers}, {} tets (part {}), distortion {:?}",
        m.tets.len(),
        part.tets.len(),
        m.distortion
    );
    assert!(layers > 1, "the fixture is fine enough for layers");
    assert_cone_bijective(&part, &m);
}

#[test]
fn same_boundary_detects_a_mesh_that_is_not_the_part() {
    let (part, g) = ellipsoid();
    let opts = Options {
        repair_budget: 0,
        ..Options::default()
    };
    let m = ball_map(&part, g, &opts).unwrap();
    let mut mesh = TetMesh {
        positions: m.mesh_positions.clone(),
        tets: m.tets.clone(),
        labels: None,
    };
    same_boundary(&part, &mesh).unwrap();
    // One cone tet less: a hole in the solid, new boundary triangles.
    mesh.tets.pop();
    assert!(same_boundary(&part, &mesh).is_err());
    // A boundary vertex moved by one ulp.
    let mut moved = TetMesh {
        positions: m.mesh_positions.clone(),
        tets: m.tets.clone(),
        labels: None,
    };
    moved.positions[1][0] = f64::from_bits(moved.positions[1][0].to_bits() + 1);
    assert!(same_boundary(&part, &moved).is_err());
}

/// The whole pipeline on copies exact in binary (the issue-24 ellipsoid surface on a 2⁻²⁰
/// grid, translated by 1e3 and 1e6, scaled by 2^∓10): every copy gives TetGen the same
/// local-frame input, so the tet meshes have the same size, the parts are the same, and the
/// repaired ball-map tets agree within 10 %; every map is bijective (re-verified).
#[test]
fn pipeline_copies_exact_in_binary_repair_the_same_tets() {
    use stardec::io::Input;
    use stardec::pipeline::{self, RunOptions};
    use stardec::tetrahedralize::{MaxVolume, Options as TetOptions};
    let q = 2f64.powi(20);
    let run = |f: &dyn Fn(f64) -> f64| -> (usize, Vec<usize>, usize) {
        let mut s = stardec::shapes::ellipsoid(3, [1.0, 0.5, 0.3]);
        for p in &mut s.positions {
            *p = p.map(|x| f((x * q).round() / q));
        }
        let opts = RunOptions {
            tetrahedralize: TetOptions {
                max_volume: MaxVolume::FractionOfSolid(1.0 / 8_000.0),
                ..TetOptions::default()
            },
            ..RunOptions::default()
        };
        let r = pipeline::run(
            Input::Surface(s),
            &opts,
            &stardec::progress::Progress::hidden(),
        )
        .expect("pipeline");
        let maps = r.ball_maps.as_ref().expect("ball maps");
        for m in maps {
            assert!(m.map.success, "part {}: not bijective", m.part);
            assert!(verify(&m.mesh, &m.map).ok, "part {}: verify", m.part);
        }
        let mut parts: Vec<usize> = maps.iter().map(|m| m.mesh.tets.len()).collect();
        parts.sort_unstable();
        let repaired = maps
            .iter()
            .map(|m| m.map.initial_inverted + m.map.initial_flat)
            .sum();
        let tets = r
            .decomposition
            .as_ref()
            .expect("decomposition")
            .mesh
            .tets
            .len();
        (tets, parts, repaired)
    };
    let base = run(&|x| x);
    eprintln!("origin: {base:?}");
    let cases: [(&str, Frame); 4] = [
        ("+1e3", Box::new(|x| x + 1e3)),
        ("+1e6", Box::new(|x| x + 1e6)),
        ("*2^-10", Box::new(|x| x * 2f64.powi(-10))),
        ("*2^10", Box::new(|x| x * 2f64.powi(10))),
    ];
    for (name, f) in cases {
        let c = run(f.as_ref());
        eprintln!("{name}: {c:?}");
        assert_eq!(c.0, base.0, "{name}: tets");
        assert_eq!(c.1, base.1, "{name}: parts");
        let d = (c.2 as f64 - base.2 as f64).abs();
        assert!(
            d <= 0.1 * base.2 as f64,
            "{name}: {} repaired tets against {}",
            c.2,
            base.2
        );
    }
}
