// Headless Chromium for the tests of the pages the project writes: the product's runner
// (ref/conform/viewer_browser.h: one place for the command line that works here) with the
// shorter limit a test's page load gets.
#pragma once

#include "ref/conform/viewer_browser.h"

#include <string>

namespace lfm::test {

inline constexpr int kChromiumSeconds = 120;

inline bool chromium_available() { return lfm::chromium_available(); }

// "chromium --headless ... ARGS [URL]" (at most kChromiumSeconds); returns stdout (the DOM
// with --dump-dom), the exit status in *rc.
inline std::string run_chromium(const std::string& args, const std::string& url = "", int* rc = nullptr) {
  return lfm::run_chromium(args, url, rc, kChromiumSeconds);
}

// The text of the first element with id="ID" in a dumped DOM ("" when absent).
inline std::string element_text(const std::string& dom, const std::string& id) {
  return lfm::dom_element_text(dom, id);
}

}  // namespace lfm::test
