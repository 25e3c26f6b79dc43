//! Mean-curvature-flow contraction (Tagliasacchi, Alhashim, Olson, Zhang: "Mean Curvature
//! Skeletons", SGP 2012): each iteration moves the free vertices to the least-squares
//! solution of
//!
//! ```text
//!   [ ω_L L ]       [ 0        ]
//!   [ ω_H I ]  x =  [ ω_H x_t  ]      (L: cotangent Laplacian of the current mesh)
//!   [ ω_P I ]       [ ω_P pole ]      (rows only for vertices with an inner pole)
//! ```
//!
//! (ω_L = 1), then remeshes locally (see [`super::remesh`]) and fixes vertices whose
//! neighbourhood has degenerated (the Euler characteristic of the geodesic disk of radius
//! `min_edge_length` around them is not 1). Fixed vertices no longer move: they are
//! eliminated from the unknowns (the limit of CGAL's `1/zero_TH` weight), so late
//! iterations solve small systems. Iteration stops when the area changes by less than
//! `area_variation_factor` × the original area in one iteration, when every vertex is
//! fixed, or at `max_iterations`.
//!
//! Linear algebra: the normal equations `(L_FFᵀ L_FF + diag(ω_H² + ω_P,i²)) x = rhs` (L_FF:
//! Laplacian restricted to free vertices, symmetric) are assembled with `faer`'s sparse
//! product and solved by `faer`'s sparse Cholesky (AMD ordering); the symbolic product and
//! the symbolic factorization are reused while the connectivity and the fixed set do not
//! change. Everything runs sequentially (`Par::Seq`) so results do not depend on the
//! thread count.
//!
//! Cost per iteration: O(n) assembly plus one sparse Cholesky of an n_free × n_free matrix
//! with the 2-ring pattern (O(n^1.5) flops for surface meshes with nested-dissection-like
//! orderings; AMD in practice).

use super::remesh::MesoMesh;
use crate::error::{Error, Result};
use crate::math::{cross, dot, sub, Point};
use crate::mesh::NONE;
use crate::progress::Bar;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::matmul::{
    sparse_sparse_matmul_numeric, sparse_sparse_matmul_numeric_scratch,
    sparse_sparse_matmul_symbolic, SparseMatMulInfo,
};
use faer::sparse::{SparseColMatMut, SparseColMatRef, SymbolicSparseColMat};
use faer::{Accum, Conj, Mat, Par, Side};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Parameters of the contraction (see [`super::Options`] for the user-facing defaults).
#[derive(Clone, Debug)]
pub struct McfParams {
    /// Split threshold for triangle angles, radians.
    pub max_angle: f64,
    pub omega_h: f64,
    pub omega_p: f64,
    pub medially_centered: bool,
    pub area_variation_factor: f64,
    pub max_iterations: usize,
    /// Absolute minimum edge length.
    pub min_edge_length: f64,
    /// Lengths below this are "zero" for angle computations (absolute).
    pub zero: f64,
}

/// What one contraction did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContractionStats {
    pub iterations: usize,
    pub original_area: f64,
    pub final_area: f64,
    pub initial_vertices: usize,
    pub final_vertices: usize,
    pub fixed_vertices: usize,
    pub collapses: usize,
    pub splits: usize,
    /// Linear solves whose symbolic analysis was reused from the previous iteration.
    pub symbolic_reuses: usize,
    /// Why the loop ended: "area", "all fixed", "iterations" or "empty".
    pub stop: String,
    /// State after each iteration.
    pub history: Vec<IterationRecord>,
}

/// The meso-skeleton after one iteration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Unknowns of the linear solve of this iteration.
    pub free: usize,
    pub vertices: usize,
    pub collapses: usize,
    pub splits: usize,
    pub newly_fixed: usize,
    pub area: f64,
}

/// Cotangent clamped to `[0, COT_MAX]` (negative weights of obtuse angles dropped, CGAL's
/// "minimum zero" rule; a tiny-sine floor as in Meyer's secure cotangent).
const COT_MAX: f64 = 1e5;

