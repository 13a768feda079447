// Escaping at the writer (ref/base/escape.h; issue 30, finding 11): the one CSV-field
// escaper and the one Markdown-cell escaper, the library report that uses them on hostile
// mesh names, and the committed reports of cases/ that must keep their bytes.
#include "ref/base/files.h"
#include "ref/base/escape.h"
#include "ref/scene/auto_case.h"
#include "ref/studies/library.h"
#include "ref/studies/sweep.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = LFM_SOURCE_DIR;
const std::string kExe = LFM_EXE;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  for (std::size_t nl; (nl = text.find('\n', pos)) != std::string::npos; pos = nl + 1)
    out.push_back(text.substr(pos, nl - pos));
  return out;
}

}  // namespace

TEST_CASE("csv_field: ordinary text unchanged, RFC 4180 quoting, formula prefixes guarded (OWASP)") {
  for (const char* plain : {"cube.obj", "ok", "open: 3 boundary edges", "8-16-32-64", "svd factors", "", "a b"})
    CHECK(lfm::csv_field(plain) == plain);
  CHECK(lfm::csv_field("a,b") == "\"a,b\"");
  CHECK(lfm::csv_field("say \"hi\"") == "\"say \"\"hi\"\"\"");
  CHECK(lfm::csv_field("two\nlines") == "\"two\nlines\"");
  CHECK(lfm::csv_field("=HYPERLINK(\"http://x\",\"y\")") == "\"'=HYPERLINK(\"\"http://x\"\",\"\"y\"\")\"");
  for (const char* formula : {"=1+1", "+1", "-1", "@SUM(A1)", "\tx", "\rx", "'quoted"})
    CHECK(lfm::csv_field(formula) == "\"'" + std::string(formula) + "\"");
  CHECK(lfm::csv_field("a=b") == "a=b");  // only the first character starts a formula
  // split_csv_fields reads back exactly what csv_field wrote, guard dropped.
  const std::vector<std::string> values = {"cube.obj", "a,b", "say \"hi\"", "=HYPERLINK(\"x\")", "-1", "'q",
                                           "", "x'", "@", "\"", "=", "'"};
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) line += (i ? "," : "") + lfm::csv_field(values[i]);
  CHECK(lfm::split_csv_fields(line) == values);
  CHECK(lfm::split_csv_fields("a,,b\r") == std::vector<std::string>{"a", "", "b"});
}

TEST_CASE("markdown_cell: a name cannot end the cell or the row, or become HTML") {
  CHECK(lfm::markdown_cell("cube.obj") == "cube.obj");
  CHECK(lfm::markdown_cell("open: 3 boundary edges; 2 parts") == "open: 3 boundary edges; 2 parts");
  CHECK(lfm::markdown_cell("a|b") == "a\\|b");
  CHECK(lfm::markdown_cell("a\\|b") == "a\\\\\\|b");  // the backslash cannot unescape the pipe
  CHECK(lfm::markdown_cell("row\nbreak\r") == "row break ");
  CHECK(lfm::markdown_cell("<img src=x onerror=alert(1)>") == "&lt;img src=x onerror=alert(1)&gt;");
  CHECK(lfm::markdown_cell("R&D") == "R&amp;D");
}

