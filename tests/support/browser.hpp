// Debian's chromium, headless, for the tests of pages: where it is, and one run of it.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace parex::test {

inline std::string chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (std::filesystem::exists(c)) return c;
  return "";
}

struct BrowserRun {
  std::string dom;      // --dump-dom
  std::string console;  // what the page logged (errors among it)
};

// Loads `url` headless (a profile of its own, bounded at 60 s): the DOM once the page settled
// (`settle_ms` of virtual time), and, when `screenshot` is given, a PNG of it.
inline BrowserRun browse(const std::string& url, const std::filesystem::path& screenshot = {}, int settle_ms = 3000) {
  const std::string browser = chromium();
  const auto tmp = std::filesystem::temp_directory_path() / ("parex-browser-" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  const std::string flags = " --headless --no-sandbox --disable-gpu --no-first-run --user-data-dir=" + (tmp / "profile").string() +
                            " --enable-logging=stderr --v=0 --window-size=1280,1000 --virtual-time-budget=" + std::to_string(settle_ms) + " ";
  auto run = [](const std::string& cmd) {
    std::string out;
    if (FILE* p = ::popen(cmd.c_str(), "r")) {
      char buf[4096];
      while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
      ::pclose(p);
    }
    return out;
  };
  BrowserRun r;
  r.dom = run("timeout 60 " + browser + flags + "--dump-dom '" + url + "' 2>" + (tmp / "console").string());
  std::stringstream console;
  console << std::ifstream(tmp / "console").rdbuf();
  r.console = console.str();
  if (!screenshot.empty()) run("timeout 60 " + browser + flags + "--screenshot=" + screenshot.string() + " '" + url + "' 2>/dev/null");
  std::filesystem::remove_all(tmp);
  return r;
}

}  // namespace parex::test
