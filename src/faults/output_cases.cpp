// Issue 17, what a careless or hostile user did to smlc's outputs, each class with its
// reproducer and variants, run against the smlc executable: names that are paths (the scenario
// `name`, controller names, [[runs]] names), a full device under the .mat file, two runs into
// one folder, signals during run / reproduce / sweep, a FIFO as the scenario, learned-state
// files whose values are out of range, and the .mat files of reproduce.
#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "rig.hpp"
#include "smlc/faults/faults.hpp"
#include "smlc/io/learned_state.hpp"
#include "spawn.hpp"

extern char** environ;

namespace smlc::faults {
namespace fs = std::filesystem;
using namespace spawn_detail;

namespace {

// Generous: every case ends within a few seconds; this is the verdict "hangs".
constexpr double kTimeoutS = 60.0;

// A small valid scenario (3 periods, PD and SMLC); `head` goes before its tables.
std::string scenario_text(const std::string& head, const std::string& pd = "pd",
                          const std::string& smlc = "smlc") {
  return head + "sample_rate_hz = 100000\nduration_periods = 3\n[controllers." + pd +
         "]\nK = 3.383e-5\nLambda = 1466\n[controllers." + smlc +
         "]\nK = 3.383e-5\nLambda = 1466\nKL = 0.1\nN = 25\nsp_over_h = 1.5\n";
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

// Every path under `dir` (relative), sorted.
std::vector<std::string> tree(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    out.push_back(fs::relative(it->path(), dir, ec).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// One check of a row: what was done, whether it held, what was seen.
struct Check {
  std::string id;
  bool pass = false;
  std::string seen;
};

// The first line of a message that names the problem (for the measured column).
std::string first_error_line(const std::string& err) {
  std::size_t at = err.find("must");
  if (at == std::string::npos) at = err.find("error");
  if (at == std::string::npos) at = err.find("failure");
  const std::size_t from = at == std::string::npos ? 0 : err.rfind('\n', at) + 1;
  std::string msg = err.substr(from, err.find('\n', from) - from);
  if (msg.size() > 120) msg = msg.substr(0, 120) + "...";
  return msg;
}

FaultRow row_of(const std::string& id, const std::string& title, const std::string& injected,
                const std::string& criterion, const std::vector<Check>& checks,
                const std::string& command) {
  FaultRow r;
  r.id = id;
  r.title = title;
  r.injected = injected;
  r.pd = "-";
  r.criterion = criterion;
  r.command = command;
  int ok = 0;
  std::string failed;
  for (const Check& c : checks) {
    ok += c.pass;
    r.measured += (r.measured.empty() ? "" : "; ") + c.id + " -> " + c.seen;
    if (!c.pass) failed += (failed.empty() ? "" : ", ") + c.id;
  }
  r.pass = !checks.empty() && ok == static_cast<int>(checks.size());
  r.smlc = std::to_string(ok) + " of " + std::to_string(checks.size()) + " cases as required" +
           (failed.empty() ? "" : " (failed: " + failed + ")");
  r.values = {{"cases", double(checks.size())}, {"passed", double(ok)}};
  return r;
}

// --- names --------------------------------------------------------------------------------------

// `validate` and `run` on a scenario with a bad name: both exit 2 naming the rule, and the run
// writes nothing anywhere under `area` (which holds --out and the folders a path name points
// to).
Check bad_name_case(const std::string& id, const std::string& cli, const fs::path& area,
                    const std::string& file_name, const std::string& text,
                    const std::vector<std::string>& extra = {}) {
  Check c;
  c.id = id;
  fs::remove_all(area);
  fs::create_directories(area / "in" / "deep");
  const fs::path file = area / "in" / "deep" / file_name;
  write_text(file, text);
  const std::vector<std::string> before = tree(area);
  std::vector<std::string> v = {cli, "validate", file.string()};
  v.insert(v.end(), extra.begin(), extra.end());
  const Spawned val = spawn(v, false, "/dev/null", area.string() + ".validate.err", kTimeoutS);
  std::vector<std::string> r = {
      cli,          "run",          file.string(), "--out", (area / "in" / "deep" / "out").string(),
      "--no-plots", "--no-analysis"};
  r.insert(r.end(), extra.begin(), extra.end());
  const Spawned run = spawn(r, false, "/dev/null", area.string() + ".run.err", kTimeoutS);
  const bool untouched = tree(area) == before;
  const std::string rule = "must be 1 to 48 characters";
  const bool named = val.stderr_text.find(rule) != std::string::npos &&
                     run.stderr_text.find(rule) != std::string::npos;
  const bool collide = val.stderr_text.find("collides with") != std::string::npos &&
                       run.stderr_text.find("collides with") != std::string::npos;
  c.pass = val.exit_code == 2 && run.exit_code == 2 && (named || collide) && untouched &&
           val.signal == 0 && run.signal == 0;
  c.seen = "validate exit " + std::to_string(val.exit_code) + ", run exit " +
           std::to_string(run.exit_code) + (untouched ? ", nothing written" : ", FILES WRITTEN") +
           " \"" + first_error_line(val.stderr_text) + "\"";
  return c;
}

std::vector<FaultRow> name_rows(const std::string& cli, const fs::path& scratch) {
  std::vector<FaultRow> rows;
  const fs::path area = scratch / "names";
  const std::string criterion =
      "validate and run exit 2 naming the key, the value (control characters escaped) and the "
      "rule (ASCII letters, digits, _ and -, 1 to 48, first a letter or digit; .mat variables "
      "distinct); nothing written anywhere (the folder tree around --out is unchanged)";
  {
    std::vector<Check> checks;
    const std::string abs = (area / "abs_evil").string();
    checks.push_back(
        bad_name_case("../../evil", cli, area, "s.toml", scenario_text("name = \"../../evil\"\n")));
    checks.push_back(
        bad_name_case("absolute", cli, area, "s.toml", scenario_text("name = \"" + abs + "\"\n")));
    checks.push_back(bad_name_case("a/b", cli, area, "s.toml", scenario_text("name = \"a/b\"\n")));
    checks.push_back(bad_name_case("empty", cli, area, "s.toml", scenario_text("name = \"\"\n")));
    checks.push_back(
        bad_name_case("hidden", cli, area, "s.toml", scenario_text("name = \".hidden\"\n")));
    checks.push_back(bad_name_case(
        "NUL (JSON)", cli, area, "s.json",
        R"({"name": "a\u0000b", "duration_periods": 3, "controllers": {"pd": {"K": 3.383e-5, "Lambda": 1466}}})"));
    checks.push_back(bad_name_case("--set name=../x", cli, area, "s.toml", scenario_text(""),
                                   {"--set", "name=../x"}));
    rows.push_back(
        row_of("outputs_names_scenario", "CLI: the scenario name is a path",
               "name = \"../../evil\", an absolute path, \"a/b\", \"\", \".hidden\", a NUL (JSON), "
               "--set name=../x",
               criterion, checks, "ctest -R OutputFaults.NamesAreNotPaths"));
  }
  {
    std::vector<Check> checks;
    checks.push_back(
        bad_name_case("pd,a", cli, area, "s.toml", scenario_text("", "\"pd,a\"", "smlc")));
    checks.push_back(
        bad_name_case("pd\"x", cli, area, "s.toml", scenario_text("", "\"pd\\\"x\"", "smlc")));
    checks.push_back(
        bad_name_case("pd newline", cli, area, "s.toml", scenario_text("", "\"pd\\nx\"", "smlc")));
    checks.push_back(
        bad_name_case("smlc/../x", cli, area, "s.toml", scenario_text("", "pd", "\"smlc/../x\"")));
    checks.push_back(bad_name_case(
        "pd-a + pd_a", cli, area, "s.toml",
        scenario_text("", "pd-a", "smlc") + "[controllers.pd_a]\nK = 3.383e-5\nLambda = 1466\n"));
    rows.push_back(row_of("outputs_names_controllers",
                          "CLI: controller names that break the outputs",
                          "controller names with , \" a newline or a path; pd-a beside pd_a "
                          "(one .mat variable)",
                          criterion, checks, "ctest -R OutputFaults.NamesAreNotPaths"));
  }
  {
    std::vector<Check> checks;
    for (const char* n : {"../r", "/tmp/r", "a b", "."}) {
      checks.push_back(bad_name_case(std::string("run ") + n, cli, area, "s.toml",
                                     scenario_text("") + "[[runs]]\nname = \"" + n + "\"\n"));
    }
    rows.push_back(row_of("outputs_names_runs", "CLI: [[runs]] names that are paths",
                          "[[runs]] name = \"../r\", \"/tmp/r\", \"a b\", \".\"", criterion, checks,
                          "ctest -R OutputFaults.NamesAreNotPaths"));
  }
  fs::remove_all(area);
  return rows;
}

// --- a full device under the .mat ---------------------------------------------------------------

// The .mat read by SciPy (an independent reader): its variables and summary_json.
bool scipy_reads(const std::string& mat, const fs::path& err) {
  const Spawned r = spawn({"/usr/bin/python3", "-c",
                           "import sys, scipy.io\nm = scipy.io.loadmat(sys.argv[1])\n"
                           "assert 'summary_json' in m and 't_s' in m, sorted(m)\n",
                           mat},
                          false, "/dev/null", err, kTimeoutS);
  return r.exit_code == 0;
}

std::uint64_t tree_bytes(const fs::path& dir) {
  std::uint64_t n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec)) n += it->file_size(ec);
  }
  return n;
}

FaultRow mat_full_row(const std::string& cli, const fs::path& scratch) {
  const fs::path area = scratch / "matfull";
  fs::remove_all(area);
  fs::create_directories(area);
  const fs::path file = area / "s.toml";
  write_text(file, scenario_text("name = \"full\"\nrecord.decimation = 10\n"));
  std::vector<Check> checks;
  // The size the results take, from a run on the ordinary disk.
  const Spawned ref = spawn(
      {cli, "run", file.string(), "--out", (area / "ref").string(), "--no-plots", "--no-analysis"},
      false, "/dev/null", area / "ref.err", kTimeoutS);
  const std::uint64_t need = tree_bytes(area / "ref");
  const std::uint64_t mat =
      fs::exists(area / "ref" / "full.mat") ? fs::file_size(area / "ref" / "full.mat") : 0;
  if (ref.exit_code != 0 || need == 0) {
    checks.push_back({"reference run", false, "exit " + std::to_string(ref.exit_code)});
    return row_of("outputs_mat_full_device", "CLI: a full device under the .mat", "-", "-", checks,
                  "-");
  }
  // tmpfs sizes from 40 % to 2x what the results take (pages of 4 kB: the .mat is cut at
  // different points, the issue's 262144 of 267512 bytes among them), and one that fits.
  const fs::path mnt = area / "mnt";
  fs::create_directories(mnt);
  bool mounted_any = false;
  for (const double f : {0.4, 0.6, 0.8, 0.9, 0.95, 1.0, 1.05, 2.0}) {
    const std::uint64_t kb = static_cast<std::uint64_t>(f * static_cast<double>(need) / 1024) + 8;
    const std::string opts = "size=" + std::to_string(kb) + "k,mode=0777";
    if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, opts.c_str()) != 0) break;
    mounted_any = true;
    const fs::path out = mnt / "res";
    const Spawned r =
        spawn({cli, "run", file.string(), "--out", out.string(), "--no-plots", "--no-analysis"},
              false, "/dev/null", area / "run.err", kTimeoutS);
    Check c;
    c.id = std::to_string(kb) + " kB";
    std::string which;
    const bool clean = !has_temp_files(mnt) && files_complete(mnt, which);
    if (r.exit_code == 0) {
      const bool whole = fs::exists(out / "full.mat") && fs::file_size(out / "full.mat") == mat &&
                         scipy_reads((out / "full.mat").string(), area / "scipy.err");
      c.pass = whole && clean;
      c.seen = std::string("exit 0, ") + (whole ? "the .mat whole (SciPy reads it)" : "BAD .mat");
    } else {
      const bool nothing = !fs::exists(out) && tree(mnt).empty();
      c.pass = r.exit_code == 1 && nothing && clean && r.signal == 0;
      c.seen = "exit " + std::to_string(r.exit_code) +
               (nothing ? ", nothing under the final name" : ", FILES LEFT") + " \"" +
               first_error_line(r.stderr_text) + "\"";
    }
    checks.push_back(c);
    ::umount2(mnt.c_str(), MNT_DETACH);
  }
  fs::remove_all(area);
  if (!mounted_any) {
    checks = {{"tmpfs", true, "skipped: cannot mount here (not root or no CAP_SYS_ADMIN)"}};
  }
  const std::string injected = "record.decimation = 10 into tmpfs of " +
                               std::to_string(checks.size()) + " sizes around the " +
                               std::to_string(need) + " bytes the results take (" +
                               std::to_string(mat) + " of them the .mat)";
  return row_of("outputs_mat_full_device", "CLI: a full device under the .mat", injected,
                "exit 0 with every file whole (the .mat as long as on a disk with room, read by "
                "SciPy), or exit 1 with nothing under the final name and no temporary left",
                checks, "ctest -R OutputFaults.FullDeviceUnderTheMat");
}

