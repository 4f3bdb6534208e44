#include "smlc/io/files.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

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

}  // namespace

AtomicFile::AtomicFile(const fs::path& path) : path_(path), tmp_(temp_name_for(path)) {
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(errno));
  }
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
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
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot start /usr/bin/python3 for " + script);
  std::string output;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) output += buf.data();
  const int status = ::pclose(pipe);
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
