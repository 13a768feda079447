// The stability map runs on its reduced sweep, no method returns NaN or fails anywhere, and
// the map says what the theory says it must: svd is optimal everywhere, MU degrades.
#include "ref/studies/stability.h"

#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>

using namespace lfm::factor;

TEST_CASE("reduced stability sweep: runs, never NaN, never fails") {
  StabilityOptions o;
  o.reduced = true;
  const std::vector<StabilityResult> rs = run_stability(o);
  const size_t cases = stability_cases(true).size();
  REQUIRE(rs.size() == cases * o.ranks.size() * stability_methods().size());
  std::set<std::string> families, statuses;
  for (const StabilityResult& r : rs) {
    CAPTURE(r.family + " " + r.name + " " + r.method + "/" + r.solver + " K=" +
            std::to_string(r.rank) + " " + r.error);
    CHECK(r.status != "fails");
    CHECK(std::isfinite(r.rel_error));
    CHECK(std::isfinite(r.bound));
    CHECK(r.rel_error >= 0);
    CHECK(r.rel_error <= 1 + 1e-12);  // every method does at least as well as zero factors
    if (r.method == "svd") CHECK(r.status == "converges");
    families.insert(r.family);
    statuses.insert(r.status);
  }
  CHECK(families == std::set<std::string>{"noise", "condition", "repeated", "dynamic_range",
                                          "zero_blocks"});
  CHECK(statuses.count("degrades") == 1);  // MU on signed or K = 4 matrices, at least
}

TEST_CASE("power reports non-convergence in the repeated family (full-sweep case)") {
  // The gap = 1e-3 case of the full sweep, alone: sigma_1/sigma_2 = 1/(1 - 1e-3).
  for (const StabilityCase& c : stability_cases(false)) {
    if (c.family != "repeated" || c.parameter != 1e-3) continue;
    FactorOptions o;
    o.method = Method::power;
    o.rank = 1;
    const Factorization f = factorize(c.matrix, o);
    CHECK_FALSE(f.diag.converged);
    CHECK(f.diag.rel_error <= kDegradeFactor * f.diag.eckart_young_bound);
  }
}
