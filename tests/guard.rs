//! Guarding on visibility matrices with known answers: brute-force optima, planted covers,
//! finite-geometry instances with known optima, reductions against no reductions, blocks,
//! time limits, infeasible input, determinism.

use stardec::guard::{self, reduce, Block, Method, Options, ReduceOptions, Rule, Status};
use stardec::progress::Progress;
use stardec::visibility::VisibilityMatrix;

/// SplitMix64: small, seedable, reproducible.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
}

/// Matrix from per-candidate vertex lists (sorted and deduplicated here).
fn matrix(n_vertices: usize, mut cols: Vec<Vec<u32>>) -> VisibilityMatrix {
    for c in &mut cols {
        c.sort_unstable();
        c.dedup();
    }
    VisibilityMatrix::from_candidate_rows(n_vertices, &cols)
}

/// Random instance: each pair visible with probability `p`; every vertex gets ≥ 1 seer.
fn random_instance(
    rng: &mut Rng,
    n_vertices: usize,
    n_candidates: usize,
    p: f64,
) -> VisibilityMatrix {
    let mut cols = vec![Vec::new(); n_candidates];
    for v in 0..n_vertices as u32 {
        let mut any = false;
        for c in cols.iter_mut() {
            if rng.chance(p) {
                c.push(v);
                any = true;
            }
        }
        if !any {
            cols[rng.below(n_candidates)].push(v);
        }
    }
    matrix(n_vertices, cols)
}

/// Visibility-like instance: vertices uniform on the unit sphere, candidates uniform in the
/// ball of radius 0.8; a candidate "sees" the vertices within `radius`. Local and nested like
/// real visibility, so the reductions have work to do.
fn geometric_instance(
    rng: &mut Rng,
    n_vertices: usize,
    n_candidates: usize,
    radius: f64,
) -> VisibilityMatrix {
    let mut unit = |r: f64| loop {
        let p = [0, 1, 2].map(|_| 2.0 * ((rng.next() >> 11) as f64 / (1u64 << 53) as f64) - 1.0);
        let n2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        if n2 > 1e-6 && n2 <= 1.0 {
            break if r > 0.0 {
                p.map(|x| x / n2.sqrt())
            } else {
                p.map(|x| x * 0.8)
            };
        }
    };
    let verts: Vec<[f64; 3]> = (0..n_vertices).map(|_| unit(1.0)).collect();
    let cands: Vec<[f64; 3]> = (0..n_candidates).map(|_| unit(0.0)).collect();
    let mut cols: Vec<Vec<u32>> = cands
        .iter()
        .map(|c| {
            (0..n_vertices as u32)
                .filter(|&v| {
                    let p = verts[v as usize];
                    (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)
                        < radius * radius
                })
                .collect()
        })
        .collect();
    // Vertices nobody sees get the nearest candidate.
    let mut seen = vec![false; n_vertices];
    for c in &cols {
        for &v in c {
            seen[v as usize] = true;
        }
    }
    for v in (0..n_vertices).filter(|&v| !seen[v]) {
        let p = verts[v];
        let d =
            |c: &[f64; 3]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
        let best = (0..n_candidates)
            .min_by(|&a, &b| d(&cands[a]).total_cmp(&d(&cands[b])))
            .unwrap();
        cols[best].push(v as u32);
    }
    matrix(n_vertices, cols)
}

/// Minimum cover size by exhaustive search over candidate subsets (≤ 20 candidates).
fn brute_force_optimum(m: &VisibilityMatrix) -> usize {
    assert!(m.n_candidates <= 20);
    let rows: Vec<u32> = (0..m.n_vertices)
        .map(|v| m.seers_of(v).iter().fold(0u32, |a, &c| a | (1 << c)))
        .collect();
    let mut best = usize::MAX;
    for mask in 0u32..(1 << m.n_candidates) {
        let k = mask.count_ones() as usize;
        if k < best && rows.iter().all(|&r| r & mask != 0) {
            best = k;
        }
    }
    best
}

fn opts(method: Method) -> Options {
    Options {
        method,
        time_limit: None,
        ..Default::default()
    }
}

