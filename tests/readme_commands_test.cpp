// Every `lfm` command line the README shows (in code blocks and in backticks) names a command
// that exists, and every --option it uses is one that command's --help lists. A renamed
// option or command then fails here instead of in a newcomer's first hour.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::string read_text(const std::string& path) {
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

// The README's lfm command lines: lines of code blocks and backticked spans that start with
// `lfm `, `build/lfm ` or `./build/lfm `.
std::vector<std::string> readme_commands(const std::string& readme) {
  std::vector<std::string> out;
  std::istringstream in(readme);
  std::string line;
  bool code = false;
  static const std::regex start(R"(^\s*(\./)?(build/)?lfm\s+(.*)$)");
  static const std::regex span(R"(`(\./)?(build/)?lfm\s+([^`]*)`)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0) {
      code = !code;
      continue;
    }
    if (code) {
      std::string l = line.substr(0, line.find('#'));  // shell comments
      if (std::regex_match(l, m, start)) out.push_back(m[3]);
      continue;
    }
    for (auto it = std::sregex_iterator(line.begin(), line.end(), span); it != std::sregex_iterator(); ++it)
      out.push_back((*it)[3]);
  }
  return out;
}

}  // namespace

TEST_CASE("every lfm command the README shows exists and takes the options it is shown with") {
  const std::string readme = read_text(LFM_SOURCE_DIR "/README.md");
  REQUIRE(!readme.empty());
  const std::vector<std::string> commands = readme_commands(readme);
  REQUIRE(commands.size() > 30);
  std::map<std::string, std::string> help_of;  // "bench process" -> its --help text
  static const std::regex name_re("^[a-z][a-z0-9-]*$");
  static const std::regex option_re("^(--[a-z][a-z0-9-]*)");
  int checked_options = 0;
  for (const std::string& c : commands) {
    const std::vector<std::string> w = words(c);
    if (w.empty() || !std::regex_match(w[0], name_re)) continue;
    // The command path: one word, or two for a group ("bench process").
    std::string path = w[0];
    int status = 0;
    std::string help = run(std::string(LFM_EXE) + " " + path + " --help", status);
    INFO("README: lfm " << c);
    REQUIRE(status == 0);
    if (help.find(" SUBCOMMAND") != std::string::npos && w.size() > 1 && std::regex_match(w[1], name_re)) {
      path += " " + w[1];
      help = run(std::string(LFM_EXE) + " " + path + " --help", status);
      REQUIRE(status == 0);
    }
    // CLI11 prints "Usage: EXE PATH ..." for a known command, the top-level usage otherwise.
    CHECK_MESSAGE(help.find(" " + path + " ") != std::string::npos, "no command 'lfm " << path << "'");
    help_of[path] = help;
    for (const std::string& t : w) {
      std::smatch m;
      if (!std::regex_search(t, m, option_re)) continue;
      if (m[1] == "--help" || m[1] == "--version") continue;
      INFO("option " << m[1]);
      CHECK(help.find(std::string(m[1])) != std::string::npos);
      ++checked_options;
    }
  }
  CHECK(help_of.size() >= 15);
  CHECK(checked_options > 40);
}
