//! The statics program without its friction cones, solved in closed form.
//!
//! Eq. (4) minimises 1/2 x'Px + q'x (P diagonal, positive) subject to A x = b and the
//! friction cones. Without the cones this is an equality-constrained QP whose optimum solves
//! the KKT system P x + q = A'λ, A x = b, i.e.
//!
//!   (A P⁻¹ A') λ = b + A P⁻¹ q,   x = P⁻¹ (A'λ - q).
//!
//! When that x lies inside every cone it is also the optimum of the full program (dropping a
//! constraint that the optimum satisfies cannot change the optimum of a convex problem), so
//! the interior-point solve is needed only when a cone is active or the system is singular
//! (fewer than three ground nodes, degenerate stances). A standing truss rarely uses all of
//! its friction, so most questions end here.

use nalgebra::{DMatrix, DVector};

/// The optimum of min 1/2 x'diag(p)x + q'x subject to A x = b: A has `rows` rows and
/// `p.len()` columns, given as triplets (those of later rows, the cone rows, are skipped).
/// `None` when A P⁻¹ A' is not positive definite (A not of full row rank: no unique
/// multiplier), which is left to the cone solver.
pub fn equality_qp(
    rows: usize,
    triplets: (&[usize], &[usize], &[f64]),
    b: &[f64],
    p: &[f64],
    q: &[f64],
) -> Option<Vec<f64>> {
    let (ti, tj, tv) = triplets;
    let mut a = DMatrix::<f64>::zeros(rows, p.len());
    for ((&i, &j), &v) in ti.iter().zip(tj).zip(tv).filter(|((&i, _), _)| i < rows) {
        a[(i, j)] += v;
    }
    let p_inv = DVector::from_iterator(p.len(), p.iter().map(|v| 1.0 / v));
    let q = DVector::from_column_slice(q);
    let scaled = DMatrix::from_fn(rows, p.len(), |i, j| a[(i, j)] * p_inv[j]);
    let m = &scaled * a.transpose();
    let rhs = DVector::from_column_slice(b) + &scaled * &q;
    let lambda = m.cholesky()?.solve(&rhs);
    let x = (a.transpose() * lambda - q).component_mul(&p_inv);
    Some(x.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_form_meets_the_constraints_and_the_optimality_conditions() {
        // min 1/2 (x0² + 2 x1² + 4 x2²) + x0 s.t. x0 + x1 + x2 = 1, x1 - x2 = 0.5.
        let (i, j, v) = (
            vec![0, 0, 0, 1, 1],
            vec![0, 1, 2, 1, 2],
            vec![1.0, 1.0, 1.0, 1.0, -1.0],
        );
        let x = equality_qp(
            2,
            (&i, &j, &v),
            &[1.0, 0.5],
            &[1.0, 2.0, 4.0],
            &[1.0, 0.0, 0.0],
        )
        .unwrap();
        assert!((x[0] + x[1] + x[2] - 1.0).abs() < 1e-12);
        assert!((x[1] - x[2] - 0.5).abs() < 1e-12);
        // Stationarity: the gradient P x + q lies in the row space of A, spanned by (1,1,1)
        // and (0,1,-1); its component along their normal (2,-1,-1) vanishes.
        let g = [x[0] + 1.0, 2.0 * x[1], 4.0 * x[2]];
        assert!((2.0 * g[0] - g[1] - g[2]).abs() < 1e-12, "{g:?}");
    }

    #[test]
    fn dependent_rows_are_left_to_the_cone_solver() {
        let (i, j, v) = (vec![0, 1], vec![0, 0], vec![1.0, 2.0]);
        assert!(equality_qp(2, (&i, &j, &v), &[1.0, 2.0], &[1.0], &[0.0]).is_none());
    }
}
