#include "ref/factorization/factor_options.h"

#include <sstream>
#include <stdexcept>

namespace lfm::factor {

std::string_view to_string(Method m) {
  switch (m) {
    case Method::svd: return "svd";
    case Method::nmf: return "nmf";
    case Method::power: return "power";
  }
  return "?";
}
std::string_view to_string(SvdSolver s) { return s == SvdSolver::dense ? "dense" : "fast"; }
std::string_view to_string(NmfAlgo a) { return a == NmfAlgo::hals ? "hals" : "mu"; }
std::string_view to_string(NmfInit i) { return i == NmfInit::nndsvd ? "nndsvd" : "random"; }

namespace {
[[noreturn]] void bad_choice(std::string_view what, std::string_view got,
                             std::string_view accepted) {
  std::ostringstream os;
  os << "unknown " << what << " '" << got << "' (use one of: " << accepted << ")";
  throw std::invalid_argument(os.str());
}
}  // namespace

Method parse_method(std::string_view s) {
  if (s == "svd" || s == "pca") return Method::svd;
  if (s == "nmf") return Method::nmf;
  if (s == "power") return Method::power;
  if (s == "factor4" || s == "FACTOR4")
    throw std::invalid_argument(
        "method 'factor4' is not implemented: the seed names it but never describes it beyond "
        "\"similar to SVD\"; use svd, nmf or power (the LFM paper's appendix method)");
  bad_choice("method", s, "svd, nmf, power");
}
SvdSolver parse_solver(std::string_view s) {
  if (s == "dense") return SvdSolver::dense;
  if (s == "fast") return SvdSolver::fast;
  bad_choice("svd solver", s, "dense, fast");
}
NmfAlgo parse_nmf_algo(std::string_view s) {
  if (s == "hals") return NmfAlgo::hals;
  if (s == "mu") return NmfAlgo::mu;
  bad_choice("nmf algorithm", s, "hals, mu");
}
NmfInit parse_nmf_init(std::string_view s) {
  if (s == "nndsvd") return NmfInit::nndsvd;
  if (s == "random") return NmfInit::random;
  bad_choice("nmf init", s, "nndsvd, random");
}

}  // namespace lfm::factor
