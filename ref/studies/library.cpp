#include "ref/studies/library.h"

#include "raster/atomic_file.h"
#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/bundle/bundle.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/studies/eval.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <new>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Error messages of a mesh's run go into the table: the per-process work folder is replaced
// by a fixed word so that a shard's table equals the local run's.
std::string without(std::string text, const std::string& path, const std::string& word) {
  if (path.empty()) return text;
  for (std::size_t at = text.find(path); at != std::string::npos; at = text.find(path, at + word.size()))
    text.replace(at, path.size(), word);
  return text;
}

LibraryMesh run_mesh(const fs::path& file, int position, const LibraryOptions& o,
                     const fs::path& work) {
  LibraryMesh m;
  m.position = position;
  m.file = file.filename().string();
  m.views = o.case_options.views;
  m.size = o.case_options.size;
  MeshVerdict v = mesh_verdict(file, o.max_triangles);
  m.triangles = static_cast<long long>(v.report.triangles);
  m.vertices = static_cast<long long>(v.report.vertices);
  m.notes = v.notes;
  if (!v.usable) {
    m.status = "skipped";
    m.reason = v.reason;
    return m;
  }
  const fs::path dir = work / std::to_string(position);
  try {
    auto_case(v.mesh, file.stem().string(), dir, o.case_options);
    v.mesh = Mesh();
    // The one place the library takes its accuracy from: lfm eval (studies/eval.h) on the
    // derived case, with the pipeline's defaults but the library's size classes, its settings,
    // no captured cameras or seams; a new column of eval's becomes a column here and in
    // library_report.cpp's tables.
    EvalOptions eo;
    eo.methods.clear();
    eo.ranks.clear();
    for (const LibrarySetting& s : o.settings) eo.settings.emplace_back(s.method, s.rank);
    eo.sizes = library_size_classes();
    eo.captured = 0;
    eo.seams = false;
    eo.crease_angle_deg = o.crease_angle_deg;
    eo.ring_share = o.ring_share;
    eo.footprint_visibility = true;  // sub-sample triangles (ref/studies/LIBRARY.md)
    eo.threads = o.threads;
    std::size_t next = 0;
    eo.on_bundle = [&](const Bundle& b, const StageTimes& t) {
      LibraryRun run;
      run.method = o.settings[next].method;
      run.rank = o.settings[next].rank;
      ++next;
      run.factor_s = t.factor_s;
      run.tile_s = t.tile_s;
      const fs::path bundle_dir = dir / ("bundle-" + run.method + "-" + std::to_string(run.rank));
      const auto t0 = std::chrono::steady_clock::now();
      write_bundle(b, bundle_dir, false, o.threads);
      run.write_s = seconds_since(t0);
      run.bundle_bytes = static_cast<long long>(folder_bytes(bundle_dir));
      fs::remove_all(bundle_dir);
      m.runs.push_back(run);
    };
    eo.after_runs = [&](const EvalContext& cx) {
      m.adaptive = library_adaptive_ladder_run(cx, dir / "adaptive", o.threads);
      m.view_maps = view_maps_text(cx.lf.diag);
      m.views_per_map_mean = cx.lf.diag.views_per_map_mean;
      m.views_per_map_min = cx.lf.diag.views_per_map_min;
    };
    const EvalReport rep = evaluate_case((dir / "case.json").string(), eo);
    m.capture_s = rep.times.capture_s;
    m.load_s = rep.times.load_s;
    m.visibility_s = rep.times.visibility_s;
    m.resample_s = rep.times.resample_s;
    m.texels = rep.texels;
    m.triangles_unseen = rep.triangles_unseen;
    m.ring_vertices_added = static_cast<long long>(rep.ring_split.vertices_added);
    m.unseen_pixels = rep.unseen_pixels;
    m.photographs = rep.photographs.db;
    m.ceiling = rep.ceiling.db;
    m.ceiling_unseen_db = rep.ceiling_unseen_db;
    if (m.runs.size() != rep.runs.size())
      throw std::logic_error("library: " + std::to_string(rep.runs.size()) + " runs scored, " +
                             std::to_string(m.runs.size()) + " bundles written");
    for (std::size_t i = 0; i < rep.runs.size(); ++i) {
      const EvalRun& e = rep.runs[i];
      LibraryRun& run = m.runs[i];
      run.psnr_db = e.psnr_db;
      run.like = e.like.db;
      run.unseen_db = e.unseen_db;
      run.factor_interior_db = e.float_like[Region::interior];
      run.atlas8_interior_db = e.atlas8_like[Region::interior];
      run.factor_rel_error = e.factor_rel_error;
      run.term_passes = e.term_passes;
      run.fragments_per_frame = e.fragments_per_frame;
      const std::vector<BudgetRow> budget = eval_budget(rep, e, "exact");
      const BudgetRow& worst = costliest_stage(budget);
      run.costliest = worst.stage;
      run.costliest_db = worst.cost_db[static_cast<int>(Region::interior)];
    }
    m.status = "ok";
  } catch (const std::bad_alloc&) {
    m.status = "failed";
    m.reason = "out of memory: use a smaller --size or --views, or a lower --max-triangles";
  } catch (const std::exception& e) {
    m.status = "failed";
    m.reason = without(e.what(), work.string(), "WORK");
  }
  m.runs.resize(m.status == "ok" ? m.runs.size() : 0);
  std::error_code ec;
  fs::remove_all(dir, ec);
  return m;
}

