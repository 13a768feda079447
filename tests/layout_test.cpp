// The house rules of the source tree (README.md "Architecture"), checked on the files themselves
// so that a change that breaks them fails CI instead of a reader's patience:
//  - shipped code (ref/, raster/) never includes a file under tests/, and no CMake file outside
//    tests/ names tests/;
//  - raster/ includes nothing from ref/ (any renderer's test suite can link it alone);
//  - ref/'s folders depend only on the folders before them: the pipeline's phases, then the
//    products built on them (explain, studies, golden, conform: the order of
//    ref/CMakeLists.txt LFM_REF_PHASES), then bench/, gl/ and cli/ on top;
//  - ref/ holds exactly those folders, each with its README;
//  - no include cycle between files (a file's header and source count as one unit);
//  - no source file in ref/ or raster/ over kMaxSourceLines lines;
//  - the top level holds only what the project was specified with.
// (The paths, commands and links of the documentation are tests/readme_commands_test.cpp's.)
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// Longest source file allowed in ref/ and raster/ (issue 10): a stage that needs more is
// doing two things.
constexpr int kMaxSourceLines = 700;

// ref/'s phases in data-flow order (ref/CMakeLists.txt), then the folders built on all of them.
const std::vector<std::string> kLayers = {
    "base",     "scene",   "scanner", "resampling", "factorization", "bundle", "render", "compare",
    "pipeline", "explain", "studies", "golden",     "conform",       "bench",  "gl",     "fuzz",
    "cli"};

const fs::path kRoot = LFM_SOURCE_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool is_source(const fs::path& p) { return p.extension() == ".h" || p.extension() == ".cpp"; }

// Every .h/.cpp under ref/ and raster/, relative to the root ("ref/scene/mesh.h").
std::vector<std::string> shipped_sources() {
  std::vector<std::string> out;
  for (const char* top : {"ref", "raster"})
    for (const auto& e : fs::recursive_directory_iterator(kRoot / top))
      if (e.is_regular_file() && is_source(e.path()))
        out.push_back(fs::relative(e.path(), kRoot).generic_string());
  std::sort(out.begin(), out.end());
  return out;
}

// The project includes of a file: #include "x/y.h" lines.
std::vector<std::string> project_includes(const std::string& file) {
  static const std::regex include_re(R"re(^\s*#\s*include\s+"([^"]+)")re");
  std::vector<std::string> out;
  std::istringstream in(read_text(kRoot / file));
  std::string line;
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_search(line, m, include_re)) out.push_back(m[1]);
  return out;
}

std::string unit_of(const std::string& file) { return fs::path(file).replace_extension().generic_string(); }

// "ref/scene/mesh.h" -> "scene"; raster files -> "raster".
std::string layer_of(const std::string& file) {
  if (file.rfind("raster/", 0) == 0) return "raster";
  const auto a = file.find('/'), b = file.find('/', a + 1);
  return b == std::string::npos ? "" : file.substr(a + 1, b - a - 1);
}

int layer_rank(const std::string& layer) {
  if (layer == "raster") return -1;
  const auto it = std::find(kLayers.begin(), kLayers.end(), layer);
  return it == kLayers.end() ? 1000 : static_cast<int>(it - kLayers.begin());
}

}  // namespace

TEST_CASE("shipped code never reaches into tests/, and raster/ never into ref/") {
  for (const std::string& f : shipped_sources())
    for (const std::string& inc : project_includes(f)) {
      INFO(f << " includes " << inc);
      CHECK(inc.rfind("tests/", 0) != 0);
      if (f.rfind("raster/", 0) == 0) CHECK(inc.rfind("raster/", 0) == 0);
    }
  for (const auto& e : fs::recursive_directory_iterator(kRoot))
    if (e.path().filename() == "CMakeLists.txt") {
      const std::string rel = fs::relative(e.path(), kRoot).generic_string();
      if (rel.rfind("tests/", 0) == 0 || rel.rfind("build", 0) == 0) continue;
      // Comments may name tests/; commands may not.
      std::string text = std::regex_replace(read_text(e.path()), std::regex("#[^\n]*"), "");
      // add_subdirectory(tests) at the top level is how ctest finds the suite.
      text = std::regex_replace(text, std::regex(R"(add_subdirectory\(tests\))"), "");
      INFO(rel << " names tests/");
      CHECK(text.find("tests/") == std::string::npos);
      CHECK(std::regex_search(text, std::regex(R"(\btests\b\s*/)")) == false);
    }
}

TEST_CASE("ref/ phases depend only on earlier phases") {
  for (const std::string& f : shipped_sources()) {
    const std::string from = layer_of(f);
    if (from == "raster") continue;
    REQUIRE_MESSAGE(layer_rank(from) < 1000, f << " is in no known phase folder of ref/");
    for (const std::string& inc : project_includes(f)) {
      const std::string to = layer_of(inc);
      if (to == from) continue;
      INFO(f << " (" << from << ") includes " << inc << " (" << to << ")");
      CHECK(layer_rank(to) < layer_rank(from));
    }
  }
}

