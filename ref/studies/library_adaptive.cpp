// What each mesh needs (library.h): the ladder of adaptive-rank bundles, made from one svd
// factorization at kLibraryAdaptiveMaxRank truncated per target (truncate.h), each tiled,
// written (its bytes counted) and scored by eval (EvalContext::score); and the choice of the
// bundle of fewest bytes that reaches an interior PSNR.
#include "ref/studies/library.h"

#include "ref/base/files.h"
#include "ref/bundle/bundle.h"
#include "ref/factorization/truncate.h"
#include "ref/pipeline/pipeline.h"
#include "ref/studies/eval.h"

#include <algorithm>
#include <sstream>

namespace lfm {

namespace fs = std::filesystem;

std::vector<LibraryAdaptive> library_adaptive_ladder_run(const EvalContext& cx, const fs::path& scratch,
                                                         int threads) {
  ProcessOptions po = cx.options;
  po.factor.method = factor::parse_method("svd");
  po.factor.rank = kLibraryAdaptiveMaxRank;
  po.float_atlases = false;
  const LightFieldFactors full = factor_light_field(cx.lf, po);
  const TruncationTable table = truncation_table(cx.lf, full, threads);
  std::vector<double> targets = library_adaptive_ladder();
  targets.push_back(0);  // the cap: every owner at kLibraryAdaptiveMaxRank
  std::vector<LibraryAdaptive> out;
  for (double target : targets) {
    ProcessOptions pt = po;
    pt.rank_target = target > 0 ? rank_target_psnr(target) : RankTarget{};
    const LightFieldFactors f = target > 0 ? truncate_factors(full, table, pt.rank_target, kLibraryAdaptiveMaxRank)
                                           : full;
    const Bundle b = tile_light_field(cx.lf, cx.in, f, pt);
    LibraryAdaptive a;
    a.target = target;
    for (const OwnerFactors& of : f.owners) {
      a.mean_rank += of.rank;
      a.max_rank = std::max(a.max_rank, of.rank);
    }
    if (!f.owners.empty()) a.mean_rank /= static_cast<double>(f.owners.size());
    write_bundle(b, scratch, false, threads);
    a.bytes = static_cast<long long>(folder_bytes(scratch));
    fs::remove_all(scratch);
    const EvalScore s = cx.score(b);
    a.like = s.like.db;
    a.fragments_per_frame = s.fragments_per_frame;
    out.push_back(a);
  }
  return out;
}

const LibraryAdaptive* library_needed(const LibraryMesh& m, double target_db) {
  const LibraryAdaptive* best = nullptr;
  for (const LibraryAdaptive& a : m.adaptive)
    if (a.like[static_cast<int>(Region::interior)] >= target_db && (!best || a.bytes < best->bytes)) best = &a;
  return best;
}

std::string view_maps_text(const ResampleDiagnostics& d) {
  std::ostringstream s;
  for (std::size_t i = 0; i < d.resolution_counts.size(); ++i) {
    if (!d.resolution_counts[i]) continue;
    const int n = i == 0 ? kSingleViewResolution : kViewResolutions[i - 1];
    s << (s.tellp() > 0 ? ", " : "") << n << "x" << n << ": " << d.resolution_counts[i];
  }
  return s.str();
}

}  // namespace lfm
