// What a factorization is asked to do (factorization.h runs it): the method and its solver,
// the rank, the stopping rules with their defaults, the seed, and the trace a step-by-step
// report receives. Apart from factorization.h so that the method kernels (factor_svd.h,
// factor_nmf.h, factor_power.h) and the front door that calls them both depend on it, not on
// each other.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm::factor {

enum class Method { svd, nmf, power };
enum class SvdSolver { dense, fast };
enum class NmfAlgo { hals, mu };
enum class NmfInit { nndsvd, random };

std::string_view to_string(Method m);
std::string_view to_string(SvdSolver s);
std::string_view to_string(NmfAlgo a);
std::string_view to_string(NmfInit i);
// Parse the CLI spellings ("svd", "fast", "hals", ...); throw std::invalid_argument naming the
// accepted values otherwise.
Method parse_method(std::string_view s);
SvdSolver parse_solver(std::string_view s);
NmfAlgo parse_nmf_algo(std::string_view s);
NmfInit parse_nmf_init(std::string_view s);

// The sign rule, applied to every term of every method: flip (surface_k, view_k) together so
// that the view factor's entry of largest magnitude is positive; ties go to the lowest index.
// A term whose view factor is all zero is decided the same way on its surface factor.
inline constexpr const char* kSignRule =
    "largest-magnitude entry of each view factor positive (ties: lowest index)";

// One step of a method, for `lfm factor --trace`. Values are in the input's scale.
struct TraceStep {
  enum class Kind {
    svd_result,      // svd: singular values and vectors (values: sigma_1..; surface/view)
    power_step,      // power: one iteration of term `term`
    power_term,      // power: term `term` accepted and deflated
    nmf_init,        // nmf: the starting factors
    nmf_step,        // nmf: one iteration
    note             // free text (fallbacks)
  };
  Kind kind = Kind::note;
  int term = 0;             // 0-based term index (power)
  int iteration = 0;        // 1-based iteration within the term / run
  double rayleigh = 0;      // power: Rayleigh quotient u^T R v (the sigma estimate)
  double change = 0;        // power: ||v_t - v_{t-1}||; nmf: relative error decrease
  double rel_error = 0;     // nmf: ||A - W H^T||_F / ||A||_F (cheap estimate); power_term
  Eigen::VectorXd vector;   // power: the view-side unit vector v_t
  Eigen::VectorXd values;   // svd: singular values
  Eigen::MatrixXd surface;  // nmf: W (rows x K); svd: U
  Eigen::MatrixXd view;     // nmf: H (cols x K), scaled so W H^T approximates A; svd: V
  std::string text;         // note
};
using TraceSink = std::function<void(const TraceStep&)>;

struct FactorOptions {
  Method method = Method::svd;
  int rank = 1;                        // K >= 1; K > min(rows, cols) gives zero extra terms
  SvdSolver solver = SvdSolver::fast;  // svd only (nmf uses it for its NNDSVD start)
  NmfAlgo nmf_algo = NmfAlgo::hals;
  NmfInit nmf_init = NmfInit::nndsvd;
  int max_iter = 0;    // 0: the method's default (kDefaultMaxIter*)
  double tol = 0;      // 0: the method's default (kDefaultTol*); meaning per method in README
  std::uint64_t seed = 0x1f3d5b79a2c4e681ULL;  // random starts (fast svd, power, nmf random)
  bool compute_bound = true;  // Eckart-Young bound needs all singular values (a dense SVD)
  TraceSink trace;            // empty: no trace
};

// Defaults, each with its reason.
// Fast svd: block = K + oversampling; Halko et al. 2011 (section 4.2) suggest 5 to 10 extra
// columns: the convergence rate per power step is (sigma_{K+p+1}/sigma_K)^2. 6 passes every
// test (flat random spectra included) with 30% less work per step than 10.
inline constexpr int kSvdOversampling = 6;
// At least two power steps before the first convergence test (the issue; Halko et al. 4.5).
inline constexpr int kSvdMinPowerSteps = 2;
inline constexpr int kDefaultMaxIterSvd = 300;
// Stop when the captured energy sum_{i<=K} sigma_i^2 grows by less than tol times the tail
// energy estimate (its part inside the block, a lower bound of the true tail): the missed
// energy is then ~tol of the optimal error^2 when convergence is fast, below the 1e-9 the
// tests demand (error^2 = bound^2 + missed energy) unless the spectrum is flat past K + 10.
inline constexpr double kDefaultTolSvd = 1e-10;
// Power: the LFM appendix iterates until the vector stops changing; 1e-10 in the unit
// vector gives singular vectors to ~1e-10 when sigma_2/sigma_1 <= 0.9.
inline constexpr double kDefaultTolPower = 1e-10;
inline constexpr int kDefaultMaxIterPower = 2000;
// NMF: stop when one sweep lowers ||A - WH^T||_F by less than tol of itself (scikit-learn's
// criterion is the same idea relative to the initial error, every 10 iterations).
inline constexpr double kDefaultTolNmf = 1e-6;
inline constexpr int kDefaultMaxIterNmf = 2000;

}  // namespace lfm::factor
