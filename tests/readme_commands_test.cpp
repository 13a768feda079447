// Every documentation file of the repository (every *.md outside the build folders and out/)
// is checked against the tree and the program it describes, so that a renamed command, option
// or file fails here instead of in a reader's first hour:
//  - every `lfm` command line it shows (code blocks, indented code, backticked spans) names a
//    command that exists, and every --option it uses is one that command's --help lists;
//  - every repository path it names in backticks (ref/, raster/, tests/, cases/, golden/,
//    .ci/) exists, and every relative markdown link resolves;
//  - every documentation file is reachable from README.md through links and backticked paths,
//    followed transitively (a page nobody links to is a page nobody reads);
//  - no documentation file describes a past state: history belongs in the git log.
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = LFM_SOURCE_DIR;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// stdout and stderr of a shell command, and its exit status.
std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = ::pclose(p);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

// The documentation files, relative to the root ("ref/scene/README.md"). Skipped as
// layout_test skips them: dot folders, build folders and the demo's out/ (outputs, not docs).
std::vector<std::string> doc_files() {
  std::vector<std::string> out;
  for (auto it = fs::recursive_directory_iterator(kRoot); it != fs::recursive_directory_iterator(); ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory()) {
      const bool top = it.depth() == 0;
      if (name[0] == '.' || (top && (name.rfind("build", 0) == 0 || name == "out")))
        it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && it->path().extension() == ".md")
      out.push_back(fs::relative(it->path(), kRoot).generic_string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A documentation file split the way a markdown reader sees it.
struct Doc {
  std::string path;                   // relative to the root
  std::vector<std::string> commands;  // lfm command lines: what follows `lfm `
  std::vector<std::string> spans;     // backticked spans of the prose, newlines as spaces
  std::vector<std::string> links;     // targets of [text](target) and ![alt](target)
};

Doc parse_doc(const std::string& path) {
  Doc d;
  d.path = path;
  static const std::regex command_line(R"(^\s*(\./)?(build/)?lfm\s+(.*)$)");
  static const std::regex indented_command(R"(^ {4,}(\./)?(build/)?lfm\s+(.*)$)");
  static const std::regex command_span(R"(^(\./)?(build/)?lfm\s+(.*)$)");
  static const std::regex span_re("`([^`]+)`");
  static const std::regex link_re(R"(\]\(([^)\s]+)\))");
  std::istringstream in(read_text(kRoot / path));
  std::string line, prose;
  bool code = false;
  std::smatch m;
  while (std::getline(in, line)) {
    const std::string trimmed = line.substr(std::min(line.size(), line.find_first_not_of(' ')));
    if (trimmed.rfind("```", 0) == 0) {
      code = !code;
      continue;
    }
    if (code) {
      const std::string l = line.substr(0, line.find('#'));  // shell comments
      if (std::regex_match(l, m, command_line)) d.commands.push_back(m[3]);
      continue;
    }
    const std::string uncommented = line.substr(0, line.find('#'));
    if (std::regex_match(uncommented, m, indented_command)) {
      d.commands.push_back(m[3]);
      continue;
    }
    prose += line + "\n";
  }
  for (auto it = std::sregex_iterator(prose.begin(), prose.end(), span_re); it != std::sregex_iterator(); ++it) {
    std::string s = (*it)[1];
    std::replace(s.begin(), s.end(), '\n', ' ');
    d.spans.push_back(s);
    if (std::regex_match(s, m, command_span)) d.commands.push_back(m[3]);
  }
  // Links outside code spans: `T_t[slot s](k)` is a formula, not a link.
  const std::string text = std::regex_replace(prose, span_re, "");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), link_re); it != std::sregex_iterator(); ++it)
    d.links.push_back((*it)[1]);
  return d;
}

const std::vector<Doc>& docs() {
  static const std::vector<Doc> all = [] {
    std::vector<Doc> v;
    for (const std::string& p : doc_files()) v.push_back(parse_doc(p));
    return v;
  }();
  return all;
}

// True when `help` lists `option` as a whole word ("--view" is not "--view-res").
bool lists_option(const std::string& help, const std::string& option) {
  for (std::size_t at = help.find(option); at != std::string::npos; at = help.find(option, at + 1)) {
    const std::size_t end = at + option.size();
    const bool word_end = end == help.size() || !(std::isalnum(static_cast<unsigned char>(help[end])) || help[end] == '-');
    const bool word_start = at == 0 || !(std::isalnum(static_cast<unsigned char>(help[at - 1])) || help[at - 1] == '-');
    if (word_end && word_start) return true;
  }
  return false;
}

