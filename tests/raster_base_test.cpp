// The two shared mechanisms at the bottom of the project: raster/parallel.h (the one worker
// pool) and raster/atomic_file.h (the one write-to-a-temporary-then-rename, with interrupt
// cleanup).
#include "raster/atomic_file.h"
#include "raster/parallel.h"

#include <doctest/doctest.h>

#include "temp_dir.h"
#include "temporaries.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

TEST_CASE("parallel_for runs every item once, for any thread count, and reports progress in order") {
  for (int threads : {0, 1, 2, 3, 8, 100}) {
    for (int count : {0, 1, 7, 64}) {
      std::vector<std::atomic<int>> runs(static_cast<std::size_t>(count));
      std::vector<int> progress;
      lfm::parallel_for(count, threads, [&](int i) { ++runs[static_cast<std::size_t>(i)]; },
                        [&](int done) { progress.push_back(done); });
      for (const auto& r : runs) CHECK(r.load() == 1);
      REQUIRE(progress.size() == static_cast<std::size_t>(count));
      for (int k = 0; k < count; ++k) CHECK(progress[static_cast<std::size_t>(k)] == k + 1);
    }
  }
}

TEST_CASE("parallel_for rethrows the exception of the lowest failing item, whatever the timing") {
  for (int rep = 0; rep < 20; ++rep)
    for (int threads : {1, 2, 4}) {
      CAPTURE(threads);
      try {
        lfm::parallel_for(100, threads, [](int i) {
          if (i == 37 || i == 38 || i == 90) throw std::runtime_error("item " + std::to_string(i));
        });
        FAIL("no exception");
      } catch (const std::runtime_error& e) {
        CHECK(std::string(e.what()) == "item 37");
      }
    }
}

TEST_CASE("write_file_atomic replaces the whole file or nothing, and names the path on failure") {
  TempDir d;
  const fs::path f = d.path / "out.txt";
  lfm::write_file_atomic(f, "first version, long");
  lfm::write_file_atomic(f, "second");
  CHECK(slurp(f) == "second");
  CHECK(temporaries_under(d.path).empty());
  const fs::path missing = d.path / "no-such-folder" / "x.txt";
  CHECK_THROWS_WITH_AS(lfm::write_file_atomic(missing, "x"), doctest::Contains(missing.string().c_str()),
                       std::runtime_error);
  CHECK(temporaries_under(d.path).empty());
}

TEST_CASE("Temporary: removed unless committed, a folder replaces a folder whole") {
  TempDir d;
  const fs::path target = d.path / "bundle";
  fs::create_directories(target);
  std::ofstream(target / "old_only.png") << "old";
  std::ofstream(target / "both.txt") << "old";
  // The output rule (atomic_file.h): this folder is recognised as lfm's by its content.
  const lfm::OutputFolderRule rule{"a test folder", [](const fs::path&) { return std::string(); }};
  {
    lfm::Temporary t(target, rule);  // abandoned: the old folder stays as it was
    std::ofstream(t.path() / "both.txt") << "new";
  }
  CHECK(slurp(target / "both.txt") == "old");
  CHECK(temporaries_under(d.path).empty());
  CHECK(fs::directory_iterator(d.path) != fs::directory_iterator());
  {
    lfm::Temporary t(target, rule);
    std::ofstream(t.path() / "both.txt") << "new";
    t.commit();
  }
  CHECK(slurp(target / "both.txt") == "new");
  CHECK_FALSE(fs::exists(target / "old_only.png"));  // never a mix of old and new
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(d.path)) names.insert(e.path().filename().string());
  CHECK(names == std::set<std::string>{"bundle"});
}

TEST_CASE("an interrupt removes the registered temporaries before the process ends") {
  TempDir d;
  const fs::path target = d.path / "matrix.lfmat";
  int pipe_fd[2];
  REQUIRE(::pipe(pipe_fd) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    lfm::install_interrupt_cleanup();
    lfm::Temporary t(target);
    std::ofstream(t.path()) << "half written";
    const std::string p = t.path().string();
    if (::write(pipe_fd[1], p.c_str(), p.size() + 1) < 0) ::_exit(3);
    for (;;) ::pause();  // interrupted here, mid-write
  }
  char buf[4096] = {0};
  REQUIRE(::read(pipe_fd[0], buf, sizeof buf) > 0);
  const fs::path tmp = buf;
  CHECK(fs::exists(tmp));
  ::kill(child, SIGINT);
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGINT);  // the default action still ends the process
  CHECK_FALSE(fs::exists(tmp));
  CHECK_FALSE(fs::exists(target));
  ::close(pipe_fd[0]);
  ::close(pipe_fd[1]);
}

TEST_CASE("a rerun that commits a folder removes the temporaries a killed run left beside it") {
  TempDir d;
  const fs::path target = d.path / "bundle";
  // A process id that cannot be running: above the kernel's pid_max (4194304 at most).
  const fs::path stale = d.path / "bundle.tmp.99999999.0";
  fs::create_directories(stale / "inner");
  std::ofstream(stale / "inner" / "surface_0_pos.png") << "half";
  const fs::path live = d.path / ("bundle.tmp." + std::to_string(::getppid()) + ".7");  // a live process
  fs::create_directories(live);
  {
    lfm::Temporary t(target);
    fs::create_directories(t.path());
    CHECK(fs::exists(stale));  // a file write or a folder still being built scans nothing
    t.commit();
    CHECK_FALSE(fs::exists(stale));
    CHECK(fs::exists(live));  // another running process's temporary is left alone
    CHECK(fs::is_directory(target));
  }
  fs::remove_all(live);
}