TEST_CASE("no include cycle between files") {
  // Unit graph: a.h and a.cpp are one unit; an edge for every include of another unit.
  std::map<std::string, std::set<std::string>> edges;
  const std::vector<std::string> files = shipped_sources();
  const std::set<std::string> known(files.begin(), files.end());
  for (const std::string& f : files)
    for (const std::string& inc : project_includes(f))
      if (known.count(inc) && unit_of(inc) != unit_of(f)) edges[unit_of(f)].insert(unit_of(inc));
  std::map<std::string, int> state;  // 0 new, 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::string cycle;
  std::function<void(const std::string&)> visit = [&](const std::string& u) {
    state[u] = 1;
    stack.push_back(u);
    for (const std::string& v : edges[u]) {
      if (!cycle.empty()) break;
      if (state[v] == 1) {
        for (auto it = std::find(stack.begin(), stack.end(), v); it != stack.end(); ++it) cycle += *it + " -> ";
        cycle += v;
      } else if (state[v] == 0) {
        visit(v);
      }
    }
    stack.pop_back();
    state[u] = 2;
  };
  for (const auto& [u, _] : edges)
    if (state[u] == 0 && cycle.empty()) visit(u);
  INFO("cycle: " << cycle);
  CHECK(cycle.empty());
}

TEST_CASE("no source file in ref/ or raster/ is longer than the limit") {
  for (const std::string& f : shipped_sources()) {
    const std::string text = read_text(kRoot / f);
    const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    INFO(f << ": " << lines << " lines");
    CHECK(lines <= kMaxSourceLines);
  }
}

TEST_CASE("ref/ holds exactly its layers, each folder with its README") {
  // A folder of ref/ that is no layer would escape the layering check above; a layer without
  // a README leaves its reader with the code alone.
  std::set<std::string> folders;
  for (const auto& e : fs::directory_iterator(kRoot / "ref"))
    if (e.is_directory()) folders.insert(e.path().filename().string());
  const std::set<std::string> layers(kLayers.begin(), kLayers.end());
  CHECK(folders == layers);
  for (const std::string& layer : kLayers) {
    INFO("ref/" << layer << "/README.md");
    CHECK(fs::is_regular_file(kRoot / "ref" / layer / "README.md"));
  }
  CHECK(fs::is_regular_file(kRoot / "raster" / "README.md"));
}

TEST_CASE("the top level holds only what the project was specified with") {
  const std::set<std::string> allowed = {"CMakeLists.txt", "README.md", "build.sh", "ref",
                                         "raster",         "cases",     "golden",   "tests"};
  for (const auto& e : fs::directory_iterator(kRoot)) {
    const std::string name = e.path().filename().string();
    // Dotfiles and .ci/ are allowed; build folders and the demo's out/ are ignored outputs.
    if (name[0] == '.' || name.rfind("build", 0) == 0 || name == "out") continue;
    INFO("top-level entry " << name);
    CHECK(allowed.count(name) == 1);
  }
}

// No ';' in a name: CMake splits the name there and ctest then runs a filter that matches
// nothing, reporting a pass. No unbalanced '[' either (see below).
TEST_CASE("every test case name survives ctest: no semicolon in it") {
  // TEST_CASE( followed by one or more adjacent string literals.
  const std::regex test_case(R"re(TEST_CASE\(((?:\s*"(?:[^"\\]|\\.)*")+))re");
  const std::regex literal(R"re("((?:[^"\\]|\\.)*)")re");
  int names = 0;
  for (const auto& e : fs::directory_iterator(kRoot / "tests")) {
    if (!e.is_regular_file() || e.path().extension() != ".cpp") continue;
    const std::string text = read_text(e.path());
    for (auto m = std::sregex_iterator(text.begin(), text.end(), test_case); m != std::sregex_iterator(); ++m) {
      const std::string lits = (*m)[1].str();
      std::string name;
      for (auto l = std::sregex_iterator(lits.begin(), lits.end(), literal); l != std::sregex_iterator(); ++l)
        name += (*l)[1].str();
      ++names;
      CAPTURE(e.path().filename().string());
      CAPTURE(name);
      CHECK(name.find(';') == std::string::npos);
      // CMake's lists do not split inside square brackets: an unbalanced '[' in one name
      // swallows every later test of the file into one broken add_test.
      CHECK(std::count(name.begin(), name.end(), '[') == std::count(name.begin(), name.end(), ']'));
      CHECK(!name.empty());
    }
  }
  CHECK(names > 100);
}
