//! Built-in shapes: closed, outward, manifold, and they tetrahedralize with the boundary kept.

use stardec::shapes;

fn canonical(t: [u32; 3]) -> [u32; 3] {
    let m = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
}

/// Every undirected edge in exactly two triangles, once in each direction.
fn assert_closed_oriented(name: &str, s: &stardec::Surface) {
    let mut directed: Vec<(u32, u32)> = s
        .triangles
        .iter()
        .flat_map(|t| (0..3).map(move |i| (t[i], t[(i + 1) % 3])))
        .collect();
    directed.sort_unstable();
    for w in directed.windows(2) {
        assert_ne!(w[0], w[1], "{name}: directed edge {:?} used twice", w[0]);
    }
    for &(a, b) in &directed {
        assert!(
            directed.binary_search(&(b, a)).is_ok(),
            "{name}: edge ({a}, {b}) has no opposite"
        );
    }
}

#[test]
fn shapes_are_closed_with_expected_genus_and_volume() {
    let cases = [
        ("cube", shapes::cube(3), 0, Some(1.0)),
        ("l-block", shapes::l_block(2), 0, Some(3.0)),
        ("square-frame", shapes::square_frame(2), 1, Some(8.0)),
        ("comb-4", shapes::comb(4, 2), 0, Some(7.0 + 16.0)),
        ("torus-cone", shapes::torus_cone(40), 1, None),
    ];
    for (name, s, genus, volume) in cases {
        assert_closed_oriented(name, &s);
        assert_eq!(s.euler_characteristic(), 2 - 2 * genus, "{name}: genus");
        let v = s.signed_volume();
        assert!(v > 0.0, "{name}: outward");
        if let Some(want) = volume {
            assert!(
                (v - want).abs() < 1e-12 * want,
                "{name}: volume {v} vs {want}"
            );
        }
    }
    // The torus-cone's volume approaches the analytic torus volume plus the cone's part
    // outside the tube as the grid refines; it is at least the torus volume minus a margin.
    let torus = 2.0 * std::f64::consts::PI.powi(2) * 1.0 * 0.35f64.powi(2);
    let v = shapes::torus_cone(80).signed_volume();
    assert!(v > 0.95 * torus && v < 1.2 * torus, "torus-cone volume {v}");
}

#[cfg(feature = "tetgen")]
#[test]
fn shapes_tetrahedralize_with_boundary_kept() {
    use stardec::tetrahedralize::{tetrahedralize, Options};
    let cases = [
        ("cube", shapes::cube(4)),
        ("l-block", shapes::l_block(4)),
        ("square-frame", shapes::square_frame(4)),
        ("comb-5", shapes::comb(5, 3)),
        ("torus-cone", shapes::torus_cone(24)),
    ];
    for (name, s) in cases {
        let m = tetrahedralize(&s, &Options::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (vs, vm) = (s.signed_volume(), m.volume());
        assert!(((vm - vs) / vs).abs() < 1e-9, "{name}: volume {vm} vs {vs}");
        let adj = m.adjacency().unwrap();
        let mut got: Vec<[u32; 3]> = adj
            .boundary_faces
            .iter()
            .map(|&(t, i)| canonical(m.face(t as usize, i as usize)))
            .collect();
        let mut want: Vec<[u32; 3]> = s.triangles.iter().map(|&t| canonical(t)).collect();
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want, "{name}: boundary kept");
        println!(
            "{name}: {} vertices, {} triangles -> {} tets",
            s.positions.len(),
            s.triangles.len(),
            m.tets.len()
        );
    }
}

/// The scale family reaches its target sizes (within a factor 0.7–1.4). Slow (≈1M tets):
/// run with `cargo test --release --test shapes -- --ignored`.
#[cfg(feature = "tetgen")]
#[test]
#[ignore]
fn scale_family_sizes() {
    for case in shapes::scale_family() {
        let m = stardec::tetrahedralize::tetrahedralize(&case.surface, &case.options)
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let ratio = m.tets.len() as f64 / case.target_tets as f64;
        println!(
            "{}: {} triangles -> {} tets (target {}, ratio {ratio:.2})",
            case.name,
            case.surface.triangles.len(),
            m.tets.len(),
            case.target_tets
        );
        assert!((0.7..=1.4).contains(&ratio), "{}: ratio {ratio}", case.name);
    }
}