// --- the outputs of a run are one unit ----------------------------------------------------------

// The controller names every result file of `dir` mentions: each file must name the same pair.
bool one_run(const fs::path& dir, const std::string& a, const std::string& b, std::string& which) {
  for (const char* f : {"summary.json", "timeseries.csv", "psd.csv", "one.mat"}) {
    const std::string text = slurp(dir / f);
    const bool has_a = text.find("_" + a + "_") != std::string::npos ||
                       text.find("\"" + a + "\"") != std::string::npos;
    const bool has_b = text.find("_" + b + "_") != std::string::npos ||
                       text.find("\"" + b + "\"") != std::string::npos;
    if (text.empty() || !has_a || has_b) {
      which = f;
      return false;
    }
  }
  return true;
}

FaultRow one_unit_row(const std::string& cli, const fs::path& scratch) {
  const fs::path area = scratch / "unit";
  fs::remove_all(area);
  fs::create_directories(area);
  const fs::path a = area / "a.toml", b = area / "b.toml";
  write_text(a, scenario_text("name = \"one\"\n", "pd_a", "smlc_a"));
  write_text(b, scenario_text("name = \"one\"\n", "pd_b", "smlc_b"));
  const fs::path out = area / "out";
  std::vector<Check> checks;
  // Two writers at once, three times: the folder holds one run or the other, whole.
  for (int round = 0; round < 3; ++round) {
    Spawned ra, rb;
    std::thread ta([&] {
      ra = spawn({cli, "run", a.string(), "--out", out.string(), "--no-plots", "--no-analysis"},
                 false, "/dev/null", area / "a.err", kTimeoutS);
    });
    rb = spawn({cli, "run", b.string(), "--out", out.string(), "--no-plots", "--no-analysis"},
               false, "/dev/null", area / "b.err", kTimeoutS);
    ta.join();
    std::string wa, wb;
    const bool is_a = one_run(out, "pd_a", "pd_b", wa);
    const bool is_b = one_run(out, "pd_b", "pd_a", wb);
    Check c;
    c.id = "two writers #" + std::to_string(round + 1);
    c.pass = ra.exit_code == 0 && rb.exit_code == 0 && (is_a || is_b) && !has_temp_files(area);
    c.seen = "exits " + std::to_string(ra.exit_code) + ", " + std::to_string(rb.exit_code) +
             (is_a   ? ", the folder is run a, whole"
              : is_b ? ", the folder is run b, whole"
                     : ", A MIX (" + wa + ")");
    checks.push_back(c);
  }
  // A failing write (a full device) keeps the old run, byte for byte.
  const fs::path mnt = area / "mnt";
  fs::create_directories(mnt);
  const std::uint64_t need = tree_bytes(out);
  const std::string opts =
      "size=" + std::to_string(need * 3 / 2 / 1024 + 8) + "k,mode=0777";  // one run, not two
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, opts.c_str()) == 0) {
    const fs::path t = mnt / "res";
    const Spawned first =
        spawn({cli, "run", a.string(), "--out", t.string(), "--no-plots", "--no-analysis"}, false,
              "/dev/null", area / "f1.err", kTimeoutS);
    std::vector<std::string> before;
    for (const auto& f : tree(t)) before.push_back(f + ":" + slurp(t / f));
    const Spawned second =
        spawn({cli, "run", b.string(), "--out", t.string(), "--no-plots", "--no-analysis"}, false,
              "/dev/null", area / "f2.err", kTimeoutS);
    std::vector<std::string> after;
    for (const auto& f : tree(t)) after.push_back(f + ":" + slurp(t / f));
    Check c;
    c.id = "second run on a full device";
    c.pass =
        first.exit_code == 0 && second.exit_code == 1 && before == after && !has_temp_files(mnt);
    c.seen = "exits " + std::to_string(first.exit_code) + ", " + std::to_string(second.exit_code) +
             (before == after ? ", the old run intact" : ", THE OLD RUN CHANGED") + " \"" +
             first_error_line(second.stderr_text) + "\"";
    checks.push_back(c);
    ::umount2(mnt.c_str(), MNT_DETACH);
  } else {
    checks.push_back({"second run on a full device", true, "skipped: cannot mount here"});
  }
  // A folder of the user's is never replaced: refused before the run.
  {
    const fs::path mine = area / "mine";
    fs::create_directories(mine);
    write_text(mine / "notes.txt", "mine\n");
    const Spawned r =
        spawn({cli, "run", a.string(), "--out", mine.string(), "--no-plots", "--no-analysis"},
              false, "/dev/null", area / "m.err", kTimeoutS);
    Check c;
    c.id = "a folder of other files";
    const bool kept = tree(mine) == std::vector<std::string>{"notes.txt"};
    c.pass = r.exit_code == 2 && kept && r.stderr_text.find("notes.txt") != std::string::npos &&
             !has_temp_files(area);
    c.seen = "exit " + std::to_string(r.exit_code) + (kept ? ", untouched" : ", CHANGED") + " \"" +
             first_error_line(r.stderr_text) + "\"";
    checks.push_back(c);
  }
  fs::remove_all(area);
  return row_of("outputs_one_unit", "CLI: two runs into one folder; a failed write over an old run",
                "two `smlc run` into the same --out at once (controllers pd_a/smlc_a and "
                "pd_b/smlc_b), 3 times; a second run onto a tmpfs with room for one run; --out "
                "naming a folder with a file of the user's",
                "both writers exit 0 and every file of the folder names the same run; the "
                "failed run exits 1 and the old run's files are byte for byte as before; a "
                "folder of other files is refused (exit 2) untouched",
                checks, "ctest -R OutputFaults.RunOutputsAreOneUnit");
}

