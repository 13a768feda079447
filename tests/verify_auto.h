// `lfm verify --tolerance auto` as the tests call it on an image and the plan's tolerance map
// (ref/compare/verify.h; the CLI does the same with --bundle B --camera C).
#pragma once

#include "ref/compare/verify.h"

namespace lfm::test {

inline VerifyResult verify_auto(const ImageU8& expected, const ImageU8& actual, const ToleranceMap& map,
                                int position_deviation = kDefaultAmbiguousDeviation) {
  VerifyOptions o;
  o.auto_tolerance = true;
  o.position_deviation = position_deviation;
  o.background = *map.background;
  return verify_images(expected, actual, o, &map);
}

}  // namespace lfm::test
