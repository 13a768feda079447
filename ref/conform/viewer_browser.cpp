#include "ref/conform/viewer_browser.h"

#include "ref/base/base64.h"
#include "ref/base/framebuffer_image.h"
#include "ref/base/json_text.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

std::string url_encode(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

// A dumped DOM escapes &, < and > in text (base64 and the page's JSON need no more).
std::string unescape_html(const std::string& s) {
  static const std::pair<std::string, char> kEntities[] = {{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}};
  std::string o;
  for (std::size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c == '&')
      for (const auto& [entity, ch] : kEntities)
        if (s.compare(i, entity.size(), entity) == 0) {
          c = ch;
          i += entity.size() - 1;
          break;
        }
    o += c;
  }
  return o;
}

}  // namespace

bool chromium_available() { return std::system("command -v chromium > /dev/null 2>&1") == 0; }

std::string run_chromium(const std::string& args, const std::string& url, int* rc, int seconds) {
  static std::atomic<int> n{0};
  const fs::path profile = fs::temp_directory_path() /
                           ("lfm-chromium-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
  // --enable-unsafe-swiftshader: Chromium 156 gives WebGL on SwiftShader (its software Vulkan,
  // through ANGLE) only when asked to; --disable-gpu keeps it off any GPU.
  std::string cmd = "timeout ";
  cmd += std::to_string(seconds);
  cmd += " chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
         "--disable-background-networking --disable-component-update --disable-sync "
         "--enable-unsafe-swiftshader --hide-scrollbars --user-data-dir=";
  cmd += shell_quote(profile.string());
  cmd += ' ';
  cmd += args;
  if (!url.empty()) {
    cmd += ' ';
    cmd += shell_quote(url);
  }
  cmd += " 2>/dev/null";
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
  fs::remove_all(profile, ec);
  return out;
}

std::string dom_element_text(const std::string& dom, const std::string& id) {
  const std::size_t a = dom.find("id=\"" + id + "\"");
  if (a == std::string::npos) return "";
  const std::size_t b = dom.find('>', a);
  const std::size_t e = b == std::string::npos ? b : dom.find('<', b);
  return b == std::string::npos || e == std::string::npos ? "" : unescape_html(dom.substr(b + 1, e - b - 1));
}

nlohmann::json webgl_info_json(const WebglInfo& w) {
  return {{"renderer", w.renderer}, {"vendor", w.vendor}, {"version", w.version},
          {"subpixel_bits", w.subpixel_bits}, {"depth_bits", w.depth_bits}, {"s3tc", w.s3tc}, {"bc1", w.bc1}};
}

const std::vector<std::string>& viewer_variants() {
  static const std::vector<std::string> v = {"rgb-scale-on-unit0", "drop-subtract", "mirror-view-map",
                                             "one-view-resolution", "half-float-target", "bc1-s3tc-upload"};
  return v;
}

ViewerRender render_viewer(const fs::path& page, const std::vector<nlohmann::json>& cameras,
                           const ViewerRenderOptions& o) {
  if (!fs::is_regular_file(page)) throw std::runtime_error(page.string() + ": no viewer page (lfm view writes it)");
  std::string url = "file://" + fs::absolute(page).string() + "?readback=1&cameras=" +
                    url_encode(json_text(nlohmann::json(cameras)));
  if (!o.variant.empty()) url += "&variant=" + url_encode(o.variant);
  if (!o.keys.empty()) url += "&keys=" + url_encode(o.keys);
  int rc = 0;
  const std::string dom =
      run_chromium("--virtual-time-budget=" + std::to_string(kChromiumVirtualTimeMs) + " --dump-dom", url, &rc);
  const std::string status = dom_element_text(dom, "status");
  if (status != "done")
    throw std::runtime_error(page.string() + ": the page did not finish in headless Chromium (exit status " +
                             std::to_string(rc) + ", page status '" + (status.empty() ? "none" : status) + "')");
  ViewerRender r;
  try {
    const nlohmann::json w = nlohmann::json::parse(dom_element_text(dom, "webgl"));
    r.webgl = {w.value("renderer", ""), w.value("vendor", ""), w.value("version", ""), w.value("subpixel_bits", 0),
               w.value("depth_bits", 0), w.value("s3tc", false), w.value("bc1", std::string("none"))};
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(page.string() + ": the page's #webgl is not JSON (" + e.what() + ")");
  }
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    std::istringstream in(dom_element_text(dom, "frame-" + std::to_string(i)));
    int w = 0, h = 0;
    std::string b64;
    in >> w >> h >> b64;
    std::string rgba;
    try {
      rgba = base64_decode(b64);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(page.string() + ": frame " + std::to_string(i) + ": " + e.what());
    }
    if (w <= 0 || h <= 0 || rgba.size() != static_cast<std::size_t>(w) * h * 4)
      throw std::runtime_error(page.string() + ": frame " + std::to_string(i) + " (" + json_text(cameras[i]) +
                               ") did not come back whole (" + std::to_string(rgba.size()) + " bytes for " +
                               std::to_string(w) + "x" + std::to_string(h) + ")");
    r.frames.push_back(bottom_up_rgba_to_image(w, h, reinterpret_cast<const std::uint8_t*>(rgba.data()), true));
  }
  return r;
}

}  // namespace lfm
