// lfm library: the pipeline over a folder of meshes (ref/studies/library.h), its shards and their
// merge, and the case it derives from one mesh.
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/factorization/factor_options.h"
#include "ref/scene/auto_case.h"
#include "ref/scene/creases.h"
#include "ref/studies/library.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace {

using nlohmann::json;

struct LibraryArgs {
  std::string meshes, out, material, shard;
  lfm::LibraryOptions o;
  std::vector<std::string> settings;
  bool json = false;
  // merge
  std::vector<std::string> merge_dirs;
  std::string merge_out;
  // case
  std::string case_mesh, case_out;
  // edges
  std::string edges_mesh;
  std::vector<double> between{40, 60};
};

// "i/n" with 0 <= i < n.
std::pair<int, int> parse_shard(const std::string& s) {
  int i = -1, n = 0;
  char slash = 0, rest = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &i, &slash, &n, &rest) != 3 || slash != '/' || n < 1 ||
      i < 0 || i >= n)
    throw lfm::cli::UsageError("--shard '" + s + "': expected i/n with 0 <= i < n (i: 0-based, as "
                               "SLURM_ARRAY_TASK_ID)");
  return {i, n};
}

// "svd:1,svd:3" -> settings.
std::vector<lfm::LibrarySetting> parse_settings(const std::vector<std::string>& items) {
  std::vector<lfm::LibrarySetting> out;
  for (const std::string& it : items) {
    const auto colon = it.find(':');
    int k = 0;
    if (colon == std::string::npos || std::sscanf(it.c_str() + colon + 1, "%d", &k) != 1 || k < 1 || k > 16 ||
        std::to_string(k) != it.substr(colon + 1))
      throw lfm::cli::UsageError("--settings '" + it + "': expected METHOD:K, K in 1..16 (svd:3)");
    out.push_back({it.substr(0, colon), k});
    lfm::cli::option_value("--settings", [&] { return lfm::factor::parse_method(out.back().method); });
  }
  if (out.empty()) throw lfm::cli::UsageError("--settings: give at least one METHOD:K");
  return out;
}

void print_summary(const lfm::LibraryResult& r, const std::filesystem::path& out, bool as_json) {
  const json j = lfm::library_summary_json(r, out);
  if (as_json) {
    std::cout << lfm::json_text(j) << "\n";
    return;
  }
  std::printf("%s: %d meshes: %d used, %d skipped, %d failed (library.md, library.csv, times.md, "
              "charts)\n", out.string().c_str(), j["meshes"].get<int>(), j["ok"].get<int>(),
              j["skipped"].get<int>(), j["failed"].get<int>());
  for (const lfm::GrowthFit& g : lfm::library_growth(r))
    std::printf("  %-22s growth exponent %.3f over %d meshes (%.3f over the %d of >= %d triangles)\n",
                g.stage.c_str(), g.exponent, g.points, g.exponent_large, g.points_large,
                lfm::kGrowthFitMinTriangles);
}

