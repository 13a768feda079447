// Measured figures in the documentation come from commands, and the copy in the documentation
// is the output of a fresh run. A documentation file marks such a copy with an HTML comment
// naming the command, followed by a fenced block holding its standard output verbatim:
//
//   <!-- output of: build/lfm eval cases/cube.json --methods svd --ranks 1 --no-seams -->
//   ```
//   ...what that command prints...
//   ```
//
// `<!-- output of, exit status N: CMD -->` expects status N instead of 0 (a check that fails
// on purpose, such as a seeded fault). CMD is run by sh in the source folder with $TMP a fresh
// empty folder (its path reads `$TMP` in the output) and `build/lfm` the lfm under test; its
// stderr is not compared. The commands are the small cases' (seconds each): a figure measured on
// the bunny is shown with its command outside such a block. After a change that moves a figure,
// LFM_UPDATE_DOCS=1 rewrites every block with the fresh output (then review the diff, as for
// golden images); without it, a block that differs fails here.
#include <doctest/doctest.h>

#include "temp_dir.h"

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = LFM_SOURCE_DIR;

struct OutputBlock {
  fs::path file;
  int marker_line = 0;            // 1-based line of the marker
  std::string command;
  int expected_status = 0;
  std::size_t begin = 0, end = 0;  // byte range of the block's content (between the fences)
  std::string text;               // that content
};

// Every documentation file of the repository: *.md outside build folders, out/ and .git/.
std::vector<fs::path> documentation_files() {
  std::vector<fs::path> out;
  for (auto it = fs::recursive_directory_iterator(kRoot); it != fs::recursive_directory_iterator(); ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && it.depth() == 0 && (name.rfind("build", 0) == 0 || name == "out" || name[0] == '.')) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && it->path().extension() == ".md") out.push_back(it->path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<OutputBlock> output_blocks(const fs::path& file, const std::string& text) {
  static const std::regex marker(R"(^<!-- output of(?:, exit status (\d+))?: (.*) -->$)");
  std::vector<OutputBlock> out;
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string& line) {
    if (pos >= text.size()) return false;
    const std::size_t nl = text.find('\n', pos);
    line = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
    pos = nl == std::string::npos ? text.size() : nl + 1;
    ++line_no;
    return true;
  };
  std::string line;
  std::smatch m;
  while (next_line(line)) {
    if (!std::regex_match(line, m, marker)) continue;
    OutputBlock b;
    b.file = file;
    b.marker_line = line_no;
    b.expected_status = m[1].matched ? std::stoi(m[1]) : 0;
    b.command = m[2];
    std::string fence;
    REQUIRE_MESSAGE(next_line(fence), file.string() << ":" << b.marker_line << ": marker at the end of the file");
    REQUIRE_MESSAGE(fence.rfind("```", 0) == 0,
                    file.string() << ":" << b.marker_line << ": the line after an output marker must open a ``` block");
    b.begin = pos;
    bool closed = false;
    while (next_line(line)) {
      if (line.rfind("```", 0) == 0) {
        closed = true;
        break;
      }
      b.end = pos;
    }
    REQUIRE_MESSAGE(closed, file.string() << ":" << b.marker_line << ": output block not closed");
    if (b.end < b.begin) b.end = b.begin;
    b.text = text.substr(b.begin, b.end - b.begin);
    out.push_back(std::move(b));
  }
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs the block's command; returns its stdout with the temporary folder's path as `$TMP`.
std::string run_block(const OutputBlock& b, int& status) {
  TempDir tmp("doc_output");
  // `build/lfm` at the start of a command (of a pipeline, a list or a subshell) is the lfm
  // under test, wherever it was built.
  const std::string command = std::regex_replace(b.command, std::regex(R"((^|[\s;&|(])build/lfm\b)"),
                                                 "$1" + std::string(LFM_EXE));
  const std::string line = "cd " + shell_quote(kRoot.string()) + " && TMP=" + shell_quote(tmp.path.string()) +
                           " sh -c " + shell_quote(command) + " 2>/dev/null";
  std::string out;
  FILE* p = ::popen(line.c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = ::pclose(p);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  const std::string t = tmp.path.string();
  for (std::size_t at; (at = out.find(t)) != std::string::npos;) out.replace(at, t.size(), "$TMP");
  return out;
}

}  // namespace

TEST_CASE("every output block of the documentation is what its command prints now") {
  const bool update = std::getenv("LFM_UPDATE_DOCS") != nullptr;
  int blocks = 0;
  for (const fs::path& file : documentation_files()) {
    std::string text = slurp(file);
    std::vector<OutputBlock> found = output_blocks(file, text);
    // Replace from the last block so earlier byte ranges stay valid.
    bool changed = false;
    for (auto it = found.rbegin(); it != found.rend(); ++it) {
      ++blocks;
      int status = -1;
      const std::string fresh = run_block(*it, status);
      const std::string where = fs::relative(file, kRoot).string() + ":" + std::to_string(it->marker_line);
      INFO(where << ": " << it->command);
      CHECK(status == it->expected_status);
      if (update && fresh != it->text) {
        text.replace(it->begin, it->end - it->begin, fresh);
        changed = true;
        MESSAGE(where << ": rewritten with the fresh output");
      } else {
        CHECK_MESSAGE(fresh == it->text, where << ": the documentation shows other output than the command prints now"
                                               << " (LFM_UPDATE_DOCS=1 rewrites it):\n--- documentation\n"
                                               << it->text << "--- fresh\n" << fresh);
      }
    }
    if (changed) {
      const fs::path tmp = file.string() + ".tmp";
      std::ofstream(tmp, std::ios::binary) << text;
      fs::rename(tmp, file);
    }
  }
  // The documentation shows the small cases' figures this way; none found means the markers
  // were lost, not that every figure is right.
  CHECK(blocks >= 3);
}

TEST_CASE("output markers are recognised, a wrong copy is told apart from a right one") {
  TempDir dir("doc_marker");
  const fs::path md = dir.path / "x.md";
  const std::string text =
      "intro\n<!-- output of: printf 'a\\nb\\n' -->\n```\na\nb\n```\n"
      "<!-- output of, exit status 1: echo no; exit 1 -->\n```\nyes\n```\n";
  const std::vector<OutputBlock> b = output_blocks(md, text);
  REQUIRE(b.size() == 2);
  CHECK(b[0].marker_line == 2);
  CHECK(b[0].text == "a\nb\n");
  CHECK(b[1].expected_status == 1);
  int status = -1;
  CHECK(run_block(b[0], status) == b[0].text);
  CHECK(status == 0);
  CHECK(run_block(b[1], status) != b[1].text);  // "no" against the copy "yes"
  CHECK(status == 1);
}
