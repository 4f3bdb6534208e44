#include "smlc/io/files.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace smlc::io {
namespace fs = std::filesystem;

namespace {

std::string temp_name_for(const fs::path& path) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  std::ostringstream s;
  s << "." << path.filename().string() << ".tmp" << std::hex << (rng() & 0xffffffffu);
  return (path.parent_path() / s.str()).string();
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

// The temporaries in progress and the children, for remove_temporaries().
struct Registry {
  std::mutex mu;
  std::set<std::string> files, folders;
  std::set<pid_t> children;
};
Registry& registry() {
  static Registry* r = new Registry;  // never destroyed: used until the process ends
  return *r;
}
void enroll(std::set<std::string> Registry::*which, const std::string& path) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mu);
  (r.*which).insert(path);
}
void withdraw(std::set<std::string> Registry::*which, const std::string& path) noexcept {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mu);
  (r.*which).erase(path);
}

}  // namespace

void remove_temporaries() noexcept {
  Registry& r = registry();
  // Held until the process ends: no temporary is registered (created) after this.
  std::unique_lock<std::mutex> lock(r.mu);
  for (const pid_t pid : r.children) {
    ::kill(-pid, SIGTERM);
    ::kill(pid, SIGTERM);
  }
  // Each child gets 2 s to end on SIGTERM, then SIGKILL.
  for (const pid_t pid : r.children) {
    int status = 0;
    for (int i = 0;; ++i) {
      const pid_t w = ::waitpid(pid, &status, WNOHANG);
      if (w == pid || (w < 0 && errno != EINTR)) break;
      if (i == 200) {
        ::kill(-pid, SIGKILL);
        ::kill(pid, SIGKILL);
      }
      ::usleep(10000);
    }
  }
  for (const std::string& f : r.files) ::unlink(f.c_str());
  for (const std::string& d : r.folders) {
    std::error_code ec;
    fs::remove_all(d, ec);
  }
  (void)lock.release();
}

int spawn_child(const std::vector<std::string>& argv, const posix_spawn_file_actions_t* actions,
                int& err) {
  std::vector<std::string> args = argv;
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int sig : {SIGINT, SIGTERM, SIGPIPE}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);
  Registry& r = registry();
  pid_t pid = -1;
  {
    // Under the lock: an interruption either sees this child or comes after its registration.
    std::lock_guard<std::mutex> lock(r.mu);
    err = ::posix_spawn(&pid, cargs[0], actions, &attr, cargs.data(), environ);
    if (err == 0) r.children.insert(pid);
  }
  posix_spawnattr_destroy(&attr);
  return err == 0 ? pid : -1;
}

int end_child(int pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mu);
  r.children.erase(pid);
  return status;
}

std::string name_rule_problem(std::string_view name) {
  const auto plain = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
  };
  const bool ok = !name.empty() && name.size() <= kMaxNameLength && plain(name.front()) &&
                  std::all_of(name.begin(), name.end(),
                              [&](char c) { return plain(c) || c == '_' || c == '-'; });
  if (ok) return "";
  return "must be 1 to " + std::to_string(kMaxNameLength) +
         " characters of ASCII letters, digits, _ and -, starting with a letter or digit (it "
         "names files, folders and .mat variables: no paths, dots, spaces or control "
         "characters)";
}

std::string to_rule_name(std::string_view name) {
  std::string out;
  for (char c : name.substr(0, kMaxNameLength)) {
    const bool keep =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
    out += keep ? c : '_';
  }
  if (out.empty()) return "scenario";
  if (out.front() == '_' || out.front() == '-') out = ("s" + out).substr(0, kMaxNameLength);
  return out;
}

std::string mat_variable_name(std::string_view name) {
  std::string s(name.substr(0, 63));
  for (char& c : s) {
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) c = '_';
  }
  return s;
}

fs::path path_in(const fs::path& dir, std::string_view name, std::string_view extension) {
  if (const std::string rule = name_rule_problem(name); !rule.empty()) {
    std::string shown;
    for (char c : name) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "\\x%02x", u);
        shown += hex;
      } else {
        shown += c;
      }
    }
    throw std::invalid_argument("output name \"" + shown + "\" (in " + dir.string() + "): " + rule);
  }
  return dir / (std::string(name) + std::string(extension));
}

AtomicFile::AtomicFile(const fs::path& path) : path_(path), tmp_(temp_name_for(path)) {
  enroll(&Registry::files, tmp_);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    withdraw(&Registry::files, tmp_);
    throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(err));
  }
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
  withdraw(&Registry::files, tmp_);
}

void AtomicFile::fail(int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(err));
}

void AtomicFile::write(std::string_view chunk) {
  const char* p = chunk.data();
  std::size_t left = chunk.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void AtomicFile::commit() {
  if (::fsync(fd_) != 0 && errno != EINVAL && errno != EROFS) fail(errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(err));
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(err));
  }
}

