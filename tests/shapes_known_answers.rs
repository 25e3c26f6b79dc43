//! Known guard answers of the built-in shapes, checked with the exact visibility engine:
//! the documented guards see every boundary vertex, and sampled interior points never beat
//! the documented lower bounds (no point sees the tips of two comb teeth, no point sees all
//! of the square frame).

use stardec::mesh::Point;
use stardec::shapes;
use stardec::visibility::Scene;

fn all_seen(scene: &Scene, guards: &[Point]) -> bool {
    let n = scene.n_vertices() as u32;
    let ids: Vec<u32> = (0..n).collect();
    let mut seen = vec![false; n as usize];
    for g in guards {
        for (v, s) in scene.visible_vertices(g, &ids).into_iter().enumerate() {
            seen[v] |= s;
        }
    }
    seen.iter().all(|&s| s)
}

/// Grid points strictly inside the union of boxes (never on a box face).
fn interior_samples(boxes: &[[[f64; 3]; 2]], per_unit: usize) -> Vec<Point> {
    let mut out = Vec::new();
    for b in boxes {
        let n: Vec<usize> = (0..3)
            .map(|k| ((b[1][k] - b[0][k]) * per_unit as f64) as usize)
            .collect();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for l in 0..n[2] {
                    let c = [i, j, l];
                    out.push(std::array::from_fn(|k| {
                        b[0][k] + (c[k] as f64 + 0.37) / per_unit as f64
                    }));
                }
            }
        }
    }
    out
}

#[test]
fn one_guard_shapes() {
    for (name, s) in [("cube", shapes::cube(3)), ("l-block", shapes::l_block(3))] {
        let scene = Scene::new(&s);
        assert!(all_seen(&scene, &[[0.5, 0.5, 0.5]]), "{name}");
    }
    // A point of the L-block outside its kernel does not see everything.
    let scene = Scene::new(&shapes::l_block(3));
    assert!(!all_seen(&scene, &[[1.5, 0.5, 0.5]]));
}

#[test]
fn square_frame_needs_two() {
    let s = shapes::square_frame(2);
    let scene = Scene::new(&s);
    assert!(all_seen(&scene, &[[0.5, 0.5, 0.5], [2.5, 2.5, 0.5]]));
    let boxes = [
        [[0.0, 0.0, 0.0], [3.0, 1.0, 1.0]],
        [[0.0, 2.0, 0.0], [3.0, 3.0, 1.0]],
        [[0.0, 1.0, 0.0], [1.0, 2.0, 1.0]],
        [[2.0, 1.0, 0.0], [3.0, 2.0, 1.0]],
    ];
    for p in interior_samples(&boxes, 3) {
        assert!(!all_seen(&scene, &[p]), "{p:?} sees the whole frame");
    }
}

#[test]
fn comb_needs_one_guard_per_tooth() {
    let k = 4u32;
    let s = shapes::comb(k, 2);
    let scene = Scene::new(&s);
    let guards: Vec<Point> = (0..k).map(|i| [2.0 * i as f64 + 0.5, 0.5, 0.5]).collect();
    assert!(all_seen(&scene, &guards));
    assert!(!all_seen(&scene, &guards[1..]));
    // Tip vertices (y = 5), grouped by tooth.
    let tips: Vec<(u32, u32)> = s
        .positions
        .iter()
        .enumerate()
        .filter(|(_, p)| p[1] == 5.0)
        .map(|(v, p)| (v as u32, (p[0] / 2.0).floor().min(k as f64 - 1.0) as u32))
        .collect();
    assert!(tips.len() >= 4 * k as usize);
    let mut boxes = vec![[[0.0, 0.0, 0.0], [2.0 * k as f64 - 1.0, 1.0, 1.0]]];
    for i in 0..k {
        boxes.push([[2.0 * i as f64, 1.0, 0.0], [2.0 * i as f64 + 1.0, 5.0, 1.0]]);
    }
    let ids: Vec<u32> = tips.iter().map(|t| t.0).collect();
    let samples = interior_samples(&boxes, 4);
    assert!(samples.len() > 500);
    let mut seeing_a_tip = 0;
    for p in samples {
        let seen = scene.visible_vertices(&p, &ids);
        let mut teeth: Vec<u32> = tips
            .iter()
            .zip(&seen)
            .filter(|(_, &s)| s)
            .map(|(t, _)| t.1)
            .collect();
        teeth.dedup();
        teeth.sort_unstable();
        teeth.dedup();
        assert!(teeth.len() <= 1, "{p:?} sees tips of teeth {teeth:?}");
        seeing_a_tip += teeth.len();
    }
    assert!(seeing_a_tip > 100, "only {seeing_a_tip} samples see a tip");
}
