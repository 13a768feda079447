#include "ref/gl/cross_check_json.h"

#include <nlohmann/json.hpp>

namespace lfm::gl {

using nlohmann::json;

namespace {

json rgba(const std::array<std::uint8_t, 4>& c) { return {c[0], c[1], c[2], c[3]}; }

void add_totals(json& j, const SuiteComparison& t) { j.update(totals_json(t)); }

void add_failures(json& j, const std::vector<SceneFailure>& failures) {
  j["failing_scenes"] = failures.size();
  json list = json::array();
  for (const auto& f : failures) list.push_back(failure_json(f));
  j["failures"] = std::move(list);
}

void add_context(json& j, const CrossCheckContext& c, const GlSession& s) {
  j["driver"] = c.driver;
  j["renderer"] = s.renderer();
  j["gl_version"] = s.version();
  j["platform"] = s.platform();
  j["profile"] = c.profile;
  j["executor"] = c.executor;
  j["target"] = c.target;
}

json file_json(const DrawFileCheck& fc) {
  json j;
  j["file"] = fc.file;
  j["description"] = fc.description;
  add_totals(j, fc.totals);
  j["pass"] = fc.identical();
  add_failures(j, fc.failures);
  if (!fc.gl_image.empty()) j["gl_image"] = fc.gl_image;
  return j;
}

}  // namespace

json totals_json(const SuiteComparison& t) {
  json j;
  j["scenes"] = t.scenes;
  j["pixels"] = t.pixels;
  j["identical"] = t.identical;
  j["identical_fraction"] = t.identical_fraction();
  j["max_diff"] = t.max_diff;
  j["coverage_mismatch"] = t.coverage_mismatch;
  j["writes_mismatch"] = t.writes_mismatch;
  json hist = json::object();
  const auto h = t.histogram();
  for (std::size_t b = 0; b < h.size(); ++b) hist[kDiffBucketNames[b]] = h[b];
  j["histogram"] = hist;
  j["p99"] = t.percentile(0.99);
  j["p999"] = t.percentile(0.999);
  return j;
}

json failure_json(const SceneFailure& f) {
  const auto& c = f.comparison;
  json e{{"index", f.index},
         {"description", f.description},
         {"pixels", c.pixels},
         {"differing", c.differing()},
         {"max_diff", c.max_diff},
         {"coverage_mismatch", c.coverage_mismatch},
         {"writes_mismatch", c.writes_mismatch}};
  if (c.has_first_diff)
    e["first"] = {{"x", c.first_diff.x},           {"y", c.first_diff.y},
                  {"ours", rgba(c.first_diff.a)},   {"gl", rgba(c.first_diff.b)},
                  {"ours_writes", c.first_diff.writes_a}, {"gl_writes", c.first_diff.writes_b}};
  return e;
}

json cross_check_json(const CrossCheckContext& context, const GlSession& session,
                      const CrossCheckOptions& options, const CrossCheckReport& r,
                      double min_identical, bool pass) {
  json j;
  add_totals(j, r.totals);
  add_context(j, context, session);
  j["seed"] = options.seed;
  j["first"] = options.first;
  if (options.bc1) {
    // Which decode raster/ used for the bc1 textures, and whether the context has S3TC.
    j["scene_set"] = "bc1";
    j["bc1_decode"] = raster::bc1_decode_name(raster::parse_profile(context.profile).bc1_decode);
    j["s3tc"] = session.s3tc();
  }
  j["min_identical"] = min_identical;
  j["pass"] = pass;
  add_failures(j, r.failures);
  return j;
}

json draw_files_json(const CrossCheckContext& context, const GlSession& session,
                     const std::vector<DrawFileCheck>& checks) {
  const DrawFilesSummary s = summarize(checks);
  json j;
  add_totals(j, s.totals);
  add_context(j, context, session);
  j["mode"] = "draws";
  j["pass"] = s.pass();
  add_failures(j, s.failures);
  for (std::size_t k = 0; k < s.failures.size(); ++k)
    j["failures"][k]["file"] = checks[static_cast<std::size_t>(s.failures[k].index)].file;
  json files = json::array();
  for (const DrawFileCheck& fc : checks) files.push_back(file_json(fc));
  j["files"] = std::move(files);
  return j;
}

json exported_scene_json(const ExportedScene& e) {
  return {{"scene", e.index}, {"seed", e.seed}, {"description", e.description}, {"file", e.file}};
}

}  // namespace lfm::gl
