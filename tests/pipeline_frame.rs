//! The whole pipeline computes in the solid's local frame: the issue-24 ellipsoid and its
//! copies translated by 1e3 and 1e6 and scaled by 1e-3 and 1e3 get the same number of guards
//! and parts, tet meshes of the same size within 3 % (TetGen's refinement still reacts to the
//! rounding of a moved copy's coordinates, so the meshes are not identical), the guard at the
//! same place (the deepest candidate, not the lowest id: `guard::central`), and so the same
//! number of repaired ball-map tets within 10 % (plus 10 tets of rounding), and every ball map
//! is bijective (re-verified). No timing here: the ratios are the param bench's.

use stardec::io::Input;
use stardec::param::verify;
use stardec::pipeline::{self, RunOptions};
use stardec::progress::Progress;
use stardec::shapes;
use stardec::tetrahedralize::{MaxVolume, Options as TetOptions};

/// What must agree between copies.
#[derive(Debug)]
struct Summary {
    tets: usize,
    guards: usize,
    part_tets: Vec<usize>,
    repaired: usize,
    /// Printed (through `Debug`), not compared: the guard's place relative to the bounding
    /// box (a fraction of its diagonal from its centre).
    #[allow(dead_code)]
    guard_offset: f64,
}

fn run(f: &dyn Fn(f64) -> f64) -> Summary {
    let mut s = shapes::ellipsoid(3, [1.0, 0.5, 0.3]);
    for p in &mut s.positions {
        *p = [f(p[0]), f(p[1]), f(p[2])];
    }
    let opts = RunOptions {
        tetrahedralize: TetOptions {
            max_volume: MaxVolume::FractionOfSolid(1.0 / 8_000.0),
            ..TetOptions::default()
        },
        ..RunOptions::default()
    };
    let run = pipeline::run(Input::Surface(s), &opts, &Progress::hidden()).expect("pipeline");
    let d = run.decomposition.as_ref().expect("decomposition");
    let maps = run.ball_maps.as_ref().expect("ball maps");
    for m in maps {
        assert!(m.map.success, "part {}: not bijective", m.part);
        assert!(verify(&m.mesh, &m.map).ok, "part {}: verify", m.part);
    }
    let b = stardec::math::Aabb::of_points(&d.mesh.positions);
    let g = run.guard_points();
    let guard_offset = stardec::math::norm(&stardec::math::sub(&g[0], &b.center())) / b.diagonal();
    let mut part_tets: Vec<usize> = maps.iter().map(|m| m.mesh.tets.len()).collect();
    part_tets.sort_unstable();
    Summary {
        tets: d.mesh.tets.len(),
        guards: run.guards.as_ref().map_or(0, |g| g.guards.len()),
        part_tets,
        repaired: maps
            .iter()
            .map(|m| m.map.initial_inverted + m.map.initial_flat)
            .sum(),
        guard_offset,
    }
}

#[test]
fn translated_and_scaled_solids_give_the_same_parts() {
    let base = run(&|x| x);
    eprintln!("origin: {base:?}");
    type Frame = Box<dyn Fn(f64) -> f64>;
    let cases: [(&str, Frame); 4] = [
        ("+1e3", Box::new(|x| x + 1e3)),
        ("+1e6", Box::new(|x| x + 1e6)),
        ("*1e-3", Box::new(|x| x * 1e-3)),
        ("*1e3", Box::new(|x| x * 1e3)),
    ];
    for (name, f) in cases {
        let s = run(f.as_ref());
        eprintln!("{name}: {s:?}");
        let dt = (s.tets as f64 - base.tets as f64).abs();
        assert!(dt <= 0.03 * base.tets as f64, "{name}: {} tets", s.tets);
        assert_eq!(s.guards, base.guards, "{name}: guards");
        assert_eq!(s.part_tets.len(), base.part_tets.len(), "{name}: parts");
        let dr = (s.repaired as f64 - base.repaired as f64).abs();
        assert!(
            dr <= 0.1 * base.repaired as f64 + 10.0,
            "{name}: {} repaired tets against {}",
            s.repaired,
            base.repaired
        );
        for (a, b) in s.part_tets.iter().zip(&base.part_tets) {
            let d = (*a as f64 - *b as f64).abs();
            assert!(
                d <= 0.03 * *b as f64 + 5.0,
                "{name}: parts {:?}",
                s.part_tets
            );
        }
    }
}
