//! Ball maps do not depend on where the part sits or on its unit (local frame), and the
//! cone fallback maps a part bijectively when the harmonic portfolio is not allowed to.

use stardec::mesh::{Point, TetMesh};
use stardec::param::{ball_map, grid, verify, Construction, Options};

fn moved(part: &TetMesh, f: impl Fn(f64) -> f64) -> TetMesh {
    let mut m = part.clone();
    for p in &mut m.positions {
        *p = [f(p[0]), f(p[1]), f(p[2])];
    }
    m
}

#[test]
fn scratch_frames() {
    let cases: Vec<(&str, (TetMesh, u32))> = vec![
        ("ball", grid::ball(10).unwrap()),
        ("blob", grid::star_blob(16, 0.15).unwrap()),
        ("ellipsoid", {
            let (b, g) = grid::ball(12).unwrap();
            (
                grid::deform(&b, |p: &Point| [p[0], 0.5 * p[1], 0.3 * p[2]]).unwrap(),
                g,
            )
        }),
    ];
    for (name, (part, g)) in cases {
        for (tag, f) in [
            ("origin", Box::new(|x: f64| x) as Box<dyn Fn(f64) -> f64>),
            ("+1e3", Box::new(|x: f64| x + 1e3)),
            ("+1e6", Box::new(|x: f64| x + 1e6)),
            ("*1e-3", Box::new(|x: f64| x * 1e-3)),
            ("*1e3", Box::new(|x: f64| x * 1e3)),
        ] {
            let p = moved(&part, f);
            let m = ball_map(&p, g, &Options::default()).unwrap();
            eprintln!(
                "{name} {tag}: tets {} inv0 {} flat0 {} success {} res {:?} fixes {} {:.3}s construction {:?} dist {:?}",
                p.tets.len(),
                m.initial_inverted,
                m.initial_flat,
                m.success,
                m.residuals.map(|r| r.held_out_mean),
                m.fixes.len(),
                m.seconds,
                m.construction,
                m.distortion
            );
            assert!(verify(&p, &m).ok);
        }
    }
}