// The first `n` bytes of a file ("" when it cannot be read).
std::string file_head(const fs::path& p, std::size_t n) {
  std::ifstream in(p, std::ios::binary);
  std::string head(n, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return head;
}

bool is_mesh_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return ext == ".obj" || ext == ".off" || ext == ".ply" || ext == ".stl";
}

}  // namespace

const OutputFolderRule& library_folder_rule() {
  // lfm library writes its own files into OUT and leaves every other file there untouched (a
  // mesh list beside the tables, Slurm's shards/ and logs/), so a folder may be written into
  // unless one of the files it would replace is not one lfm library wrote: recognised by the
  // beginning each of them has.
  static const OutputFolderRule rule{"an lfm library folder", [](const fs::path& dir) -> std::string {
    const std::pair<const char*, const char*> ours[] = {
        {"results.json", "\"format\": \"lfm-library "}, {"library.csv", "mesh,status,"},
        {"library.md", "# lfm library"},                 {"times.csv", "mesh,triangles,views,"},
        {"times.md", "# lfm library"},                   {"accuracy.svg", "lfm library"},
        {"bytes.svg", "lfm library"},                    {"times.svg", "lfm library"}};
    for (const auto& [name, mark] : ours) {
      const fs::path f = dir / name;
      std::error_code ec;
      if (!fs::exists(f, ec)) continue;
      if (!fs::is_regular_file(f, ec)) return std::string("its ") + name + " is not a file";
      if (file_head(f, 4096).find(mark) == std::string::npos)
        return std::string("it holds a ") + name + " that lfm library did not write";
    }
    return "";
  }};
  return rule;
}

std::vector<std::string> library_mesh_files(const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw std::runtime_error(folder.string() + ": not a folder (--meshes names a folder of OBJ, "
                             "OFF, PLY or STL meshes)");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && is_mesh_file(e.path())) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  if (names.empty())
    throw std::runtime_error(folder.string() + ": no mesh file (*.obj, *.off, *.ply, *.stl) in the folder");
  return names;
}

