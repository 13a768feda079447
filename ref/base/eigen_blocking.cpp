#include "ref/base/eigen_blocking.h"

#include <Eigen/Core>

#include <mutex>

namespace lfm {

void pin_eigen_blocking() {
  static std::mutex lock;
  const std::lock_guard<std::mutex> guard(lock);
  if (Eigen::l1CacheSize() != kEigenL1Bytes || Eigen::l2CacheSize() != kEigenL2Bytes ||
      Eigen::l3CacheSize() != kEigenL3Bytes)
    Eigen::setCpuCacheSizes(kEigenL1Bytes, kEigenL2Bytes, kEigenL3Bytes);
}

}  // namespace lfm