const lfm::cli::Command library_cmd{
    "", "library",
    "the pipeline on every mesh of a folder: table, charts, growth per stage; shards and merge",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<LibraryArgs>();
      a->o.threads = lfm::cli::default_threads();
      app.add_option("--meshes", a->meshes, "folder of meshes (*.obj, *.off, *.ply, *.stl), taken in "
                                            "byte order of their names");
      app.add_option("--out", a->out, "output folder (library.md, library.csv, times.md, charts, "
                                      "results.json)");
      app.add_option("--material", a->material, "JSON file: the material every case gets, in the case "
                                                "file's \"material\" format (default: ref/studies/LIBRARY.md)");
      app.add_option("--count", a->o.count, "only the first N meshes (0: all)")->check(lfm::cli::integer_at_least(0));
      app.add_option("--shard", a->shard, "i/n: only the meshes at positions p with p mod n == i");
      app.add_option("--views", a->o.case_options.views, "cameras of each mesh's rig")
          ->check(lfm::cli::integer_at_least(4))->capture_default_str();
      app.add_option("--size", a->o.case_options.size, "width and height of each photograph (pixels)")
          ->check(CLI::Range(16, 4096))->capture_default_str();
      app.add_option("--max-triangles", a->o.max_triangles, "larger meshes are skipped as too large")
          ->check(lfm::cli::integer_at_least(1))->capture_default_str();
      app.add_option("--crease-angle", a->o.crease_angle_deg,
                     "split vertices along creases above this angle (degrees) before resampling "
                     "(ref/scene/creases.h); 0: the mesh as read")
          ->check(CLI::Range(0.0, 180.0))->capture_default_str();
      app.add_option("--ring-split", a->o.ring_share,
                     "after the visibility, split vertices whose ring's triangles share fewer than this "
                     "fraction of the views of the least-seen one (ref/resampling/ring_split.h); 0: none")
          ->check(CLI::Range(0.0, 1.0))->capture_default_str();
      app.add_option("--settings", a->settings, "METHOD:K settings (comma separated; default svd:1,svd:3)")
          ->delimiter(',');
      app.add_option("--threads", a->o.threads, "threads (outputs do not depend on it)")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");

      CLI::App* merge = app.add_subcommand("merge", "merge the OUT folders of a run's shards into one "
                                                    "(library.csv and library.md as one run writes them)");
      merge->add_option("DIRS", a->merge_dirs, "the shards' OUT folders")->required();
      merge->add_option("--out", a->merge_out, "the merged folder")->required();
      merge->add_flag("--json", a->json, "print one JSON object");

      CLI::App* one = app.add_subcommand("case", "the case lfm library derives from one mesh: "
                                                 "DIR/case.json and DIR/mesh.obj (lfm process, eval)");
      one->add_option("MESH", a->case_mesh, "mesh file")->required();
      one->add_option("--out", a->case_out, "folder (created)")->required();
      one->add_option("--views", a->o.case_options.views, "cameras of the rig")
          ->check(lfm::cli::integer_at_least(4))->capture_default_str();
      one->add_option("--size", a->o.case_options.size, "photograph size (pixels)")
          ->check(CLI::Range(16, 4096))->capture_default_str();
      one->add_option("--material", a->material, "material JSON file (default: ref/studies/LIBRARY.md)");
      one->add_option("--max-triangles", a->o.max_triangles, "larger meshes are refused")
          ->check(lfm::cli::integer_at_least(1))->capture_default_str();

      CLI::App* edges = app.add_subcommand("edges", "count the edges whose two faces' normals lie between two "
                                                    "angles: the edges a crease angle of LO splits and HI does not");
      edges->add_option("MESH", a->edges_mesh, "mesh file (read as lfm library reads it)")->required();
      edges->add_option("--between", a->between, "LO,HI in degrees, 0 <= LO < HI <= 180")
          ->delimiter(',')->expected(2)->check(CLI::Range(0.0, 180.0))->capture_default_str();
      edges->add_option("--max-triangles", a->o.max_triangles, "larger meshes are refused")
          ->check(lfm::cli::integer_at_least(1))->capture_default_str();
      edges->add_flag("--json", a->json, "print one JSON object");

      return [a, merge, one, edges] {
        if (edges->parsed()) {
          if (!(a->between[0] < a->between[1]))
            throw lfm::cli::UsageError("--between: expected LO,HI with LO < HI (degrees)");
          const lfm::MeshVerdict v = lfm::mesh_verdict(a->edges_mesh, a->o.max_triangles);
          if (!v.usable) throw std::runtime_error(a->edges_mesh + ": not usable for the library: " + v.reason);
          const lfm::EdgeAngleCount c = lfm::count_edges_between(v.mesh, a->between[0], a->between[1]);
          if (a->json) {
            json j;
            j["mesh"] = a->edges_mesh;
            j["triangles"] = v.mesh.triangles.size();
            j["between"] = a->between;
            j["edges"] = c.edges;
            j["two_faced"] = c.two_faced;
            j["count"] = c.between;
            std::cout << lfm::json_text(j) << "\n";
          } else {
            std::printf("%s: %zu triangles, %zu edges (%zu shared by two faces): %zu between %g and %g degrees\n",
                        a->edges_mesh.c_str(), v.mesh.triangles.size(), c.edges, c.two_faced, c.between,
                        a->between[0], a->between[1]);
          }
          return lfm::cli::kExitOk;
        }
        a->o.case_options.material_file = a->material;
        if (merge->parsed()) {
          std::vector<std::filesystem::path> dirs(a->merge_dirs.begin(), a->merge_dirs.end());
          const lfm::LibraryResult r = lfm::merge_library(dirs, a->merge_out);
          print_summary(r, a->merge_out, a->json);
          return lfm::cli::kExitOk;
        }
        if (one->parsed()) {
          const lfm::MeshVerdict v = lfm::mesh_verdict(a->case_mesh, a->o.max_triangles);
          if (!v.usable)
            throw std::runtime_error(a->case_mesh + ": not usable for a library case: " + v.reason);
          const std::filesystem::path mesh(a->case_mesh);
          lfm::auto_case(v.mesh, mesh.stem().string(), a->case_out, a->o.case_options);
          std::printf("%s/case.json: %zu triangles, normalized into the unit sphere%s%s\n",
                      a->case_out.c_str(), v.mesh.triangles.size(), v.notes.empty() ? "" : "; ",
                      v.notes.c_str());
          return lfm::cli::kExitOk;
        }
        if (a->meshes.empty()) throw lfm::cli::UsageError("--meshes DIR is required (or: merge, case, edges)");
        if (a->out.empty()) throw lfm::cli::UsageError("--out DIR is required");
        if (!a->shard.empty()) std::tie(a->o.shard, a->o.shards) = parse_shard(a->shard);
        if (!a->settings.empty()) a->o.settings = parse_settings(a->settings);
        a->o.meshes = a->meshes;
        a->o.out = a->out;
        a->o.progress = lfm::stderr_is_terminal();
        const lfm::LibraryResult r = lfm::run_library(a->o);
        print_summary(r, a->out, a->json);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
