#pragma once
/// File output that never leaves a half-written result: write to a temporary name in the same
/// folder, flush, rename over the target. And the bridge to the Python plotting scripts.
/// Real-time: no.
#include <spawn.h>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace smlc::io {

/// The longest name the naming rule allows: the longest .mat variable built from a controller
/// name, "psd_<name>_um2_per_hz", then stays within MATLAB's 63 characters.
inline constexpr std::size_t kMaxNameLength = 48;

/// The one naming rule of every name smlc turns into a file, folder or .mat variable name (the
/// scenario's `name`, controller names, [[runs]] names): 1 to kMaxNameLength characters, each an
/// ASCII letter, digit, `_` or `-`, the first a letter or digit. Such a name cannot be a path
/// (no `/`, `\`, `.`, NUL), a hidden file, an option, or break a CSV header. Returns "" when
/// `name` follows the rule, else the rule (for a message: "must be ...").
[[nodiscard]] std::string name_rule_problem(std::string_view name);

/// `name` made to follow the naming rule (a default taken from a file name): every other
/// character becomes `_`, cut to kMaxNameLength, "scenario" when nothing is left, prefixed with
/// "s" when it would start with `_` or `-`.
[[nodiscard]] std::string to_rule_name(std::string_view name);

/// The .mat variable form of a name: every character but ASCII letters and digits becomes `_`,
/// cut to 63 characters (MATLAB's namelengthmax). Two controller names with the same form
/// (`pd-a`, `pd_a`) would write one variable twice: the loader refuses them.
[[nodiscard]] std::string mat_variable_name(std::string_view name);

/// `dir / (name + extension)`, the last guard that no output leaves its folder: throws
/// std::invalid_argument naming `name` and the rule when `name` breaks the naming rule.
[[nodiscard]] std::filesystem::path path_in(const std::filesystem::path& dir, std::string_view name,
                                            std::string_view extension = "");

/// Writes `content` to `path` atomically (temp file + rename). Throws std::runtime_error naming
/// the path and the system's reason (missing folder, read-only, disk full, ...). The target is
/// untouched on failure and no temporary file is left behind.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// The same for a writer that needs a file name (a library that opens the file itself):
/// `write(tmp)` creates the temporary file `tmp` in the target's folder; it is then flushed and
/// renamed over `path`. If `write` throws, the temporary file is removed and the exception
/// passes on; the target is untouched.
void write_file_atomic_via(const std::filesystem::path& path,
                           const std::function<void(const std::string& tmp)>& write);

/// The same, written in pieces (a large file need not be held in memory whole): write() appends
/// to a temporary file in the target's folder, commit() flushes and renames it over the target.
/// Destroyed without commit() (an exception on the way), it removes the temporary file and
/// leaves the target untouched. Errors throw std::runtime_error naming the target path.
class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();
  void write(std::string_view chunk);
  void commit();
  /// The temporary file's name (for a writer that opens the file itself).
  [[nodiscard]] const std::string& temp_path() const noexcept { return tmp_; }

 private:
  [[noreturn]] void fail(int err);
  std::filesystem::path path_;
  std::string tmp_;
  int fd_ = -1;
};

/// A folder of results written as one unit: files go into a staging folder beside `target`
/// (".<name>.tmp<hex>", the same file system), and commit() puts it in place: a rename when
/// `target` does not exist, else an atomic exchange with the old folder (renameat2
/// RENAME_EXCHANGE), which is then removed. A reader sees the old folder or the new one, never
/// a mix; two writers end with one of the two complete; destroyed without commit() (a failure,
/// an exception) the staging folder is removed and `target` is untouched. Throws
/// std::invalid_argument (before anything is written) when `target` exists and is not a
/// replaceable results folder (check_results_folder), std::runtime_error on I/O failures.
class AtomicFolder {
 public:
  explicit AtomicFolder(std::filesystem::path target);
  AtomicFolder(const AtomicFolder&) = delete;
  AtomicFolder& operator=(const AtomicFolder&) = delete;
  ~AtomicFolder();
  /// The staging folder: write the results here.
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return staging_; }
  void commit();

 private:
  std::filesystem::path target_, staging_;
  bool committed_ = false;
};

/// What smlc may replace as a whole: `target` absent, an empty folder, or a folder holding only
/// what smlc writes into a results folder (summary.json, timeseries.csv, psd.csv, *.mat, *.png,
/// *.png.log, and folders of the same: the runs of a scenario). Else throws
/// std::invalid_argument naming the first foreign entry (a user's folder is never replaced).
void check_results_folder(const std::filesystem::path& target);

/// Interruption. The temporaries in progress (AtomicFile's files, AtomicFolder's staging
/// folders) and the child processes (plot scripts) are registered here while they exist;
/// remove_temporaries() ends the children (SIGTERM to their process groups, then waits for
/// them) and removes the files and folders, and blocks every later registration (the process is
/// about to end). Thread-safe; not async-signal-safe: call it from a thread that waits for the
/// signal (apps/smlc/signals.cpp), never from a signal handler.
void remove_temporaries() noexcept;

/// Starts `argv[0]` (an absolute path) as a child in its own process group with the default
/// signal mask and dispositions (the CLI blocks SIGINT and SIGTERM in its own threads), with
/// `actions` (may be null), registered for remove_temporaries(). Returns its pid, or -1 with
/// `err` set. Pair with end_child().
[[nodiscard]] int spawn_child(const std::vector<std::string>& argv,
                              const posix_spawn_file_actions_t* actions, int& err);
/// Waits for a child of spawn_child() and unregisters it; returns its wait status.
int end_child(int pid);

/// Creates `dir` (and parents) or throws std::runtime_error naming it and why; a path that
/// exists but is not a directory is an error.
void ensure_directory(const std::filesystem::path& dir);

/// Reads a whole text file; throws std::invalid_argument naming the path when it does not
/// exist, is a directory, cannot be read, or is larger than 64 MiB (an endless device).
[[nodiscard]] std::string read_text_file(const std::filesystem::path& path);

/// Where smlc's data files (scripts/, scenarios/) are: $SMLC_DATA_DIR, else the source tree
/// this binary was built from, else the install prefix's share/smlc.
[[nodiscard]] std::filesystem::path data_dir();

/// Runs `/usr/bin/python3 <data_dir>/scripts/<script> args...` (the Debian interpreter, which has
/// numpy, scipy and matplotlib). The PNG it writes goes through a temporary name too: pass the
/// final path; the script is given a temporary path that is renamed on success. Throws
/// std::runtime_error with the script's last output line when it fails, its whole output kept
/// in <png_out>.log.
void run_plot_script(const std::string& script, const std::vector<std::string>& args,
                     const std::filesystem::path& png_out);

}  // namespace smlc::io
