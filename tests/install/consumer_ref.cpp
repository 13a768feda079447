// Links lfm::ref from the installed package and runs one factorization.
#include <ref/factorization/factorization.h>

#include <cstdio>

int main() {
  Eigen::MatrixXd a(3, 2);
  a << 1, 2, 2, 4, 3, 6;  // rank 1
  const auto f = lfm::factor::factorize(a, lfm::factor::FactorOptions{});
  std::printf("rel_error %g\n", f.diag.rel_error);
  return f.diag.rel_error < 1e-12 ? 0 : 1;
}