fn run(m: &VisibilityMatrix, o: &Options) -> guard::GuardSet {
    let g = guard::guard(m, o, &Progress::hidden()).expect("guarding succeeds");
    assert!(m.covers(&g.guards), "returned cover misses a vertex");
    assert!(
        g.guards.windows(2).all(|w| w[0] < w[1]),
        "guards sorted and distinct"
    );
    assert_eq!(g.objective, g.guards.len());
    assert!(g.lower_bound <= g.objective);
    assert_eq!(g.status == Status::Optimal, g.lower_bound == g.objective);
    g
}

/// Lines of the affine space AG(d, 3) as a matrix: vertices = lines, candidates = points
/// (a point "sees" the lines through it). A cover is a set of points meeting every line, i.e.
/// the complement of a cap set; maximum caps are known (d=2: 4, d=3: 9, d=4: 20), so the
/// optimum is 3^d − cap.
fn affine_lines(d: u32) -> VisibilityMatrix {
    let n = 3usize.pow(d);
    let digits = |x: usize| -> Vec<usize> { (0..d).map(|i| (x / 3usize.pow(i)) % 3).collect() };
    let from = |v: &[usize]| -> usize { v.iter().rev().fold(0, |a, &x| a * 3 + x) };
    let mut lines = std::collections::BTreeSet::new();
    for a in 0..n {
        for b in a + 1..n {
            let (da, db) = (digits(a), digits(b));
            let c: Vec<usize> = (0..d as usize).map(|i| (6 - da[i] - db[i]) % 3).collect();
            let mut l = [a, b, from(&c)];
            l.sort_unstable();
            lines.insert(l);
        }
    }
    let mut cols = vec![Vec::new(); n];
    for (i, l) in lines.iter().enumerate() {
        for &p in l {
            cols[p].push(i as u32);
        }
    }
    matrix(lines.len(), cols)
}

#[test]
fn ilp_equals_brute_force_and_bounds_are_ordered_on_random_instances() {
    let mut rng = Rng(1);
    for trial in 0..80 {
        let nv = 4 + rng.below(40);
        let nc = 3 + rng.below(12);
        let p = [0.08, 0.15, 0.3, 0.5][trial % 4];
        let m = random_instance(&mut rng, nv, nc, p);
        let opt = brute_force_optimum(&m);
        let ilp = run(&m, &opts(Method::Ilp));
        assert_eq!(ilp.objective, opt, "trial {trial}");
        assert_eq!(ilp.status, Status::Optimal, "trial {trial}");
        assert_eq!(ilp.lower_bound, opt);
        let greedy = run(&m, &opts(Method::Greedy));
        assert!(greedy.objective >= opt, "trial {trial}");
        assert!(greedy.lower_bound <= opt, "trial {trial}");
        let lp = greedy.lp_bound.expect("LP bound computed");
        assert!(
            lp <= opt as f64 + 1e-6,
            "trial {trial}: LP {lp} > optimum {opt}"
        );
        assert!(ilp.greedy_objective.unwrap() >= opt);
        // Plain greedy on the unreduced matrix (the paper's greedy) is also a valid cover.
        let plain = run(
            &m,
            &Options {
                reduce: ReduceOptions::none(),
                ..opts(Method::Greedy)
            },
        );
        assert!(plain.objective >= opt);
    }
}

