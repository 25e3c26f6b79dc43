//! Guarding built-in solids with known minimum guard counts (cube 1, L-block 1, square frame
//! 2, comb with k teeth exactly k — see `stardec::shapes`), on exact visibility from a grid of
//! interior candidates (every point of the ¼-grid strictly inside the solid; the grid holds
//! the optimal guards named in the shapes' proofs).

use stardec::geometry::locate::{Location, SolidLocator};
use stardec::guard::{self, GuardGeometry, HilpOptions, Method, Options, Status};
use stardec::mesh::{Csr, Point};
use stardec::progress::Progress;
use stardec::visibility::{self, VisibilityMatrix};
use stardec::{shapes, Surface};
use std::collections::HashMap;

/// Interior ¼-grid points and their 6-neighbour graph.
fn grid_candidates(surface: &Surface) -> (Vec<Point>, Csr) {
    let locator = SolidLocator::new(surface);
    let b = surface.bbox();
    let lo: Vec<i64> = (0..3).map(|k| (b.min[k] * 4.0).floor() as i64).collect();
    let hi: Vec<i64> = (0..3).map(|k| (b.max[k] * 4.0).ceil() as i64).collect();
    let mut points = Vec::new();
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    for i in lo[0]..=hi[0] {
        for j in lo[1]..=hi[1] {
            for k in lo[2]..=hi[2] {
                let p = [i as f64 / 4.0, j as f64 / 4.0, k as f64 / 4.0];
                if locator.locate(&p) == Location::Inside {
                    index.insert([i, j, k], points.len() as u32);
                    points.push(p);
                }
            }
        }
    }
    let mut rows = vec![Vec::new(); points.len()];
    for (key, &c) in &index {
        for d in 0..3 {
            for s in [-1, 1] {
                let mut n = *key;
                n[d] += s;
                if let Some(&o) = index.get(&n) {
                    rows[c as usize].push(o);
                }
            }
        }
    }
    for r in &mut rows {
        r.sort_unstable();
    }
    (points, Csr::from_rows(&rows))
}

struct Case {
    name: &'static str,
    surface: Surface,
    known: usize,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "cube",
            surface: shapes::cube(3),
            known: 1,
        },
        Case {
            name: "l-block",
            surface: shapes::l_block(2),
            known: 1,
        },
        Case {
            name: "square-frame",
            surface: shapes::square_frame(2),
            known: 2,
        },
        Case {
            name: "comb-3",
            surface: shapes::comb(3, 2),
            known: 3,
        },
        Case {
            name: "comb-5",
            surface: shapes::comb(5, 1),
            known: 5,
        },
    ]
}

fn matrix_of(surface: &Surface, candidates: &[Point]) -> VisibilityMatrix {
    visibility::compute(
        surface,
        candidates,
        &visibility::Options::default(),
        &Progress::hidden(),
    )
}