TEST_CASE("library.md and library.csv escape hostile mesh names at the writer") {
  lfm::LibraryResult r;
  r.views = 12;
  r.size = 48;
  r.settings = {{"svd", 2}};
  r.material = nlohmann::json::parse(lfm::kAutoMaterialJson).dump();
  const std::vector<std::string> names = {"<img src=x onerror=alert(1)>.obj", "two\nlines.obj",
                                          "=HYPERLINK(\"http://evil\",\"click\").obj", "pipe|name.obj"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    lfm::LibraryMesh m;
    m.position = static_cast<int>(i);
    m.file = names[i];
    m.status = i % 2 ? "skipped" : "ok";
    m.reason = i % 2 ? "open: " + names[i] : "";
    m.triangles = 12;
    m.vertices = 8;
    m.views = 12;
    m.size = 48;
    m.texels = 100;
    if (m.status == "ok") {
      lfm::LibraryRun run;
      run.method = "svd";
      run.rank = 2;
      run.psnr_db = 30.0;
      run.factor_rel_error = 0.01;
      run.term_passes = 6;
      run.bundle_bytes = 1000;
      run.factor_s = run.tile_s = run.write_s = 0.1;
      m.runs.push_back(run);
    }
    r.results.push_back(m);
    r.meshes.push_back(names[i]);
  }
  TempDir dir("escape_library");
  lfm::write_library_outputs(r, dir.path);
  for (const char* md : {"library.md", "times.md"}) {
    const std::string text = slurp(dir.path / md);
    INFO(md << ":\n" << text);
    CHECK_FALSE(contains(text, "<img"));
    CHECK(contains(text, "&lt;img src=x onerror=alert(1)&gt;.obj"));
    // Every row of a table has as many cells as its header: no name split a row or a cell.
    std::size_t header_pipes = 0;
    for (const std::string& l : lines(text)) {
      if (l.empty() || l[0] != '|') {
        header_pipes = 0;
        continue;
      }
      std::size_t pipes = 0;
      for (std::size_t i = 0; i < l.size(); ++i) pipes += l[i] == '|' && (i == 0 || l[i - 1] != '\\');
      if (header_pipes == 0) header_pipes = pipes;
      CHECK_MESSAGE(pipes == header_pipes, l);
    }
  }
  const std::string csv = slurp(dir.path / "library.csv");
  INFO(csv);
  CHECK(contains(csv, "\"'=HYPERLINK(\"\"http://evil\"\",\"\"click\"\").obj\",ok,"));
  CHECK(contains(csv, "\"two\nlines.obj\",skipped,\"open: two\nlines.obj\""));
  CHECK_FALSE(contains(csv, "\n=HYPERLINK"));
  CHECK(contains(slurp(dir.path / "times.csv"), "\"'=HYPERLINK("));
}

// The committed outputs keep their bytes: library merge of cases/library's results.json
// writes the committed tables again, and sweep.csv read and written again is the same text.
TEST_CASE("the committed library tables and sweep.csv files keep their bytes through the escapers") {
  TempDir dir("escape_committed");
  const fs::path lib = fs::path(kSource) / "cases/library";
  const lfm::LibraryResult r =
      lfm::library_result_from_json(nlohmann::json::parse(lfm::read_file(lib / "results.json")), "results.json");
  lfm::write_library_outputs(r, dir.path);
  for (const char* f : {"library.csv", "library.md", "times.csv", "times.md"}) {
    INFO(f);
    CHECK(slurp(dir.path / f) == slurp(lib / f));
  }
  // The committed sweep.csv files predate the view_interp column (read as delaunay) and the
  // compression columns (read as uncompressed, bytes unknown, the manifest counted in full):
  // written again they are the same bytes with view_interp put in after view_res and the
  // compression columns at the end, nothing quoted.
  for (const char* c : {"bunny", "bunny-60"}) {
    const fs::path csv = fs::path(kSource) / "cases/sweep" / c / "sweep.csv";
    INFO(csv);
    std::string expected;
    bool header = true;
    for (const std::string& l : lines(slurp(csv))) {
      std::size_t at = 0;
      for (int k = 0; k < 5; ++k) at = l.find(',', at) + 1;  // after method,...,view_res,
      expected += l.substr(0, at) + (header ? "view_interp," : "delaunay,") + l.substr(at) +
                  (header ? ",compression,gpu_bytes,light_field_bytes,photo_bytes,compress_s,manifest" : ",none,,,,0,full") +
                  "\n";
      header = false;
    }
    CHECK(lfm::sweep_csv(lfm::read_sweep_csv(csv)) == expected);
  }
}
