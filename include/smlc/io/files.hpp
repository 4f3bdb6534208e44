#pragma once
/// File output that never leaves a half-written result: write to a temporary name in the same
/// folder, flush, rename over the target. And the bridge to the Python plotting scripts.
/// Real-time: no.
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace smlc::io {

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
