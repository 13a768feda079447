// Headless Chromium for the tests of the pages the project writes (../shared/FACTS.md: the
// Debian package runs headless as root with these flags; without the background-networking
// ones it keeps trying to reach the closed network). One place for the command line.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>

namespace lfm::test {

inline constexpr int kChromiumSeconds = 120;

inline bool chromium_available() { return std::system("command -v chromium > /dev/null 2>&1") == 0; }

// "chromium --headless ... ARGS [URL]" (at most kChromiumSeconds); returns stdout (the DOM
// with --dump-dom), the exit status in *rc.
inline std::string run_chromium(const std::string& args, const std::string& url = "", int* rc = nullptr) {
  static std::atomic<int> n{0};
  const std::filesystem::path profile = std::filesystem::temp_directory_path() /
      ("lfm-chromium-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
  const std::string cmd =
      "timeout " + std::to_string(kChromiumSeconds) + " chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--enable-unsafe-swiftshader --hide-scrollbars --user-data-dir='" + profile.string() + "' " + args +
      (url.empty() ? std::string() : " '" + url + "'") + " 2>/dev/null";
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[1 << 16];
    std::size_t k;
    while ((k = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, k);
    const int status = ::pclose(p);
    if (rc) *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  } else if (rc) {
    *rc = -1;
  }
  std::error_code ec;
  std::filesystem::remove_all(profile, ec);
  return out;
}

// The text of the first element with id="ID" in a dumped DOM ("" when absent).
inline std::string element_text(const std::string& dom, const std::string& id) {
  const std::size_t a = dom.find("id=\"" + id + "\"");
  if (a == std::string::npos) return "";
  const std::size_t b = dom.find('>', a);
  const std::size_t e = dom.find('<', b);
  return b == std::string::npos || e == std::string::npos ? "" : dom.substr(b + 1, e - b - 1);
}

}  // namespace lfm::test