#[test]
fn ilp_finds_the_known_minimum_guard_count() {
    for case in cases() {
        let (cands, graph) = grid_candidates(&case.surface);
        let m = matrix_of(&case.surface, &cands);
        assert!(
            m.unseen_vertices().is_empty(),
            "{}: grid sees everything",
            case.name
        );
        let opts = Options {
            time_limit: None,
            ..Default::default()
        };
        let ilp = guard::guard(&m, &opts, &Progress::hidden()).unwrap();
        assert!(m.covers(&ilp.guards));
        assert_eq!(ilp.objective, case.known, "{}: ILP guard count", case.name);
        assert_eq!(ilp.status, Status::Optimal, "{}", case.name);

        let greedy = guard::guard(
            &m,
            &Options {
                method: Method::Greedy,
                ..opts.clone()
            },
            &Progress::hidden(),
        )
        .unwrap();
        assert!(greedy.objective >= case.known, "{}", case.name);
        assert!(greedy.lower_bound <= case.known, "{}", case.name);

        // HILP, with a hierarchy small enough to have several levels on these surfaces,
        // with the grid graph and with nearest candidates.
        let hilp_opts = Options {
            method: Method::Hilp,
            hilp: HilpOptions {
                coarsest: 40,
                step: 60,
                neighbours: 6,
            },
            ..opts.clone()
        };
        for graph in [Some(&graph), None] {
            let geometry = GuardGeometry {
                surface: &case.surface,
                candidates: &cands,
                candidate_graph: graph,
            };
            let h =
                guard::guard_with_geometry(&m, &geometry, &hilp_opts, &Progress::hidden()).unwrap();
            assert!(m.covers(&h.guards));
            assert!(
                h.objective >= case.known,
                "{}: HILP below optimum",
                case.name
            );
            assert!(h.lower_bound <= case.known, "{}", case.name);
            assert!(
                h.levels.len() >= 2,
                "{}: {} levels",
                case.name,
                h.levels.len()
            );
            assert_eq!(h.levels.last().unwrap().vertices, m.n_vertices);
            if case.name == "cube" {
                assert_eq!(h.objective, 1);
            }
        }
    }
}

#[test]
fn hilp_levels_are_nested_and_end_with_every_vertex() {
    let s = shapes::comb(4, 4);
    let n = s.positions.len();
    let o = HilpOptions {
        coarsest: 200,
        step: 300,
        neighbours: 8,
    };
    let levels = guard::hilp::levels(&s, n, &o).unwrap();
    assert!(
        levels.len() >= 3,
        "{} levels for {n} vertices",
        levels.len()
    );
    assert_eq!(levels.last().unwrap().len(), n);
    for w in levels.windows(2) {
        assert!(w[0].len() < w[1].len());
        assert!(w[0].iter().all(|v| w[1].binary_search(v).is_ok()), "nested");
    }
    // Coarsest level close to its target (meshopt may stop a little above it).
    assert!(
        levels[0].len() <= 2 * o.coarsest,
        "coarsest has {}",
        levels[0].len()
    );
    // Bad input is an error, not a panic.
    assert!(guard::hilp::levels(&s, n + 1, &o).is_err());
}

#[test]
fn hilp_input_mismatches_are_errors() {
    let s = shapes::cube(1);
    let n = s.positions.len();
    let all: Vec<u32> = (0..n as u32).collect();
    let m = VisibilityMatrix::from_candidate_rows(n, &[all.clone(), all]);
    let cands = [[0.5, 0.5, 0.5], [0.4, 0.5, 0.5]];
    let o = Options {
        method: Method::Hilp,
        ..Default::default()
    };
    let run = |surface: &Surface, candidates: &[Point], graph: Option<&Csr>| {
        let g = GuardGeometry {
            surface,
            candidates,
            candidate_graph: graph,
        };
        guard::guard_with_geometry(&m, &g, &o, &Progress::hidden())
    };
    let ok = run(&s, &cands, None).unwrap();
    assert_eq!(ok.objective, 1);
    let e = run(&s, &cands[..1], None).unwrap_err().to_string();
    assert!(e.contains("1 candidate positions for 2 candidates"), "{e}");
    let bad_rows = Csr::from_rows([vec![1u32]]);
    let e = run(&s, &cands, Some(&bad_rows)).unwrap_err().to_string();
    assert!(e.contains("graph has 1 rows"), "{e}");
    let bad_ids = Csr::from_rows([vec![1u32], vec![7]]);
    let e = run(&s, &cands, Some(&bad_ids)).unwrap_err().to_string();
    assert!(e.contains("neighbour 7"), "{e}");
    let mut small = s.clone();
    small.positions.pop();
    let e = run(&small, &cands, None).unwrap_err().to_string();
    assert!(e.contains("vertices but the visibility matrix has"), "{e}");
    assert!("HILP".parse::<Method>().unwrap() == Method::Hilp);
    assert!("simplex".parse::<Method>().is_err());
}