#[test]
fn reductions_preserve_the_optimum() {
    let mut rng = Rng(7);
    let singles = [
        ReduceOptions {
            dominated_candidates: false,
            dominated_vertices: false,
            blocks: false,
            ..Default::default()
        },
        ReduceOptions {
            forced: false,
            dominated_vertices: false,
            blocks: false,
            ..Default::default()
        },
        ReduceOptions {
            forced: false,
            dominated_candidates: false,
            blocks: false,
            ..Default::default()
        },
        ReduceOptions {
            forced: false,
            dominated_candidates: false,
            dominated_vertices: false,
            ..Default::default()
        },
    ];
    for trial in 0..60 {
        let nv = 10 + rng.below(80);
        let nc = 5 + rng.below(30);
        let p = [0.03, 0.06, 0.12, 0.25][trial % 4];
        let m = random_instance(&mut rng, nv, nc, p);
        let none = run(
            &m,
            &Options {
                reduce: ReduceOptions::none(),
                ..opts(Method::Ilp)
            },
        );
        assert_eq!(none.status, Status::Optimal);
        let all = run(&m, &opts(Method::Ilp));
        assert_eq!(all.objective, none.objective, "trial {trial}: all rules");
        assert_eq!(all.status, Status::Optimal);
        for (i, r) in singles.iter().enumerate() {
            let one = run(
                &m,
                &Options {
                    reduce: r.clone(),
                    ..opts(Method::Ilp)
                },
            );
            assert_eq!(one.objective, none.objective, "trial {trial}: rule set {i}");
        }
        // The reduced problem itself: forced + blocks solve to the same optimum, and the
        // statistics add up.
        let red = reduce::reduce(Block::from_matrix(&m, None), &ReduceOptions::default()).unwrap();
        let mut total = red.forced.len();
        for b in &red.blocks {
            assert!(b.first_empty_row().is_none());
            total += guard::ilp::solve_ilp(b, None, None).unwrap().chosen.len();
        }
        assert_eq!(total, none.objective, "trial {trial}: reduced blocks");
        let s = &red.stats;
        assert_eq!(s.forced, red.forced.len());
        assert_eq!(s.blocks, red.blocks.len());
        let removed: usize = [
            Rule::ForcedCandidate,
            Rule::DominatedCandidate,
            Rule::DominatedVertex,
        ]
        .iter()
        .map(|&r| s.removed_by(r).nnz)
        .sum();
        assert_eq!(
            s.initial.nnz - removed,
            s.after.nnz,
            "trial {trial}: nnz accounting"
        );
    }
}

#[test]
fn planted_cover_is_found_exactly() {
    // k witness vertices, no candidate sees two of them, so every cover has ≥ k guards; the
    // planted candidates partition the vertices, so k suffice.
    let mut rng = Rng(42);
    for &(k, nv, decoys) in &[(5usize, 200usize, 60usize), (12, 600, 200), (20, 1000, 300)] {
        let m = planted_instance(&mut rng, k, nv, decoys);
        let ilp = run(&m, &opts(Method::Ilp));
        assert_eq!(ilp.objective, k, "k = {k}");
        assert_eq!(ilp.status, Status::Optimal);
        let greedy = run(&m, &opts(Method::Greedy));
        assert!(greedy.objective >= k);
        assert!(greedy.lower_bound <= k);
    }
}

#[test]
fn affine_geometry_caps_give_known_optima() {
    for (d, opt) in [(2u32, 5usize), (3, 18)] {
        let m = affine_lines(d);
        assert_eq!(m.n_vertices, [0, 0, 12, 117][d as usize]);
        let ilp = run(&m, &opts(Method::Ilp));
        assert_eq!(ilp.objective, opt, "AG({d},3)");
        assert_eq!(ilp.status, Status::Optimal);
        if d == 2 {
            assert_eq!(brute_force_optimum(&m), opt);
        }
        // No reduction applies: three seers per vertex, all candidates alike.
        let r = ilp.reduction.as_ref().unwrap();
        assert_eq!(r.after, r.initial);
        assert_eq!(r.blocks, 1);
        let lp = run(&m, &opts(Method::Greedy)).lp_bound.unwrap();
        assert!(
            (lp - 3f64.powi(d as i32) / 3.0).abs() < 1e-6,
            "LP of AG({d},3) = {lp}"
        );
    }
}

#[test]
fn time_limit_returns_verified_unproven_cover() {
    // AG(4,3): 81 points, 1080 lines, optimum 61, LP bound 27 — far beyond 0.2 s.
    let m = affine_lines(4);
    let o = Options {
        time_limit: Some(0.2),
        ..opts(Method::Ilp)
    };
    let t = std::time::Instant::now();
    let g = run(&m, &o);
    let elapsed = t.elapsed().as_secs_f64();
    assert_eq!(g.status, Status::TimeLimit);
    assert!(g.time_limit_reached);
    assert!(
        g.objective >= 61,
        "below the known optimum: {}",
        g.objective
    );
    assert!(
        g.lower_bound <= 61 && g.lower_bound >= 27,
        "bound {}",
        g.lower_bound
    );
    assert!(g.gap > 0.0);
    assert!(elapsed < 5.0, "time limit not honoured: {elapsed} s");
    assert!(g.warm_started);
    assert!(g.objective <= g.greedy_objective.unwrap());
}