// The repository paths a word of a span or command names: "ref/x.{h,cpp}" is two paths; a
// word that starts elsewhere names none. Trailing punctuation and "'s" are not part of it.
std::vector<std::string> repository_paths(std::string w) {
  static const std::regex prefix(R"(^(ref|raster|tests|cases|golden|\.ci)(/|$))");
  while (!w.empty() && std::string("([\"'").find(w.front()) != std::string::npos) w.erase(0, 1);
  if (w.size() > 2 && w.compare(w.size() - 2, 2, "'s") == 0) w.resize(w.size() - 2);
  while (!w.empty() && std::string(".,;:)]\"'").find(w.back()) != std::string::npos) w.pop_back();
  if (!std::regex_search(w, prefix) || w.find_first_of("|<>$=") != std::string::npos) return {};
  if (w.find('/') == std::string::npos) return {};  // "golden" alone is a word, not a path
  const std::size_t brace = w.find('{'), close = w.find('}');
  if (brace != std::string::npos && close != std::string::npos && close > brace) {
    std::vector<std::string> out;
    std::istringstream alts(w.substr(brace + 1, close - brace - 1));
    for (std::string a; std::getline(alts, a, ',');) out.push_back(w.substr(0, brace) + a + w.substr(close + 1));
    return out;
  }
  return {w};
}

// Whether a path of the repository exists; a glob names the folder before it.
bool repository_path_exists(std::string p) {
  if (p.find('*') != std::string::npos) {
    p = p.substr(0, p.find('*'));
    p = p.substr(0, p.rfind('/') + 1);
  }
  if (fs::exists(kRoot / p)) return true;
  // A placeholder segment (CASE, CAMERA, NNNN) names no file; the rest of the path must exist.
  // README.md and the like are files, not placeholders.
  static const std::regex placeholder("/[A-Z][A-Z0-9_]*(/|\\.(?!md\\b)|$)");
  std::smatch m;
  if (std::regex_search(p, m, placeholder)) return fs::exists(kRoot / p.substr(0, m.position(0) + 1));
  return false;
}

// The documentation files a document points at: relative links, and backticked paths ending
// in .md (from the root, else from the document's folder).
std::set<std::string> doc_targets(const Doc& d, const std::set<std::string>& all) {
  std::set<std::string> out;
  const fs::path dir = fs::path(d.path).parent_path();
  auto add = [&](const fs::path& p) {
    const std::string s = p.lexically_normal().generic_string();
    if (all.count(s)) out.insert(s);
  };
  for (std::string l : d.links) {
    l = l.substr(0, l.find('#'));
    if (!l.empty()) add(dir / l);
  }
  std::vector<std::string> texts = d.spans;
  texts.insert(texts.end(), d.commands.begin(), d.commands.end());
  for (const std::string& t : texts)
    for (std::string w : words(t)) {
      while (!w.empty() && std::string(".,;:)]\"'").find(w.back()) != std::string::npos) w.pop_back();
      if (w.size() < 3 || w.compare(w.size() - 3, 3, ".md") != 0) continue;
      add(fs::path(w));
      add(dir / w);
    }
  return out;
}

// Phrases that describe a past state rather than what is true now. Precise on purpose:
// "before any work", "is used to render", "until the last pass" are present tense and pass.
struct HistoryPattern {
  std::regex re;
  const char* why;
};
const std::vector<HistoryPattern>& history_patterns() {
  static const auto icase = std::regex::ECMAScript | std::regex::icase;
  static const std::vector<HistoryPattern> p = {
      {std::regex(R"(\bissues? #?\d+)", icase), "an issue number"},
      {std::regex(R"(\b(19|20)\d\d-\d\d-\d\d\b)", icase), "a date"},
      {std::regex(R"(\b(until|since|before|after) (19|20)\d\d\b)", icase), "a date of a change"},
      {std::regex(R"(\bthe default then\b)", icase), "a past default"},
      {std::regex(R"(\bbefore the (speed|mls|change|fix|factored|rim|exact fused)\b)", icase), "a past version"},
      {std::regex(R"(\b(it|they|this|that|which|who|we|once|previously) used to\b)", icase), "a past habit"},
      {std::regex(R"(\bused to (be|pass|fail|default|give|take)\b)", icase), "a past habit"},
      {std::regex(R"(\b(an|the) earlier (run|rule|version|figure|default|binary|build)\b)", icase), "a past run"},
      {std::regex(R"(\bearlier versions?\b)", icase), "a past version"},
      {std::regex(R"(\bno longer\b)", icase), "a change"},
      {std::regex(R"(\bformerly\b|\bpreviously\b)", icase), "a change"},
      {std::regex(R"(\bcommit [0-9a-f]{7,40}\b)", icase), "a commit"},
      {std::regex(R"(\b(was|were) (fixed|changed|introduced|renamed)\b)", icase), "a change"},
  };
  return p;
}

std::string history_phrase(const std::string& line) {
  for (const HistoryPattern& h : history_patterns()) {
    std::smatch m;
    if (std::regex_search(line, m, h.re)) return m.str(0) + " (" + h.why + ")";
  }
  return {};
}

}  // namespace

TEST_CASE("the documentation files are found: README.md and one README per folder at least") {
  const std::vector<std::string> files = doc_files();
  CHECK(std::count(files.begin(), files.end(), "README.md") == 1);
  CHECK(std::count(files.begin(), files.end(), "raster/README.md") == 1);
  CHECK(std::count(files.begin(), files.end(), "ref/conform/SPEC.md") == 1);
  CHECK(files.size() >= 20);
  for (const std::string& f : files) {
    INFO(f);
    CHECK(f.rfind("build", 0) != 0);
    CHECK(f.rfind("out/", 0) != 0);
  }
}

