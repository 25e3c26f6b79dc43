//! Linear-FEM harmonic radial coordinate (for comparison with the MFS one).
//!
//! What it computes: the piecewise-linear `w` minimizing the Dirichlet energy on the part's
//! tets with `w = 0` at the guard vertex and `w = 1` on the boundary vertices: the stiffness
//! matrix `K_ij = Σ_t vol(t) ∇λ_i·∇λ_j` (the cotangent weights
//! `−(1/6) Σ l_kl cot θ_kl`), restricted to the free vertices, solved by a sparse Cholesky
//! factorization (`faer`, AMD ordering, sequential so the result does not depend on the
//! thread count). Known weakness, and the reason it is a comparison: with obtuse dihedral
//! angles `K` is not an M-matrix, the discrete maximum principle fails and `w` can leave
//! `(0, 1)` or be non-monotone along rays; and a single pinned vertex is a discrete Green's
//! function, so `w` rises to near 1 within a few rings of the guard.
//!
//! Cost: O(n) assembly for `n` tets, O(nnz(L)) for the factorization (fill of a 3D mesh
//! under AMD: roughly O(V^1.3..1.5) entries).

use crate::error::{Error, Result};
use crate::math::{dot, tet_det, tri_normal};
use crate::mesh::{TetMesh, TET_FACES};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par, Side};

/// Stiffness contributions of one tet: `K[i][j] = N_i·N_j/(36 V)` with `N_i` the outward
/// area-vector (twice the area) of the face opposite vertex `i`.
pub fn tet_stiffness(p: [&[f64; 3]; 4]) -> [[f64; 4]; 4] {
    let vol6 = tet_det(p[0], p[1], p[2], p[3]);
    let mut n = [[0.0; 3]; 4];
    for i in 0..4 {
        let f = TET_FACES[i];
        n[i] = tri_normal(p[f[0]], p[f[1]], p[f[2]]);
    }
    let mut k = [[0.0; 4]; 4];
    // V = vol6/6 ⇒ 36 V = 6 vol6.
    for i in 0..4 {
        for j in 0..4 {
            k[i][j] = dot(&n[i], &n[j]) / (6.0 * vol6);
        }
    }
    k
}

/// The FEM radial coordinate at every vertex: 0 at `guard`, 1 at boundary vertices.
pub fn harmonic_radial(part: &TetMesh, is_boundary: &[bool], guard: u32) -> Result<Vec<f64>> {
    let nv = part.positions.len();
    // Free vertex numbering.
    let mut id = vec![u32::MAX; nv];
    let mut nfree = 0usize;
    for v in 0..nv {
        if !is_boundary[v] && v as u32 != guard {
            id[v] = nfree as u32;
            nfree += 1;
        }
    }
    let mut w = vec![0.0; nv];
    for v in 0..nv {
        if is_boundary[v] {
            w[v] = 1.0;
        }
    }
    if nfree == 0 {
        return Ok(w);
    }
    let mut trip: Vec<(u32, u32, f64)> = Vec::with_capacity(part.tets.len() * 10);
    let mut rhs = vec![0.0; nfree];
    for t in 0..part.tets.len() {
        let tet = part.tets[t];
        let k = tet_stiffness(part.corners(t));
        for i in 0..4 {
            let gi = id[tet[i] as usize];
            if gi == u32::MAX {
                continue;
            }
            for j in 0..4 {
                let vj = tet[j] as usize;
                let gj = id[vj];
                if gj == u32::MAX {
                    rhs[gi as usize] -= k[i][j] * w[vj];
                } else if gj <= gi {
                    // lower triangle (row ≥ col)
                    trip.push((gi, gj, k[i][j]));
                }
            }
        }
    }
    trip.sort_unstable_by_key(|a| (a.1, a.0));
    let mut merged: Vec<Triplet<u32, u32, f64>> = Vec::with_capacity(trip.len() / 2);
    for (r, c, v) in trip {
        match merged.last_mut() {
            Some(last) if last.row == r && last.col == c => last.val += v,
            _ => merged.push(Triplet {
                row: r,
                col: c,
                val: v,
            }),
        }
    }
    let a = SparseColMat::<u32, f64>::try_new_from_triplets(nfree, nfree, &merged)
        .map_err(|e| Error::stage("param", format!("FEM matrix assembly failed: {e:?}")))?;
    let par = Par::Seq;
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        Default::default(),
        Default::default(),
    )
    .map_err(|e| Error::stage("param", format!("FEM symbolic Cholesky failed: {e:?}")))?;
    let mut values = vec![0.0f64; symbolic.len_val()];
    {
        let mut mem =
            MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| {
                Error::stage(
                    "param",
                    format!("FEM stiffness matrix is not positive definite ({e:?}); is every free vertex connected to the boundary?"),
                )
            })?;
    }
    let llt = LltRef::new(&symbolic, &values);
    let mut x = Mat::<f64>::zeros(nfree, 1);
    for i in 0..nfree {
        x[(i, 0)] = rhs[i];
    }
    {
        let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        llt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut mem));
    }
    for v in 0..nv {
        let g = id[v];
        if g != u32::MAX {
            w[v] = x[(g as usize, 0)];
        }
    }
    if w.iter().any(|x| !x.is_finite()) {
        return Err(Error::stage(
            "param",
            "FEM solve produced non-finite values",
        ));
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_rows_sum_to_zero_and_match_cotangent_formula() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.2, 0.3, 0.9],
        ];
        let k = tet_stiffness([&p[0], &p[1], &p[2], &p[3]]);
        for i in 0..4 {
            let s: f64 = k[i].iter().sum();
            assert!(s.abs() < 1e-12);
        }
        // Off-diagonal = −(1/6) l_kl cot θ_kl for the opposite edge kl.
        let (i, j, kk, l) = (0, 1, 2, 3);
        let e = crate::math::sub(&p[l], &p[kk]);
        let len = dot(&e, &e).sqrt();
        // dihedral angle at edge (kk,l) between faces (kk,l,i) and (kk,l,j)
        let ni = tri_normal(&p[l], &p[kk], &p[i]);
        let nj = tri_normal(&p[l], &p[kk], &p[j]);
        let cos = dot(&ni, &nj) / (dot(&ni, &ni) * dot(&nj, &nj)).sqrt();
        let theta = cos.acos();
        let expected = -len / (6.0 * theta.tan());
        assert!(
            (k[i][j] - expected).abs() < 1e-12,
            "{} vs {}",
            k[i][j],
            expected
        );
    }
}