#[test]
fn forced_and_dominated_candidates() {
    // Vertex 0 is seen only by candidate 3 (forced); candidate 1 ⊂ candidate 2 (dominated);
    // vertices 4..8 need one of candidates 2 or 4.
    let m = matrix(
        9,
        vec![
            vec![5, 6],
            vec![4, 5],
            vec![4, 5, 6, 7],
            vec![0, 1, 2, 3],
            vec![6, 7, 8],
            vec![1, 8],
        ],
    );
    let g = run(&m, &opts(Method::Ilp));
    assert!(g.guards.contains(&3), "forced candidate chosen");
    assert!(!g.guards.contains(&1), "dominated candidate not chosen");
    assert_eq!(g.objective, brute_force_optimum(&m));
    let r = g.reduction.unwrap();
    assert!(r.forced >= 1);
    assert!(r.removed_by(Rule::DominatedCandidate).cols >= 1);
    assert!(r.removed_by(Rule::ForcedCandidate).rows >= 4);
}

#[test]
fn disconnected_blocks_are_solved_separately_and_summed() {
    // Three copies of AG(2,3) (optimum 5 each) side by side, plus a 5-cycle (optimum 3).
    let ag = affine_lines(2);
    let mut cols: Vec<Vec<u32>> = Vec::new();
    let mut nv = 0u32;
    for _ in 0..3 {
        for c in 0..ag.n_candidates {
            cols.push(ag.seen_by(c).iter().map(|&v| v + nv).collect());
        }
        nv += ag.n_vertices as u32;
    }
    for c in 0..5u32 {
        cols.push(vec![nv + (c + 4) % 5, nv + c]);
    }
    nv += 5;
    let m = matrix(nv as usize, cols);
    let g = run(&m, &opts(Method::Ilp));
    assert_eq!(g.objective, 3 * 5 + 3);
    assert_eq!(g.lower_bound, 18);
    assert_eq!(g.blocks.len(), 4);
    assert_eq!(g.reduction.as_ref().unwrap().blocks, 4);
    let sizes: Vec<usize> = g.blocks.iter().map(|b| b.objective).collect();
    assert_eq!(sizes, vec![5, 5, 5, 3]);
    // Without the block rule: one block, same optimum.
    let one = run(
        &m,
        &Options {
            reduce: ReduceOptions {
                blocks: false,
                ..Default::default()
            },
            ..opts(Method::Ilp)
        },
    );
    assert_eq!(one.blocks.len(), 1);
    assert_eq!(one.objective, 18);
}

#[test]
fn unseen_vertex_is_a_clear_error() {
    let m = matrix(5, vec![vec![0, 1], vec![2, 4]]);
    for method in [Method::Greedy, Method::Ilp] {
        let e = guard::guard(&m, &opts(method), &Progress::hidden())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("boundary vertex 3 is seen by no candidate"),
            "{e}"
        );
    }
    let m = matrix(6, vec![vec![0], vec![2]]);
    let e = guard::guard(&m, &opts(Method::Ilp), &Progress::hidden())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("boundary vertex 1") && e.contains("3 more"),
        "{e}"
    );
}

#[test]
fn malformed_matrix_is_rejected() {
    let mut m = matrix(3, vec![vec![0, 1, 2]]);
    m.n_vertices = 2;
    let e = guard::guard(&m, &opts(Method::Ilp), &Progress::hidden())
        .unwrap_err()
        .to_string();
    assert!(e.contains("visibility matrix"), "{e}");
    let o = Options {
        time_limit: Some(-1.0),
        ..opts(Method::Ilp)
    };
    let ok = matrix(3, vec![vec![0, 1, 2]]);
    assert!(guard::guard(&ok, &o, &Progress::hidden()).is_err());
    let e = guard::guard(&ok, &opts(Method::Hilp), &Progress::hidden())
        .unwrap_err()
        .to_string();
    assert!(e.contains("guard_with_geometry"), "{e}");
}