#[inline]
fn cot(u: &Point, v: &Point) -> f64 {
    let c = dot(u, v);
    let s = {
        let x = cross(u, v);
        dot(&x, &x).sqrt()
    };
    if s <= 0.0 {
        return if c > 0.0 { COT_MAX } else { 0.0 };
    }
    (c / s).clamp(0.0, COT_MAX)
}

/// Symbolic data valid while the mesh's `version` does not change.
struct Pattern {
    version: u64,
    n: usize,
    /// Free index of each vertex, or NONE.
    free: Vec<u32>,
    /// Adjacency CSR over all vertices (sorted neighbours).
    adj_off: Vec<usize>,
    adj: Vec<u32>,
    /// For each adjacency entry (i, j) with i free: slot of L[j, i] in column i, or NONE
    /// when j is fixed.
    lap_slot: Vec<u32>,
    /// Slot of L[i, i] in column i.
    lap_diag: Vec<u32>,
    lap: SymbolicSparseColMat<usize>,
    prod: SymbolicSparseColMat<usize>,
    info: SparseMatMulInfo,
    prod_diag: Vec<usize>,
    chol: SymbolicCholesky<usize>,
}

fn build_pattern(mesh: &MesoMesh) -> Result<Pattern> {
    let nv = mesh.pos.len();
    let mut free = vec![NONE; nv];
    let mut n = 0u32;
    for v in 0..nv {
        if mesh.v_alive[v] && !mesh.fixed[v] {
            free[v] = n;
            n += 1;
        }
    }
    let n = n as usize;
    let (adj_off, adj) = mesh.adjacency();
    let mut col_ptr = vec![0usize; n + 1];
    let mut row_idx = Vec::new();
    let mut lap_slot = vec![NONE; adj.len()];
    let mut lap_diag = vec![0u32; n];
    for v in 0..nv {
        let i = free[v];
        if i == NONE {
            continue;
        }
        let start = row_idx.len();
        // Rows in increasing free index = increasing vertex id (free ids are monotone).
        let mut diag_done = false;
        for e in adj_off[v]..adj_off[v + 1] {
            let w = adj[e] as usize;
            if !diag_done && w > v {
                lap_diag[i as usize] = (row_idx.len() - start) as u32;
                row_idx.push(i as usize);
                diag_done = true;
            }
            if free[w] != NONE {
                lap_slot[e] = (row_idx.len() - start) as u32;
                row_idx.push(free[w] as usize);
            }
        }
        if !diag_done {
            lap_diag[i as usize] = (row_idx.len() - start) as u32;
            row_idx.push(i as usize);
        }
        col_ptr[i as usize + 1] = row_idx.len();
    }
    let lap = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    let oom =
        |e: faer::sparse::FaerError| Error::stage("skeleton", format!("sparse algebra: {e:?}"));
    let (prod, info) = sparse_sparse_matmul_symbolic(lap.as_ref(), lap.as_ref()).map_err(oom)?;
    let mut prod_diag = vec![0usize; n];
    for (j, d) in prod_diag.iter_mut().enumerate() {
        let rows = prod.row_idx_of_col_raw(j);
        let k = rows
            .binary_search(&j)
            .map_err(|_| Error::stage("skeleton", "normal matrix lacks a diagonal entry"))?;
        *d = prod.col_ptr()[j] + k;
    }
    let chol = factorize_symbolic_cholesky(
        prod.as_ref(),
        Side::Lower,
        SymmetricOrdering::Amd,
        Default::default(),
    )
    .map_err(oom)?;
    Ok(Pattern {
        version: mesh.version,
        n,
        free,
        adj_off,
        adj,
        lap_slot,
        lap_diag,
        lap,
        prod,
        info,
        prod_diag,
        chol,
    })
}

/// Reusable solver state across iterations.
#[derive(Default)]
pub struct Solver {
    pattern: Option<Pattern>,
    pub reuses: usize,
}

