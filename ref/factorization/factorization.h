// Factorization stage (the second half of the original CalcDecomp): approximate one vertex
// ring's light-field matrix A (rows: surface texels, columns: view cells) by K products of a
// surface factor and a view factor, A ~ surface * view^T (Chen et al. 2002, section 3.2).
//
// Implements:
//  - svd   truncated SVD (= PCA without mean removal). Solver `dense`: Eigen BDCSVD, the
//          reference. Solver `fast`: randomized block subspace iteration with a QR at every
//          half step (Halko, Martinsson, Tropp 2011, algorithm 4.4), at least two power steps,
//          iterated until the Ritz values settle; dense fallback when min(rows, cols) <= K + 1
//          or when it does not settle.
//  - nmf   non-negative factorization: HALS coordinate descent (Cichocki & Phan 2009; Gillis
//          2014) from an NNDSVD start (Boutsidis & Gallopoulos 2008), or Lee-Seung
//          multiplicative updates (Lee & Seung 2001) from the same start.
//  - power rank-1 power iteration with deflation, one term at a time (LFM paper, appendix).
// Does not implement: "FACTOR4" (named by the seed, never described beyond "similar to
// SVD"), mean removal, weighting by visibility, any clipping or quantization (tiling's job).
//
// Normalization shared by every method: each surface column has unit Euclidean norm, the
// view column carries the scale, terms are ordered by energy ||view_k||^2 (descending, ties
// by lower index; empty terms are exactly zero and come last), and signs follow kSignRule below. Signed factors (svd, power) flow on.
// Determinism: no Eigen threading, fixed seeds, the same bits for the same input on any
// number of threads (callers parallelize over vertices, never inside one factorization).
#pragma once

#include "ref/factorization/factor_options.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm::factor {

struct FactorDiagnostics {
  std::string method;       // "svd", "nmf", "power"
  std::string solver;       // svd: "dense"/"fast"; nmf: "hals"/"mu"; power: "power"
  int rank = 0;             // K requested
  int iterations = 0;       // fast svd: power steps; nmf: sweeps; power: sum over terms
  std::vector<int> term_iterations;  // power: per term
  bool converged = false;   // the method's own stopping criterion was met
  std::string fallback;     // "" when none; otherwise what was done instead and why
  std::string note;         // "" or why the method did not converge (no fallback taken)
  double rel_error = 0;     // ||A - surface view^T||_F / ||A||_F (0 for the zero matrix)
  double norm = 0;          // ||A||_F
  double eckart_young_bound = 0;  // rel. error of the truncated SVD at this K (-1: not computed)
  Eigen::VectorXd singular_values;  // the top singular values the method saw (svd, nmf init)
  double flops = 0;         // floating-point operations in the matrix products (counted)
};

struct Factorization {
  Eigen::MatrixXd surface;         // rows x K, unit columns (zero for empty terms)
  Eigen::MatrixXd view;            // cols x K, carries the scale
  // ||surface_k view_k^T||_F^2 / ||A||_F^2 (a share, so it cannot overflow), descending.
  std::vector<double> term_energy;
  FactorDiagnostics diag;
  Eigen::MatrixXd reconstruction() const { return surface * view.transpose(); }
};

// Throws std::invalid_argument for K < 1, an empty matrix or a non-finite entry (naming the
// row and column). Never returns NaN or Inf.
Factorization factorize(const Eigen::MatrixXd& a, const FactorOptions& opts);
Factorization factorize(const Eigen::MatrixXf& a, const FactorOptions& opts);
// A given as a product A = samples * blend (dense times sparse; a light-field matrix is the
// texels' samples of the map's views times the cells' blend weights, decomposition.h). The
// fast svd multiplies by the two factors in turn and never forms A (cheaper when blend has
// more columns than rows); the other methods and solvers factorize the formed A. Equals
// factorize(samples * blend) up to rounding (the same iteration, the same random start).
Factorization factorize(const Eigen::MatrixXd& samples, const Eigen::SparseMatrix<double>& blend,
                        const FactorOptions& opts);

// The relative Frobenius error of the best rank-K approximation (Eckart & Young 1936),
// from all singular values of a dense BDCSVD; 0 for the zero matrix.
double eckart_young_bound(const Eigen::MatrixXd& a, int rank);

// ||A - U V^T||_F / ||A||_F, in the scale of A (no overflow for huge A); for the zero
// matrix 0 when U V^T is zero too, else 1.
double relative_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& surface,
                      const Eigen::MatrixXd& view);

}  // namespace lfm::factor