#[test]
fn empty_problem_needs_no_guards() {
    let m = matrix(0, vec![vec![], vec![]]);
    let g = run(&m, &opts(Method::Ilp));
    assert_eq!(g.objective, 0);
    assert_eq!(g.status, Status::Optimal);
}

/// Planted instance (see `planted_cover_is_found_exactly`): optimum exactly `k`.
fn planted_instance(rng: &mut Rng, k: usize, nv: usize, decoys: usize) -> VisibilityMatrix {
    let group: Vec<usize> = (0..nv)
        .map(|v| if v < k { v } else { rng.below(k) })
        .collect();
    let mut cols: Vec<Vec<u32>> = (0..k)
        .map(|g| (0..nv as u32).filter(|&v| group[v as usize] == g).collect())
        .collect();
    for _ in 0..decoys {
        let witness = rng.below(k);
        let mut c = vec![witness as u32];
        for v in k..nv {
            if rng.chance(0.08) {
                c.push(v as u32);
            }
        }
        cols.push(c);
    }
    // Shuffle candidate ids so the planted ones are not simply the lowest.
    let mut perm: Vec<usize> = (0..cols.len()).collect();
    for i in (1..perm.len()).rev() {
        perm.swap(i, rng.below(i + 1));
    }
    matrix(nv, perm.iter().map(|&i| cols[i].clone()).collect())
}

#[test]
fn result_is_independent_of_thread_count_and_serializes() {
    let mut rng = Rng(99);
    let geometric = geometric_instance(&mut rng, 4000, 400, 0.6);
    let planted = planted_instance(&mut rng, 12, 600, 200);
    for (m, method) in [(&geometric, Method::Greedy), (&planted, Method::Ilp)] {
        let solve = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(m, &opts(method)))
        };
        let a = solve(1);
        let b = solve(2);
        assert_eq!(a.guards, b.guards);
        assert_eq!(a.lower_bound, b.lower_bound);
        let (ra, rb) = (a.reduction.clone().unwrap(), b.reduction.clone().unwrap());
        assert_eq!(ra.after, rb.after);
        if method == Method::Greedy {
            assert!(
                ra.after.nnz < ra.initial.nnz,
                "reductions do something here"
            );
        }
        assert_eq!(ra.steps.len(), rb.steps.len());
        for (x, y) in ra.steps.iter().zip(&rb.steps) {
            assert_eq!((x.rule, x.after, x.forced), (y.rule, y.after, y.forced));
        }
        let json = serde_json::to_string(&a).unwrap();
        let back: guard::GuardSet = serde_json::from_str(&json).unwrap();
        assert_eq!(
            (
                &back.guards,
                back.status,
                back.lower_bound,
                back.method,
                &back.blocks.len()
            ),
            (
                &a.guards,
                a.status,
                a.lower_bound,
                a.method,
                &a.blocks.len()
            )
        );
    }
}

#[test]
fn greedy_ilp_and_bounds_are_consistent_on_larger_instances() {
    let mut rng = Rng(5);
    for trial in 0..4 {
        let m = if trial % 2 == 0 {
            planted_instance(&mut rng, 8 + 4 * trial, 400 + 200 * trial, 100 + 50 * trial)
        } else {
            geometric_instance(&mut rng, 2000 + 500 * trial, 150 + 30 * trial, 0.7)
        };
        let ilp = run(
            &m,
            &Options {
                time_limit: Some(3.0),
                ..opts(Method::Ilp)
            },
        );
        let greedy = run(&m, &opts(Method::Greedy));
        assert!(greedy.objective >= ilp.lower_bound, "trial {trial}");
        assert!(ilp.objective >= greedy.lower_bound, "trial {trial}");
        assert!(greedy.lp_bound.unwrap() <= ilp.objective as f64 + 1e-6);
        assert!(ilp.objective <= ilp.greedy_objective.unwrap());
        if ilp.status == Status::Optimal {
            assert!(greedy.objective >= ilp.objective);
        } else {
            assert_eq!(ilp.status, Status::TimeLimit);
        }
    }
}