impl Solver {
    /// One implicit contraction step: moves every free vertex of `mesh`.
    pub fn step(&mut self, mesh: &mut MesoMesh, p: &McfParams) -> Result<()> {
        let reuse = matches!(&self.pattern, Some(pt) if pt.version == mesh.version);
        if reuse {
            self.reuses += 1;
        } else {
            self.pattern = None;
            self.pattern = Some(build_pattern(mesh)?);
        }
        let pt = self
            .pattern
            .as_ref()
            .ok_or_else(|| Error::stage("skeleton", "no pattern"))?;
        let n = pt.n;
        if n == 0 {
            return Ok(());
        }
        let nv = mesh.pos.len();
        // Edge weights w_ij = cot α + cot β per adjacency entry.
        let mut w = vec![0.0f64; pt.adj.len()];
        let slot = |a: u32, b: u32| -> Option<usize> {
            let (s, e) = (pt.adj_off[a as usize], pt.adj_off[a as usize + 1]);
            pt.adj[s..e].binary_search(&b).ok().map(|k| s + k)
        };
        for (f, t) in mesh.tris.iter().enumerate() {
            if !mesh.tri_alive[f] {
                continue;
            }
            for k in 0..3 {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let pc = &mesh.pos[c as usize];
                let ct = cot(
                    &sub(&mesh.pos[a as usize], pc),
                    &sub(&mesh.pos[b as usize], pc),
                );
                if let Some(s) = slot(a, b) {
                    w[s] += ct;
                }
                if let Some(s) = slot(b, a) {
                    w[s] += ct;
                }
            }
        }
        // L_FF values and the fixed-neighbour constants c_i = Σ_{j fixed} w_ij x_j.
        let mut lap_val = vec![0.0f64; pt.lap.row_idx().len()];
        let mut cfix = vec![[0.0f64; 3]; n];
        for v in 0..nv {
            let i = pt.free[v];
            if i == NONE {
                continue;
            }
            let base = pt.lap.col_ptr()[i as usize];
            let mut diag = 0.0;
            for e in pt.adj_off[v]..pt.adj_off[v + 1] {
                let wij = w[e];
                diag -= wij;
                if pt.lap_slot[e] != NONE {
                    lap_val[base + pt.lap_slot[e] as usize] = wij;
                } else {
                    let x = &mesh.pos[pt.adj[e] as usize];
                    for k in 0..3 {
                        cfix[i as usize][k] += wij * x[k];
                    }
                }
            }
            lap_val[base + pt.lap_diag[i as usize] as usize] = diag;
        }
        let lap = SparseColMatRef::new(pt.lap.as_ref(), &lap_val);
        let mut prod_val = vec![0.0f64; pt.prod.row_idx().len()];
        {
            let mut buf = MemBuffer::new(sparse_sparse_matmul_numeric_scratch::<usize, f64>(
                pt.prod.as_ref(),
                Par::Seq,
            ));
            let dst = SparseColMatMut::new(pt.prod.as_ref(), &mut prod_val);
            sparse_sparse_matmul_numeric(
                dst,
                Accum::Replace,
                lap,
                lap,
                1.0,
                &pt.info,
                Par::Seq,
                MemStack::new(&mut buf),
            );
        }
        // Diagonal terms and right-hand side.
        let oh2 = p.omega_h * p.omega_h;
        let op2 = p.omega_p * p.omega_p;
        let mut rhs = Mat::<f64>::zeros(n, 3);
        // -L c (L symmetric: (L c)_i = Σ_r L[r, i] c_r over column i).
        for i in 0..n {
            let rows = pt.lap.row_idx_of_col_raw(i);
            let vals = &lap_val[pt.lap.col_ptr()[i]..pt.lap.col_ptr()[i + 1]];
            for (&r, &val) in rows.iter().zip(vals) {
                for k in 0..3 {
                    rhs[(i, k)] -= val * cfix[r][k];
                }
            }
        }
        for v in 0..nv {
            let i = pt.free[v];
            if i == NONE {
                continue;
            }
            let i = i as usize;
            let x = mesh.pos[v];
            let mut d = oh2;
            for k in 0..3 {
                rhs[(i, k)] += oh2 * x[k];
            }
            if p.medially_centered {
                if let Some(pole) = mesh.pole[v] {
                    d += op2;
                    for k in 0..3 {
                        rhs[(i, k)] += op2 * pole[k];
                    }
                }
            }
            prod_val[pt.prod_diag[i]] += d;
        }
        let a = SparseColMatRef::new(pt.prod.as_ref(), &prod_val);
        let mut l_val = vec![0.0f64; pt.chol.len_val()];
        let mut buf = MemBuffer::new(
            pt.chol
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                .or(pt.chol.solve_in_place_scratch::<f64>(3, Par::Seq)),
        );
        let llt = pt
            .chol
            .factorize_numeric_llt(
                &mut l_val,
                a,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .map_err(|e| {
                Error::stage(
                    "skeleton",
                    format!("contraction system not positive definite ({e:?})"),
                )
            })?;
        llt.solve_in_place_with_conj(Conj::No, rhs.as_mut(), Par::Seq, MemStack::new(&mut buf));
        for v in 0..nv {
            let i = pt.free[v];
            if i == NONE {
                continue;
            }
            let x = [
                rhs[(i as usize, 0)],
                rhs[(i as usize, 1)],
                rhs[(i as usize, 2)],
            ];
            if !x.iter().all(|c| c.is_finite()) {
                return Err(Error::stage(
                    "skeleton",
                    format!("contraction produced a non-finite position for vertex {v}"),
                ));
            }
            mesh.pos[v] = x;
        }
        Ok(())
    }
}

/// Fix every free vertex whose geodesic disk of radius `radius` is not a topological disk
/// (Euler characteristic ≠ 1). Returns the number of newly fixed vertices.
pub fn detect_degeneracies(mesh: &mut MesoMesh, radius: f64) -> usize {
    let r2 = radius * radius;
    let nv = mesh.pos.len();
    let m = &*mesh;
    let (off, adj) = m.adjacency();
    let newly: Vec<u32> = (0..nv as u32)
        .into_par_iter()
        .filter(|&v| {
            m.v_alive[v as usize] && !m.fixed[v as usize] && is_degenerate(m, &off, &adj, v, r2)
        })
        .collect();
    for &v in &newly {
        mesh.fixed[v as usize] = true;
    }
    if !newly.is_empty() {
        mesh.version += 1;
    }
    newly.len()
}

fn is_degenerate(m: &MesoMesh, off: &[usize], adj: &[u32], root: u32, r2: f64) -> bool {
    let pr = m.pos[root as usize];
    let nb = |v: u32| &adj[off[v as usize]..off[v as usize + 1]];
    let close = |w: u32| {
        let d = sub(&m.pos[w as usize], &pr);
        dot(&d, &d) < r2
    };
    // Usual case: no neighbour within the radius, the disk is the vertex alone (χ = 1).
    if !nb(root).iter().any(|&w| close(w)) {
        return false;
    }
    let mut disk = vec![root];
    let mut head = 0;
    while head < disk.len() {
        let v = disk[head];
        head += 1;
        for &w in nb(v) {
            if !disk.contains(&w) && close(w) {
                disk.push(w);
            }
        }
        if disk.len() > 256 {
            // A disk this large cannot be tiny-edged everywhere; judge on what we have.
            break;
        }
    }
    disk.sort_unstable();
    let inside = |x: u32| disk.binary_search(&x).is_ok();
    let mut e = 0usize;
    let mut f = 0usize;
    for &u in &disk {
        e += nb(u).iter().filter(|&&w| w > u && inside(w)).count();
        for &fi in &m.vf[u as usize] {
            let t = m.tris[fi as usize];
            if t.iter().all(|&x| inside(x)) && t.iter().min() == Some(&u) {
                f += 1;
            }
        }
    }
    disk.len() as i64 - e as i64 + f as i64 != 1
}

/// Contract `mesh` until convergence (see the module doc).
pub fn contract(mesh: &mut MesoMesh, p: &McfParams, bar: &Bar) -> Result<ContractionStats> {
    let mut st = ContractionStats {
        original_area: mesh.area(),
        initial_vertices: mesh.live_vertices(),
        ..Default::default()
    };
    let mut solver = Solver::default();
    let mut last_area = 0.0;
    st.stop = "iterations".into();
    if st.original_area <= 0.0 || mesh.live_triangles() == 0 {
        st.stop = "empty".into();
    }
    while st.stop != "empty" && st.iterations < p.max_iterations {
        if mesh.fixed.iter().zip(&mesh.v_alive).all(|(&f, &a)| f || !a) {
            st.stop = "all fixed".into();
            break;
        }
        let free = mesh
            .fixed
            .iter()
            .zip(&mesh.v_alive)
            .filter(|(&f, &a)| a && !f)
            .count();
        solver.step(mesh, p)?;
        let collapses = mesh.collapse_short_edges(p.min_edge_length);
        let splits = mesh.split_faces(p.max_angle, p.zero, 16);
        st.collapses += collapses;
        st.splits += splits;
        mesh.compact();
        let newly_fixed = detect_degeneracies(mesh, p.min_edge_length);
        st.iterations += 1;
        bar.inc(1);
        let area = mesh.area();
        st.history.push(IterationRecord {
            free,
            vertices: mesh.pos.len(),
            collapses,
            splits,
            newly_fixed,
            area,
        });
        if (last_area - area).abs() < p.area_variation_factor * st.original_area {
            st.stop = "area".into();
            break;
        }
        last_area = area;
    }
    st.final_area = mesh.area();
    st.final_vertices = mesh.live_vertices();
    st.fixed_vertices = mesh.fixed.iter().filter(|&&f| f).count();
    st.symbolic_reuses = solver.reuses;
    Ok(st)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// UV sphere of radius r.
    fn sphere(r: f64, nu: usize, nv: usize) -> MesoMesh {
        let mut pos = vec![[0.0, 0.0, r]];
        for i in 1..nv {
            let th = std::f64::consts::PI * i as f64 / nv as f64;
            for j in 0..nu {
                let ph = 2.0 * std::f64::consts::PI * j as f64 / nu as f64;
                pos.push([
                    r * th.sin() * ph.cos(),
                    r * th.sin() * ph.sin(),
                    r * th.cos(),
                ]);
            }
        }
        pos.push([0.0, 0.0, -r]);
        let last = pos.len() as u32 - 1;
        let ring = |i: usize, j: usize| (1 + (i - 1) * nu + j % nu) as u32;
        let mut tris = Vec::new();
        for j in 0..nu {
            tris.push([0, ring(1, j), ring(1, j + 1)]);
            tris.push([last, ring(nv - 1, j + 1), ring(nv - 1, j)]);
        }
        for i in 1..nv - 1 {
            for j in 0..nu {
                tris.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                tris.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        let n = pos.len();
        let orig: Vec<u32> = (0..n as u32).collect();
        MesoMesh::new(pos, tris, &orig, vec![None; n])
    }

    fn params(min_edge: f64) -> McfParams {
        McfParams {
            max_angle: 110f64.to_radians(),
            omega_h: 0.1,
            omega_p: 0.2,
            medially_centered: false,
            area_variation_factor: 1e-4,
            max_iterations: 200,
            min_edge_length: min_edge,
            zero: 1e-9,
        }
    }

    #[test]
    fn laplacian_step_shrinks_sphere_toward_centre() {
        let mut m = sphere(1.0, 24, 12);
        m.check(m.pos.len()).unwrap();
        let a0 = m.area();
        let mut s = Solver::default();
        s.step(&mut m, &params(0.002)).unwrap();
        let a1 = m.area();
        assert!(a1 < 0.9 * a0, "{a1} vs {a0}");
        // Symmetric input: centroid stays at the origin; vertices stay on a smaller sphere.
        let c: Point = m.pos.iter().fold([0.0; 3], |acc, p| {
            [acc[0] + p[0], acc[1] + p[1], acc[2] + p[2]]
        });
        for k in 0..3 {
            assert!((c[k] / m.pos.len() as f64).abs() < 1e-9);
        }
        // Second step with unchanged connectivity reuses the symbolic analysis.
        s.step(&mut m, &params(0.002)).unwrap();
        assert_eq!(s.reuses, 1);
    }

    #[test]
    fn fixed_vertices_do_not_move() {
        let mut m = sphere(1.0, 16, 8);
        m.fixed[0] = true;
        m.fixed[5] = true;
        m.version += 1;
        let (p0, p5) = (m.pos[0], m.pos[5]);
        Solver::default().step(&mut m, &params(0.002)).unwrap();
        assert_eq!(m.pos[0], p0);
        assert_eq!(m.pos[5], p5);
        assert_ne!(m.pos[1], sphere(1.0, 16, 8).pos[1]);
    }

    #[test]
    fn least_squares_matches_dense_reference() {
        // Compare one step against a dense normal-equation solve built independently.
        let mut m = sphere(1.0, 8, 5);
        m.fixed[3] = true;
        m.version += 1;
        m.pole[2] = Some([0.1, 0.2, 0.3]);
        let mut p = params(0.002);
        p.medially_centered = true;
        let before = m.clone();
        Solver::default().step(&mut m, &p).unwrap();
        let nv = before.pos.len();
        // Dense Laplacian over all vertices.
        let mut lmat = vec![vec![0.0; nv]; nv];
        for t in &before.tris {
            for k in 0..3 {
                let (a, b, c) = (
                    t[k] as usize,
                    t[(k + 1) % 3] as usize,
                    t[(k + 2) % 3] as usize,
                );
                let ct = cot(
                    &sub(&before.pos[a], &before.pos[c]),
                    &sub(&before.pos[b], &before.pos[c]),
                );
                lmat[a][b] += ct;
                lmat[b][a] += ct;
                lmat[a][a] -= ct;
                lmat[b][b] -= ct;
            }
        }
        let free: Vec<usize> = (0..nv).filter(|&v| !before.fixed[v]).collect();
        let nf = free.len();
        // Stack rows: Laplacian rows of free vertices, ω_H rows, ω_P rows.
        let mut rows: Vec<(Vec<f64>, [f64; 3])> = Vec::new();
        for &i in &free {
            let mut r = vec![0.0; nf];
            let mut b = [0.0; 3];
            for j in 0..nv {
                if let Some(jj) = free.iter().position(|&f| f == j) {
                    r[jj] = lmat[i][j];
                } else {
                    for k in 0..3 {
                        b[k] -= lmat[i][j] * before.pos[j][k];
                    }
                }
            }
            rows.push((r, b));
        }
        for (ii, &i) in free.iter().enumerate() {
            let mut r = vec![0.0; nf];
            r[ii] = p.omega_h;
            let x = before.pos[i];
            rows.push((r, [p.omega_h * x[0], p.omega_h * x[1], p.omega_h * x[2]]));
            if let Some(q) = before.pole[i] {
                let mut r = vec![0.0; nf];
                r[ii] = p.omega_p;
                rows.push((r, [p.omega_p * q[0], p.omega_p * q[1], p.omega_p * q[2]]));
            }
        }
        let a = Mat::<f64>::from_fn(rows.len(), nf, |i, j| rows[i].0[j]);
        let b = Mat::<f64>::from_fn(rows.len(), 3, |i, k| rows[i].1[k]);
        let ata = a.transpose() * &a;
        let atb = a.transpose() * &b;
        use faer::prelude::Solve;
        let x = ata.llt(Side::Lower).unwrap().solve(&atb);
        for (ii, &i) in free.iter().enumerate() {
            for k in 0..3 {
                assert!((x[(ii, k)] - m.pos[i][k]).abs() < 1e-9, "vertex {i}");
            }
        }
    }

    #[test]
    fn sphere_contracts_to_a_point_cluster() {
        let mut m = sphere(1.0, 24, 12);
        let st = contract(
            &mut m,
            &params(0.004),
            &crate::progress::Progress::hidden().stage("", 0),
        )
        .unwrap();
        assert!(st.final_area < 1e-2 * st.original_area, "{st:?}");
        m.check(m.corr.iter().map(|c| c.len()).sum()).unwrap();
    }

    #[test]
    fn degenerate_disk_detection() {
        // A flat fan is a disk; a vertex whose whole neighbourhood is within radius of a
        // closed sphere-like mesh is not (Euler characteristic 2).
        let mut m = sphere(1.0, 8, 4);
        assert_eq!(detect_degeneracies(&mut m, 0.1), 0);
        let mut tiny = sphere(1e-3, 8, 4);
        let n = detect_degeneracies(&mut tiny, 0.1);
        assert_eq!(n, tiny.pos.len());
    }
}