TEST_CASE("every lfm command a documentation file shows exists and takes the options it is shown with") {
  std::map<std::string, std::string> help_of;  // "bench process" -> its --help text
  auto help = [&](const std::string& path, int& status) -> const std::string& {
    auto it = help_of.find(path);
    if (it == help_of.end()) {
      std::string text = run(std::string(LFM_EXE) + " " + path + " --help", status);
      it = help_of.emplace(path, status == 0 ? text : "").first;
    }
    status = it->second.empty() ? 1 : 0;
    return it->second;
  };
  static const std::regex name_re("^[a-z][a-z0-9-]*$");
  static const std::regex option_re("(--[a-z][a-z0-9-]*)");
  int commands = 0, checked_options = 0;
  for (const Doc& d : docs())
    for (const std::string& c : d.commands) {
      const std::vector<std::string> w = words(c);
      if (w.empty() || !std::regex_match(w[0], name_re)) continue;
      INFO(d.path << ": lfm " << c);
      // The command path: one word, or two for a group ("bench process").
      std::string path = w[0];
      int status = 0;
      std::string text = help(path, status);
      CHECK_MESSAGE(status == 0, "no command 'lfm " << path << "' (its --help fails)");
      if (status != 0) continue;
      if (text.find("SUBCOMMAND") != std::string::npos && w.size() > 1 && std::regex_match(w[1], name_re)) {
        path += " " + w[1];
        text = help(path, status);
        CHECK_MESSAGE(status == 0, "no command 'lfm " << path << "' (its --help fails)");
        if (status != 0) continue;
      }
      // CLI11 prints "Usage: EXE PATH ..." for a known command, the top-level usage otherwise.
      CHECK_MESSAGE(text.find(" " + path + " ") != std::string::npos, "no command 'lfm " << path << "'");
      ++commands;
      for (const std::string& t : w) {
        std::smatch m;
        if (!std::regex_search(t, m, option_re)) continue;
        if (m[1] == "--help" || m[1] == "--version") continue;
        INFO("option " << m[1]);
        CHECK(lists_option(text, m[1]));
        ++checked_options;
      }
    }
  CHECK(commands > 60);
  CHECK(help_of.size() >= 20);
  CHECK(checked_options > 80);
}

TEST_CASE("every repository path a documentation file names exists, and every link resolves") {
  int checked = 0;
  for (const Doc& d : docs()) {
    std::vector<std::string> texts = d.spans;
    texts.insert(texts.end(), d.commands.begin(), d.commands.end());
    for (const std::string& t : texts)
      for (const std::string& w : words(t))
        for (const std::string& p : repository_paths(w)) {
          INFO(d.path << " names " << p);
          CHECK(repository_path_exists(p));
          ++checked;
        }
    const fs::path dir = fs::path(d.path).parent_path();
    for (std::string l : d.links) {
      if (l.find("://") != std::string::npos || l.rfind("mailto:", 0) == 0) continue;
      l = l.substr(0, l.find('#'));
      if (l.empty()) continue;
      INFO(d.path << " links to " << l);
      CHECK(fs::exists(kRoot / dir / l));
      ++checked;
    }
  }
  CHECK(checked > 300);
}

TEST_CASE("every documentation file is reachable from README.md") {
  const std::vector<std::string> files = doc_files();
  const std::set<std::string> all(files.begin(), files.end());
  std::map<std::string, const Doc*> by_path;
  for (const Doc& d : docs()) by_path[d.path] = &d;
  std::set<std::string> reached = {"README.md"};
  std::deque<std::string> todo = {"README.md"};
  while (!todo.empty()) {
    const std::string f = todo.front();
    todo.pop_front();
    for (const std::string& t : doc_targets(*by_path.at(f), all))
      if (reached.insert(t).second) todo.push_back(t);
  }
  for (const std::string& f : files) {
    INFO(f << " is linked from no documentation file that README.md reaches");
    CHECK(reached.count(f) == 1);
  }
}

TEST_CASE("the history guard flags past states and passes present-tense text") {
  for (const char* past : {"the default until 2026-12-22", "issue 12", "see issue #25",
                           "before the speed work", "the slot check used to pass",
                           "with the Delaunay blend, the default then", "an earlier run gave 46x",
                           "the README no longer holds a copy", "the binary of commit 145cee3",
                           "before the MLS view fit", "since 2026"})
    CHECK_MESSAGE(!history_phrase(past).empty(), past);
  for (const char* now : {"refused before any work", "the camera is used to render the frame",
                          "iterates until the last pass", "written before the swap",
                          "the atlases before quantization", "a rerun keeps every row already there",
                          "the 2026 cameras", "the views used to score the frame"})
    CHECK_MESSAGE(history_phrase(now).empty(), now);
}

TEST_CASE("no documentation file describes a past state") {
  for (const std::string& f : doc_files()) {
    std::istringstream in(read_text(kRoot / f));
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      const std::string phrase = history_phrase(line);
      INFO(f << ":" << n << ": " << phrase << ": history belongs in the git log");
      CHECK(phrase.empty());
    }
  }
}