// --- signals ------------------------------------------------------------------------------------

struct Child {
  pid_t pid = -1;
};

Child start(const std::vector<std::string>& argv, const fs::path& err,
            const std::vector<std::string>& env = {}) {
  std::vector<std::string> args = argv;
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  // The environment with `env` added, built before fork (the child only execs).
  std::vector<std::string> envs = env;
  for (char** e = environ; *e; ++e) envs.emplace_back(*e);
  std::vector<char*> cenv;
  for (auto& kv : envs) cenv.push_back(kv.data());
  cenv.push_back(nullptr);
  Child c;
  c.pid = ::fork();
  if (c.pid == 0) {
    const int o = ::open("/dev/null", O_WRONLY);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0) ::_exit(127);
    ::dup2(o, 1);
    ::dup2(e, 2);
    ::setpgid(0, 0);
    ::execve(cargs[0], cargs.data(), cenv.data());
    ::_exit(127);
  }
  return c;
}

// Processes whose command line contains `needle` (other than this one).
std::vector<pid_t> processes_with(const std::string& needle) {
  std::vector<pid_t> out;
  std::error_code ec;
  for (auto it = fs::directory_iterator("/proc", ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const std::string n = it->path().filename().string();
    if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = slurp(it->path() / "cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    const pid_t pid = std::stoi(n);
    if (pid != ::getpid() && cmd.find(needle) != std::string::npos) out.push_back(pid);
  }
  return out;
}

// Waits (up to kTimeoutS) until `ready()` holds or the child ended; true when it holds.
template <typename Ready>
bool wait_until(pid_t pid, Ready&& ready) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < kTimeoutS) {
    if (ready()) return true;
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int wait_exit(pid_t pid, bool& killed) {
  int st = 0;
  const auto t0 = std::chrono::steady_clock::now();
  killed = false;
  while (::waitpid(pid, &st, WNOHANG) != pid) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > kTimeoutS) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      killed = true;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

FaultRow signal_row(const std::string& cli, const std::string& source_dir,
                    const fs::path& scratch) {
  const fs::path area = scratch / "signals";
  fs::remove_all(area);
  // A data folder whose plot scripts block (so that the moment a plot child runs is not a
  // matter of timing) and the repository's scenarios.
  const fs::path data = area / "data";
  fs::create_directories(data / "scripts");
  const std::string block = "import time\ntime.sleep(120)\n";
  for (const char* s : {"plot_run.py", "plot_paper.py", "plot_sweep.py"}) {
    write_text(data / "scripts" / s, block);
  }
  std::error_code ec;
  fs::create_directory_symlink(fs::path(source_dir) / "scenarios", data / "scenarios", ec);
  const fs::path file = area / "s.toml";
  write_text(file, scenario_text("name = \"sig\"\n"));
  const std::string env = "SMLC_DATA_DIR=" + data.string();
  struct Case {
    std::string id;
    std::vector<std::string> args;
    int sig;
    std::string script;  // the plot child to wait for
    fs::path out;
  };
  const fs::path o = area / "o";
  const std::vector<Case> cases = {
      {"run SIGINT",
       {cli, "run", file.string(), "--out", (o / "r1").string(), "--no-analysis"},
       SIGINT,
       "plot_run.py",
       o / "r1"},
      {"run SIGTERM",
       {cli, "run", file.string(), "--out", (o / "r2").string(), "--no-analysis"},
       SIGTERM,
       "plot_run.py",
       o / "r2"},
      {"reproduce SIGINT",
       {cli, "reproduce", "--only", "fig2to4", "--out", (o / "p1").string()},
       SIGINT,
       "plot_paper.py",
       o / "p1"},
      {"reproduce SIGTERM",
       {cli, "reproduce", "--only", "fig2to4", "--out", (o / "p2").string()},
       SIGTERM,
       "plot_paper.py",
       o / "p2"},
      {"sweep SIGTERM",
       {cli, "sweep", file.string(), "--vary", "controllers.smlc.N=20:25:2", "--jobs", "1", "--out",
        (o / "w1").string()},
       SIGTERM,
       "plot_sweep.py",
       o / "w1"},
  };
  std::vector<Check> checks;
  for (const Case& k : cases) {
    fs::create_directories(o);
    Check c;
    c.id = k.id;
    const Child ch = start(k.args, area / "err.txt", {env});
    const std::string needle = data.string() + "/scripts/" + k.script;
    const bool ready = wait_until(ch.pid, [&] { return !processes_with(needle).empty(); });
    if (ready) ::kill(ch.pid, k.sig);  // to smlc alone: it must end its children itself
    bool killed = false;
    const int code = wait_exit(ch.pid, killed);
    const bool children_gone = processes_with(needle).empty();
    const bool no_temp = !has_temp_files(o);
    const bool no_partial = k.id.rfind("run", 0) != 0 || !fs::exists(k.out);
    const int want = 128 + k.sig;
    c.pass = ready && !killed && code == want && children_gone && no_temp && no_partial;
    c.seen = std::string(ready ? "" : "NO PLOT CHILD SEEN, ") + "exit " + std::to_string(code) +
             (children_gone ? ", plot children ended" : ", PLOT CHILDREN LEFT") +
             (no_temp ? ", no temporary left" : ", TEMPORARIES LEFT") +
             (no_partial ? "" : ", A PARTIAL RESULTS FOLDER");
    for (pid_t p : processes_with(needle)) ::kill(p, SIGKILL);
    checks.push_back(c);
    fs::remove_all(o);
  }
  fs::remove_all(area);
  return row_of("outputs_signals", "CLI: SIGINT / SIGTERM during run, reproduce, sweep",
                "the signal sent to smlc alone while a plot child runs (plot scripts that block, "
                "so the moment is not a matter of timing): run (its results staged), reproduce, "
                "sweep",
                "exit 130 (SIGINT) or 143 (SIGTERM); the plot children ended before smlc exits; "
                "no temporary file or staging folder left; run leaves no results folder",
                checks, "ctest -R OutputFaults.SignalsCleanUp");
}

// --- a FIFO as the scenario ---------------------------------------------------------------------

FaultRow fifo_row(const std::string& cli, const fs::path& scratch) {
  const fs::path area = scratch / "fifo";
  fs::remove_all(area);
  fs::create_directories(area);
  const std::string text = scenario_text("name = \"fifo\"\n");
  struct Case {
    std::string id;
    std::vector<std::string> args;  // the FIFO is appended after args[1]
  };
  const fs::path fifo = area / "s.toml";
  const std::vector<Case> cases = {
      {"validate", {cli, "validate"}},
      {"sweep",
       {cli, "sweep", "--vary", "controllers.smlc.N=20:25:2", "--jobs", "1", "--no-plot", "--out",
        (area / "w").string()}},
      {"run", {cli, "run", "--out", (area / "r").string(), "--no-plots", "--no-analysis"}},
      {"validate [[runs]]", {cli, "validate"}},
  };
  std::vector<Check> checks;
  for (const Case& k : cases) {
    fs::remove(fifo);
    ::mkfifo(fifo.c_str(), 0644);
    const std::string content = k.id == "validate [[runs]]"
                                    ? text + "[[runs]]\nname = \"a\"\n[[runs]]\nname = \"b\"\n"
                                    : text;
    // The writer: one reading's worth, then EOF (a second open would block: the hang).
    std::thread writer([&] {
      const int fd = ::open(fifo.c_str(), O_WRONLY);
      if (fd >= 0) {
        (void)!::write(fd, content.data(), content.size());
        ::close(fd);
      }
    });
    std::vector<std::string> args = k.args;
    args.insert(args.begin() + 2, fifo.string());
    const Spawned r = spawn(args, false, "/dev/null", area / "err.txt", 20.0);
    // Release the writer if smlc did not read the FIFO (harmless when it did).
    const int fd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    writer.join();
    if (fd >= 0) ::close(fd);
    Check c;
    c.id = k.id;
    c.pass = !r.timed_out && r.exit_code == 0;
    c.seen = r.timed_out ? "HANGS (killed after 20 s)" : "exit " + std::to_string(r.exit_code);
    checks.push_back(c);
  }
  fs::remove_all(area);
  return row_of("outputs_fifo", "CLI: a FIFO as the scenario file",
                "the scenario written once into a FIFO (mkfifo) for validate, sweep, run and a "
                "file with [[runs]]",
                "each reads the FIFO once and exits 0 (no hang: a second open would wait for a "
                "writer that never comes)",
                checks, "ctest -R OutputFaults.FifoIsReadOnce");
}

// --- learned-state values -----------------------------------------------------------------------

FaultRow learned_values_row() {
  using detail::Smlc;
  Smlc ctl;
  (void)ctl.init(detail::smlc_config(), detail::kDt);
  const io::LearnedState good = io::capture_learned_state(ctl, detail::plant_description());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string id, field;
    void (*edit)(io::LearnedState&, double);
    double value;
  };
  const std::vector<Case> cases = {
      {"c = NaN", "c 3", [](io::LearnedState& s, double v) { s.coefficients[3] = v; }, nan},
      {"c = inf", "c 0", [](io::LearnedState& s, double v) { s.coefficients[0] = v; }, inf},
      {"c = 1e308", "c 7", [](io::LearnedState& s, double v) { s.coefficients[7] = v; }, 1e308},
      {"surface NaN", "e_prev", [](io::LearnedState& s, double v) { s.e_prev[0] = v; }, nan},
      {"integral inf", "integral", [](io::LearnedState& s, double v) { s.integral[0] = v; }, inf},
      {"T = NaN", "period_s", [](io::LearnedState& s, double v) { s.period_s = v; }, nan},
      {"T = 0", "period_s", [](io::LearnedState& s, double v) { s.period_s = v; }, 0.0},
      {"T = -1", "period_s", [](io::LearnedState& s, double v) { s.period_s = v; }, -1.0},
      {"T = 1e308", "period_s", [](io::LearnedState& s, double v) { s.period_s = v; }, 1e308},
      {"K = inf", "K", [](io::LearnedState& s, double v) { s.K = v; }, inf},
  };
  std::vector<Check> checks;
  for (const Case& k : cases) {
    io::LearnedState s = good;
    k.edit(s, k.value);
    s.fingerprint = io::learned_state_fingerprint(s);  // a valid checksum and fingerprint
    const std::string text = io::serialize_learned_state(s);
    Check c;
    c.id = k.id;
    try {
      (void)io::parse_learned_state(text, "state.txt");
      c.seen = "ACCEPTED";
    } catch (const io::LearnedStateError& e) {
      const std::string m = e.what();
      c.pass = m.find(k.field) != std::string::npos && m.find("must") != std::string::npos;
      const std::size_t at = m.find('\n');
      c.seen = "refused \"" + (at == std::string::npos ? m : m.substr(at + 3, 90)) + "\"";
    }
    checks.push_back(c);
  }
  // The unchanged state still loads.
  Check c;
  c.id = "unchanged";
  try {
    (void)io::parse_learned_state(io::serialize_learned_state(good), "state.txt");
    c.pass = true;
    c.seen = "accepted";
  } catch (const io::LearnedStateError& e) {
    c.seen = std::string("REFUSED: ") + e.what();
  }
  checks.push_back(c);
  return row_of("outputs_learned_state_values", "Learned-state file with out-of-range values",
                "a valid checksum and fingerprint over NaN, inf or 1e308 coefficients, a NaN or "
                "infinite surface, T = NaN, 0, -1 or 1e308, K = inf",
                "refused (LearnedStateError, nothing restored) naming the field, the value and "
                "the rule; the unchanged state loads",
                checks, "ctest -R OutputFaults.LearnedStateValues");
}

}  // namespace

std::vector<FaultRow> output_rows(const FaultOptions& o, const std::string& scratch_dir,
                                  const std::string& only) {
  const auto want = [&](const char* group) { return only.empty() || only == group; };
  std::vector<FaultRow> rows;
  if (want("learned")) rows.push_back(learned_values_row());
  if (o.cli_path.empty()) return rows;
  const fs::path scratch(scratch_dir);
  fs::create_directories(scratch);
  if (want("names")) {
    for (FaultRow& r : name_rows(o.cli_path, scratch)) rows.push_back(std::move(r));
  }
  if (want("mat")) rows.push_back(mat_full_row(o.cli_path, scratch));
  if (want("unit")) rows.push_back(one_unit_row(o.cli_path, scratch));
  if (want("signals") && !o.source_dir.empty()) {
    rows.push_back(signal_row(o.cli_path, o.source_dir, scratch));
  }
  if (want("fifo")) rows.push_back(fifo_row(o.cli_path, scratch));
  return rows;
}

}  // namespace smlc::faults
