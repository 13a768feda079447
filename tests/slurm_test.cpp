// `lfm library` past one machine (issue 16): a real single-node Slurm cluster (Debian slurm-wlm
// and munge, which build.sh installs) is configured and started inside a temporary folder,
// a 3-mesh library is submitted as a job array (ref/studies/slurm/submit_library.sh) with a merge
// job after it, and the merged library.csv and library.md must equal a local run's byte for
// byte; an OUT whose name holds ', $(...), backquotes, ; and % is merged the same, with
// no command of that name run (issue 30: the merge job was once a --wrap string). The daemons
// are stopped at the end of each test case, also when a check fails. Without Slurm installed
// the test prints "SKIPPED: slurm is not installed" and ctest reports it as skipped
// (tests/CMakeLists.txt), never as passed.
#include <doctest/doctest.h>

#include "temp_dir.h"
#include <sys/socket.h>
#include <netinet/in.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;

namespace {

const std::string kExe = LFM_EXE;
const std::string kSource = LFM_SOURCE_DIR;

bool on_path(const std::string& program) {
  const std::string cmd = "command -v " + program + " > /dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string sh_out(const std::string& cmd) {
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
  }
  return out;
}

// A port the kernel has free now (bound to port 0, then released).
int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

// munged, slurmctld and slurmd in `dir`; the destructor stops the three by their pid files
// (SIGTERM, then SIGKILL after 10 s) and removes the folder, whatever the test's outcome.
struct Cluster {
  fs::path dir;
  std::string env;  // SLURM_CONF=... for every client command
  explicit Cluster(const fs::path& d) : dir(d) {}
  ~Cluster() {
    for (const char* pid_file : {"slurmd.pid", "slurmctld.pid", "munge/munged.pid"}) {
      std::ifstream f(dir / pid_file);
      long pid = 0;
      if (!(f >> pid) || pid <= 1) continue;
      ::kill(static_cast<pid_t>(pid), SIGTERM);
      for (int i = 0; i < 100 && ::kill(static_cast<pid_t>(pid), 0) == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (::kill(static_cast<pid_t>(pid), 0) == 0) ::kill(static_cast<pid_t>(pid), SIGKILL);
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string log(const char* name) const { return slurp(dir / name); }
};

// Three small meshes: a closed cube and octahedron (used) and an open triangle (skipped).
void write_meshes(const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy_file(fs::path(kSource) / "cases/meshes/cube.obj", dir / "cube.obj");
  fs::copy_file(fs::path(kSource) / "cases/meshes/single-triangle.obj", dir / "single-triangle.obj");
  spit(dir / "octahedron.off",
       "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
       "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n");
}

const char* kLibraryOptions = " --views 12 --size 48";

// `s` as one word of a POSIX shell command line, whatever it holds ('...', each ' as '\'').
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool slurm_installed() {
  for (const char* p : {"munged", "slurmctld", "slurmd", "sbatch", "sinfo"})
    if (!on_path(p) && !fs::exists(std::string("/usr/sbin/") + p)) {
      std::printf("SKIPPED: slurm is not installed (%s not found; build.sh installs slurm-wlm and munge)\n", p);
      return false;
    }
  return true;
}

// A running single-node cluster in a temporary folder, and the local run of the 3-mesh
// library that every cluster run must equal. ~Cluster stops the daemons and removes it all.
struct SlurmFixture {
  fs::path tmp;
  Cluster cluster;
  std::string local_csv, local_md;

  SlurmFixture()
      : tmp(fs::temp_directory_path() / ("lfm_slurm_test_" + std::to_string(::getpid()))), cluster(tmp) {
    fs::remove_all(tmp);
    fs::create_directories(tmp / "munge");
    write_meshes(tmp / "meshes");
    // The local run first: the reference.
    REQUIRE(sh(kExe + " library --meshes " + quoted((tmp / "meshes").string()) + " --out " +
               quoted((tmp / "local").string()) + " --threads 1" + kLibraryOptions + " > " +
               quoted((tmp / "local.log").string()) + " 2>&1") == 0);
    local_csv = slurp(tmp / "local/library.csv");
    local_md = slurp(tmp / "local/library.md");
    REQUIRE(local_csv.find("cube.obj,ok") != std::string::npos);
    REQUIRE(local_csv.find("single-triangle.obj,skipped,open") != std::string::npos);
    start();
  }

  void start() {
    // munged with its own key, socket and files (FACTS.md "A real single-node Slurm cluster").
    {
      std::mt19937_64 rng(std::random_device{}());
      std::string key(1024, '\0');
      for (char& c : key) c = static_cast<char>(rng());
      spit(tmp / "munge/munge.key", key);
      fs::permissions(tmp / "munge/munge.key", fs::perms::owner_read | fs::perms::owner_write);
    }
    const fs::path m = tmp / "munge";
    const std::string munged = fs::exists("/usr/sbin/munged") ? "/usr/sbin/munged" : "munged";
    REQUIRE_MESSAGE(sh(munged + " --key-file '" + (m / "munge.key").string() + "' --socket '" +
                       (m / "munge.socket").string() + "' --pid-file '" + (m / "munged.pid").string() +
                       "' --log-file '" + (m / "munged.log").string() + "' --seed-file '" +
                       (m / "munged.seed").string() + "' --force") == 0,
                    cluster.log("munge/munged.log"));

    const std::string host = [] {
      std::string h = sh_out("hostname -s");
      while (!h.empty() && (h.back() == '\n' || h.back() == ' ')) h.pop_back();
      return h;
    }();
    REQUIRE(!host.empty());
    const int ctld_port = free_port(), slurmd_port = free_port();
    REQUIRE((ctld_port > 0 && slurmd_port > 0 && ctld_port != slurmd_port));
    fs::create_directories(tmp / "state");
    fs::create_directories(tmp / "spool");
    const std::string d = tmp.string();
    spit(tmp / "slurm.conf",
         "ClusterName=lfmtest\nSlurmctldHost=" + host + "\nSlurmUser=root\nSlurmdUser=root\n"
         "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" + (m / "munge.socket").string() + "\n"
         "SlurmctldPort=" + std::to_string(ctld_port) + "\nSlurmdPort=" + std::to_string(slurmd_port) + "\n"
         "StateSaveLocation=" + d + "/state\nSlurmdSpoolDir=" + d + "/spool\n"
         "SlurmctldPidFile=" + d + "/slurmctld.pid\nSlurmdPidFile=" + d + "/slurmd.pid\n"
         "SlurmctldLogFile=" + d + "/slurmctld.log\nSlurmdLogFile=" + d + "/slurmd.log\n"
         "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\n"
         "SelectTypeParameters=CR_CPU\nMpiDefault=none\nReturnToService=2\nSwitchType=switch/none\n"
         "JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n"
         "SchedulerType=sched/backfill\nSlurmctldTimeout=30\nSlurmdTimeout=30\n"
         "NodeName=" + host + " CPUs=2 State=UNKNOWN\n"
         "PartitionName=lfm Nodes=" + host + " Default=YES MaxTime=INFINITE State=UP\n");
    cluster.env = "SLURM_CONF='" + (tmp / "slurm.conf").string() + "' ";
    const std::string sbin = fs::exists("/usr/sbin/slurmctld") ? "/usr/sbin/" : "";
    REQUIRE_MESSAGE(sh(cluster.env + sbin + "slurmctld -c") == 0, cluster.log("slurmctld.log"));
    REQUIRE_MESSAGE(sh(cluster.env + sbin + "slurmd") == 0, cluster.log("slurmd.log"));

    // The node comes up idle within seconds.
    bool idle = false;
    for (int i = 0; i < 60 && !idle; ++i) {
      idle = sh_out(cluster.env + "sinfo -h -o %t 2>/dev/null").find("idle") != std::string::npos;
      if (!idle) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    const std::string not_idle = "the node did not come up idle in 30 s:\n" +
                                 cluster.log("slurmctld.log") + cluster.log("slurmd.log");
    REQUIRE_MESSAGE(idle, not_idle);
  }

  // The product's script on the cluster: a 3-task array and a merge job after it into `out`;
  // --wait returns the merge's status. `logs` gets the script's and the jobs' output.
  int submit(const fs::path& out, std::string& logs, const std::string& options = kLibraryOptions) {
    const std::string script = kSource + "/ref/studies/slurm/submit_library.sh";
    const fs::path log = tmp / "submit.log";
    // From `tmp`: the jobs start there too, so a relative path in a command lands in `tmp`.
    const int rc = sh("cd " + quoted(tmp.string()) + " && " + cluster.env + "timeout 240 bash " +
                      quoted(script) + " --shards 3 --wait " + quoted(kExe) + " " +
                      quoted((tmp / "meshes").string()) + " " + quoted(out.string()) + options +
                      " > " + quoted(log.string()) + " 2>&1");
    logs = slurp(log);
    for (const char* f : {"logs/shard-0.out", "logs/shard-1.out", "logs/shard-2.out", "logs/merge.out"})
      logs += std::string("\n--- ") + f + "\n" + slurp(out / f);
    logs += "\n--- slurmctld.log\n" + cluster.log("slurmctld.log");
    return rc;
  }
};

}  // namespace

TEST_CASE("a 3-mesh library as a Slurm job array merges into the local run's table byte for byte") {
  if (!slurm_installed()) return;
  SlurmFixture f;
  const fs::path out = f.tmp / "cluster";
  std::string logs;
  REQUIRE_MESSAGE(f.submit(out, logs) == 0, logs);
  CHECK(logs.find("array job") != std::string::npos);

  // Each task ran one mesh (positions 0, 1, 2 in name order).
  for (int i = 0; i < 3; ++i) {
    const std::string shard_csv = slurp(out / "shards" / std::to_string(i) / "library.csv");
    CHECK(std::count(shard_csv.begin(), shard_csv.end(), '\n') >= 2);
  }
  CHECK(slurp(out / "library.csv") == f.local_csv);
  CHECK(slurp(out / "library.md") == f.local_md);

  // Every shard fails (an option lfm refuses): Slurm cancels the merge, and --wait must say so
  // (sbatch --wait itself exits 0 for a job cancelled before it ran).
  const int failed = f.submit(f.tmp / "failing", logs, " --size 0");
  CHECK_MESSAGE(failed != 0, logs);
  CHECK(logs.find("not COMPLETED") != std::string::npos);
}

// Issue 30, finding 2: the merge job's command was the string
// --wrap "'$LFM' library merge '$OUT/shards/0' ... --out '$OUT'", so a ' in OUT ended the
// quoting and the $(...) after it ran on the node. Now every path is an argument of a job
// script. Each construct below alone would create the canary if a shell evaluated the path.
TEST_CASE("an output path holding ', $(...), backquotes, semicolons and spaces runs no command and merges the same, and % stays %") {
  if (!slurm_installed()) return;
  SlurmFixture f;
  const fs::path canary = f.tmp / "canary";  // `touch canary` in the jobs' folder (submit's cd)
  const std::string touch = "touch canary";
  // No newline: lfm refuses control characters in an output path (ref/base/chart.cpp: the
  // name goes into a gnuplot script), so a newline never reaches the scripts.
  const fs::path out = f.tmp / ("o'$(" + touch + ")'`" + touch + "` x;" + touch + " \"q\"");
  std::string logs;
  const int rc = f.submit(out, logs);
  CHECK_MESSAGE(!fs::exists(canary), "a command in the output path ran:\n" << logs);
  REQUIRE_MESSAGE(rc == 0, logs);
  INFO(logs);
  CHECK(slurp(out / "library.csv") == f.local_csv);
  CHECK(slurp(out / "library.md") == f.local_md);
  for (int i = 0; i < 3; ++i) CHECK(fs::exists(out / "shards" / std::to_string(i) / "library.csv"));
  CHECK(fs::exists(out / "logs/merge.out"));
  CHECK(fs::exists(out / "logs/shard-2.out"));

  // A % in OUT: Slurm expands %x patterns in --output, so the script writes it %%; the logs
  // land in OUT/logs (the script's own %a expanded), not in a folder that does not exist.
  const fs::path percent = f.tmp / "100%a done";
  REQUIRE_MESSAGE(f.submit(percent, logs) == 0, logs);
  CHECK(slurp(percent / "library.csv") == f.local_csv);
  CHECK(fs::exists(percent / "logs/merge.out"));
  CHECK(fs::exists(percent / "logs/shard-2.out"));
}