LibraryResult run_library(const LibraryOptions& o) {
  if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
    throw std::invalid_argument("--shard: expected i/n with 0 <= i < n");
  LibraryResult r;
  r.meshes = library_mesh_files(o.meshes);
  if (o.count > 0 && static_cast<std::size_t>(o.count) < r.meshes.size()) r.meshes.resize(o.count);
  r.views = o.case_options.views;
  r.size = o.case_options.size;
  r.crease_angle_deg = o.crease_angle_deg;
  r.ring_share = o.ring_share;
  r.material = auto_case_material(o.case_options);
  r.max_triangles = o.max_triangles;
  r.settings = o.settings;
  r.shard = o.shard;
  r.shards = o.shards;
  std::vector<int> mine;
  for (int p = 0; p < static_cast<int>(r.meshes.size()); ++p)
    if (p % o.shards == o.shard) mine.push_back(p);

  // The per-process work folder (TMPDIR/lfm-library-PID), removed when the run ends however it
  // ends: by a return, an exception, or SIGINT/SIGTERM (registered for the interrupt cleanup).
  const ScratchFolder scratch("lfm-library");
  const fs::path& work = scratch.path();
  if (!o.case_options.material_file.empty()) {
    // A bad --material fails here, naming its file, rather than on every mesh.
    Mesh tetra;
    tetra.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    auto_case(tetra, "material-check", work / "material-check", o.case_options);
  }
  // The output rule (raster/atomic_file.h), before any mesh: a folder holding files of the
  // library's names that it did not write is refused; the check locks OUT, so a second run
  // into the same --out refuses too.
  check_output_folder(o.out, library_folder_rule());
  CreatedFolder created_out(o.out);
  fs::create_directories(o.out);
  lock_output_folder(o.out);
  Progress progress("library", static_cast<long>(mine.size()), "meshes", o.progress);
  for (int p : mine) {
    r.results.push_back(run_mesh(o.meshes / r.meshes[p], p, o, work));
    // After every mesh, so that a long run can be followed and a stopped one shows its part.
    write_file_atomic(o.out / "results.json", lfm::json_text(library_result_json(r), 1) + "\n");
    progress.add();
  }
  write_library_outputs(r, o.out);
  created_out.keep();
  return r;
}

LibraryResult merge_library(const std::vector<fs::path>& dirs, const fs::path& out) {
  if (dirs.empty()) throw std::invalid_argument("merge: no shard folder given");
  LibraryResult merged;
  std::map<int, std::string> shard_dir;  // shard index -> the folder it came from
  std::map<int, std::string> mesh_dir;   // position -> the folder it came from
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const fs::path file = dirs[i] / "results.json";
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(read_file(file));
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(file.string() + ": not JSON (" + e.what() + "); rerun that shard");
    }
    LibraryResult r = library_result_from_json(j, file.string());
    if (i == 0) {
      merged = r;
      merged.results.clear();
    } else if (library_run_identity(r) != library_run_identity(merged)) {
      throw std::runtime_error(file.string() + ": another library run than " +
                               (dirs[0] / "results.json").string() +
                               " (mesh list, views, size, crease angle, material, settings or shard count "
                               "differ); merge the shards of one run");
    }
    if (!shard_dir.emplace(r.shard, dirs[i].string()).second)
      throw std::runtime_error(dirs[i].string() + ": shard " + std::to_string(r.shard) + "/" +
                               std::to_string(r.shards) + " again (also in " + shard_dir[r.shard] +
                               "); give each shard once");
    for (LibraryMesh& m : r.results) {
      if (m.position < 0 || m.position >= static_cast<int>(merged.meshes.size()) ||
          m.file != merged.meshes[m.position])
        throw std::runtime_error(file.string() + ": result for '" + m.file + "' at position " +
                                 std::to_string(m.position) + " is not in the mesh list");
      if (!mesh_dir.emplace(m.position, dirs[i].string()).second)
        throw std::runtime_error(file.string() + ": '" + m.file + "' again (also in " +
                                 mesh_dir[m.position] + "); give each shard once");
      merged.results.push_back(std::move(m));
    }
  }
  for (int s = 0; s < merged.shards; ++s)
    if (!shard_dir.count(s))
      throw std::runtime_error("merge: shard " + std::to_string(s) + "/" + std::to_string(merged.shards) +
                               " is missing; run it (lfm library ... --shard " + std::to_string(s) +
                               "/" + std::to_string(merged.shards) + ") and give its folder");
  for (int p = 0; p < static_cast<int>(merged.meshes.size()); ++p)
    if (!mesh_dir.count(p))
      throw std::runtime_error("merge: no result for " + merged.meshes[p] + " (position " +
                               std::to_string(p) + "): its shard stopped early; rerun it");
  std::sort(merged.results.begin(), merged.results.end(),
            [](const LibraryMesh& a, const LibraryMesh& b) { return a.position < b.position; });
  merged.shard = 0;
  merged.shards = 1;
  check_output_folder(out, library_folder_rule());
  CreatedFolder created_out(out);
  fs::create_directories(out);
  write_library_outputs(merged, out);
  created_out.keep();
  return merged;
}

}  // namespace lfm