void write_file_atomic(const fs::path& path, std::string_view content) {
  AtomicFile f(path);
  f.write(content);
  f.commit();
}

void write_file_atomic_via(const fs::path& path,
                           const std::function<void(const std::string& tmp)>& write) {
  // The writer reopens (truncates) AtomicFile's own temporary file by name: the same inode, so
  // commit()'s fsync and rename apply to what it wrote; an exception leaves the destructor to
  // remove it.
  AtomicFile f(path);
  write(f.temp_path());
  f.commit();
}

namespace {

// A file smlc writes into a results folder (a run's, or a scenario's with [[runs]]), or one of
// its temporaries left by a killed process.
bool results_entry(const fs::path& p) {
  const std::string name = p.filename().string();
  const std::string ext = p.extension().string();
  if (name == "summary.json" || name == "timeseries.csv" || name == "psd.csv") return true;
  if (ext == ".mat" || ext == ".png" || ext == ".log") return true;
  return name.size() > 1 && name[0] == '.' && name.find(".tmp") != std::string::npos;
}

// The first entry under `dir` that smlc did not write, "" when there is none.
std::string foreign_entry(const fs::path& dir, int depth) {
  std::error_code ec;
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const fs::path& p = it->path();
    if (it->is_directory(ec) && !it->is_symlink(ec)) {
      if (depth == 0) return p.string();
      if (std::string f = foreign_entry(p, depth - 1); !f.empty()) return f;
    } else if (!it->is_regular_file(ec) || it->is_symlink(ec) || !results_entry(p)) {
      return p.string();
    }
  }
  if (ec) return dir.string() + " (" + ec.message() + ")";
  return "";
}

// `p` absolute and without a trailing separator ("out/" is "out").
fs::path normal_target(const fs::path& p) {
  fs::path t = fs::absolute(p).lexically_normal();
  while (!t.has_filename() && t.has_parent_path() && t != t.root_path()) t = t.parent_path();
  return t;
}

}  // namespace

void check_results_folder(const fs::path& target) {
  const fs::path t = normal_target(target);
  std::error_code ec;
  if (t == t.root_path() || t == normal_target(fs::current_path(ec))) {
    throw std::invalid_argument("output folder " + target.string() +
                                ": smlc replaces its output folder as a whole; give a new "
                                "folder (not the current folder or /)");
  }
  if (!fs::exists(fs::symlink_status(t, ec))) return;
  if (!fs::is_directory(t, ec)) {
    throw std::runtime_error("output folder " + target.string() + " exists and is not a folder");
  }
  if (const std::string f = foreign_entry(t, 2); !f.empty()) {
    throw std::invalid_argument(
        "output folder " + target.string() + " holds " + f +
        ", which smlc did not write: smlc replaces its output folder as a whole (the old results "
        "or the new, never a mix), so it takes a new folder, an empty one or a results folder of "
        "an earlier run; choose another --out");
  }
}

AtomicFolder::AtomicFolder(fs::path target) : target_(normal_target(target)) {
  check_results_folder(target);
  ensure_directory(target_.parent_path());
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  for (int attempt = 0;; ++attempt) {
    std::ostringstream name;
    name << "." << target_.filename().string() << ".tmp" << std::hex << (rng() & 0xffffffffu);
    staging_ = target_.parent_path() / name.str();
    enroll(&Registry::folders, staging_.string());
    if (::mkdir(staging_.c_str(), 0777) == 0) break;
    const int err = errno;
    withdraw(&Registry::folders, staging_.string());
    if (err != EEXIST || attempt > 8) {
      throw std::runtime_error("cannot create output folder " + target.string() + ": " +
                               std::strerror(err));
    }
  }
}

AtomicFolder::~AtomicFolder() {
  std::error_code ec;
  fs::remove_all(staging_, ec);
  withdraw(&Registry::folders, staging_.string());
}

void AtomicFolder::commit() {
  if (committed_) return;
  const auto fail = [&](int err) {
    throw std::runtime_error("cannot put the results in place as " + target_.string() + ": " +
                             std::strerror(err));
  };
  if (::rename(staging_.c_str(), target_.c_str()) == 0) {
    committed_ = true;
    return;
  }
  if (errno != ENOTEMPTY && errno != EEXIST) fail(errno);
  // An earlier results folder: swap it with the new one in one step, then remove it.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS) fail(errno);
    // No exchange on this file system: move the old folder aside first (for an instant there
    // is no folder; never a mix).
    const fs::path aside = staging_.string() + "old";
    enroll(&Registry::folders, aside.string());
    if (::rename(target_.c_str(), aside.c_str()) != 0) {
      const int err = errno;
      withdraw(&Registry::folders, aside.string());
      fail(err);
    }
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      const int err = errno;
      (void)::rename(aside.c_str(), target_.c_str());  // the old folder back in place
      withdraw(&Registry::folders, aside.string());
      fail(err);
    }
    std::error_code ec;
    fs::remove_all(aside, ec);
    withdraw(&Registry::folders, aside.string());
    committed_ = true;
    return;
  }
  committed_ = true;  // staging_ now names the old folder: the destructor removes it
}

void ensure_directory(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw std::runtime_error("output folder " + dir.string() + " exists and is not a folder");
    }
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error("cannot create output folder " + dir.string() + ": " + ec.message());
  }
}

std::string read_text_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw std::invalid_argument(path.string() + ": no such file");
  }
  if (fs::is_directory(path, ec)) {
    throw std::invalid_argument(path.string() + ": is a folder, expected a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::invalid_argument(path.string() + ": cannot be read: " + std::strerror(errno));
  }
  // Bounded: an endless device (/dev/zero) or a huge file is refused instead of exhausting
  // memory; pipes and regular files under the limit read as before.
  constexpr std::size_t kMaxBytes = std::size_t{64} << 20;
  std::string text;
  std::array<char, 65536> buf{};
  while (in.read(buf.data(), buf.size()) || in.gcount() > 0) {
    text.append(buf.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxBytes) {
      throw std::invalid_argument(path.string() + ": larger than 64 MiB (" +
                                  std::to_string(kMaxBytes) +
                                  " bytes): not a text input smlc reads");
    }
  }
  if (in.bad()) {
    throw std::invalid_argument(path.string() + ": read error: " + std::strerror(errno));
  }
  return text;
}

fs::path data_dir() {
  if (const char* env = std::getenv("SMLC_DATA_DIR"); env && *env) return fs::path(env);
#ifdef SMLC_SOURCE_DIR_FOR_DATA
  {
    const fs::path src = SMLC_SOURCE_DIR_FOR_DATA;
    std::error_code ec;
    if (fs::exists(src / "scripts", ec)) return src;
  }
#endif
#ifdef SMLC_INSTALL_DATA_DIR
  return fs::path(SMLC_INSTALL_DATA_DIR);
#else
  return fs::path(".");
#endif
}

void run_plot_script(const std::string& script, const std::vector<std::string>& args,
                     const fs::path& png_out) {
  const fs::path script_path = data_dir() / "scripts" / script;
  const std::string tmp = temp_name_for(png_out) + ".png";
  std::string cmd = "MPLBACKEND=Agg /usr/bin/python3 ";
  cmd += quote(script_path.string());
  for (const auto& a : args) {
    cmd += ' ';
    cmd += quote(a);
  }
  cmd += " --out ";
  cmd += quote(tmp);
  cmd += " 2>&1";
  // A child in its own process group (ended by remove_temporaries() on an interruption), its
  // stdout and stderr into one pipe.
  std::vector<std::string> argv = {"/usr/bin/env", "MPLBACKEND=Agg", "/usr/bin/python3",
                                   script_path.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--out");
  argv.push_back(tmp);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error("cannot start /usr/bin/python3 for " + script + ": " +
                             std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  enroll(&Registry::files, tmp);
  int err = 0;
  const int pid = spawn_child(argv, &actions, err);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    withdraw(&Registry::files, tmp);
    throw std::runtime_error("cannot start /usr/bin/python3 for " + script + ": " +
                             std::strerror(err));
  }
  std::string output;
  std::array<char, 512> buf{};
  for (;;) {
    const ssize_t n = ::read(fds[0], buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    output.append(buf.data(), static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  const int status = end_child(pid);
  struct TmpGuard {
    std::string path;
    ~TmpGuard() { withdraw(&Registry::files, path); }
  } guard{tmp};
  if (status != 0 || !fs::exists(tmp)) {
    std::error_code ec;
    fs::remove(tmp, ec);
    // One clear line: the script's last line (a traceback ends with the exception), and the
    // whole output kept in a log beside the plot.
    std::string last;
    std::size_t end = output.find_last_not_of(" \t\r\n");
    if (end != std::string::npos) {
      const std::size_t begin = output.rfind('\n', end);
      last = output.substr(begin == std::string::npos ? 0 : begin + 1,
                           end - (begin == std::string::npos ? 0 : begin + 1) + 1);
    }
    if (last.empty()) last = "no output, exit status " + std::to_string(status);
    const fs::path log = png_out.string() + ".log";
    std::string where;
    try {
      write_file_atomic(log, "$ " + cmd + "\n" + output);
      where = "; the script's output is in " + log.string();
    } catch (const std::exception&) {
      where = "";  // the folder is not writable: the one line is all there is
    }
    throw std::runtime_error("plot " + png_out.string() + " failed (" + script + "): " + last +
                             where);
  }
  std::error_code ec;
  fs::rename(tmp, png_out, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write " + png_out.string() + ": " + ec.message());
  }
}

}  // namespace smlc::io
