// The MATLAB .mat export (libmatio, level 5, uncompressed, fixed header text).
#include <fcntl.h>
#include <matio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>

#include "smlc/io/files.hpp"
#include "smlc/io/results.hpp"

namespace smlc::io {
namespace {

std::string var_name(const std::string& s) { return mat_variable_name(s); }

class MatFile {
 public:
  explicit MatFile(const std::string& path) : path_(path) {
    mat_ = Mat_CreateVer(path.c_str(), mat_header_text().c_str(), MAT_FT_MAT5);
    if (!mat_) throw std::runtime_error("cannot create the .mat file " + path);
  }
  ~MatFile() {
    if (mat_) Mat_Close(mat_);
  }
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;

  void column(const std::string& name, std::vector<double> v) {
    std::size_t dims[2] = {v.size(), 1};
    write(Mat_VarCreate(var_name(name).c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, v.data(), 0),
          name);
  }
  void scalar(const std::string& name, double v) { column(name, {v}); }
  void text(const std::string& name, const std::string& s) {
    std::size_t dims[2] = {1, s.size()};
    write(Mat_VarCreate(var_name(name).c_str(), MAT_C_CHAR, MAT_T_UINT8, 2, dims,
                        const_cast<char*>(s.data()), 0),
          name);
  }
  void close() {
    if (mat_ && Mat_Close(mat_) != 0) {
      mat_ = nullptr;
      throw std::runtime_error("cannot finish the .mat file " + path_);
    }
    mat_ = nullptr;
    verify();
  }

 private:
  void write(matvar_t* v, const std::string& name) {
    if (!v) throw std::runtime_error("cannot create .mat variable " + name);
    const int rc = Mat_VarWrite(mat_, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
    if (rc != 0) throw std::runtime_error("cannot write .mat variable " + name + " to " + path_);
    ++variables_;
  }
  // libmatio writes through a buffered FILE and does not report every failed write (a full
  // disk can leave a short file with every call returning 0): the file as written is read
  // back. Level 5, uncompressed: a 128-byte header, then one element per variable, a tag (type,
  // byte count; 4 bytes each, little-endian) and its bytes padded to 8; the last must end at the
  // end of the file.
  void verify() const {
    const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error("cannot read back the .mat file " + path_);
    struct stat st {};
    const bool have_size = ::fstat(fd, &st) == 0;
    const auto size = static_cast<std::uint64_t>(st.st_size);
    std::uint64_t at = 128;
    std::size_t count = 0;
    bool ok = have_size && size >= at;
    while (ok && at < size) {
      unsigned char tag[8];
      if (::pread(fd, tag, sizeof tag, static_cast<off_t>(at)) != 8) {
        ok = false;
        break;
      }
      const std::uint64_t type = tag[0] | tag[1] << 8 | tag[2] << 16 | std::uint64_t{tag[3]} << 24;
      const std::uint64_t bytes = tag[4] | tag[5] << 8 | tag[6] << 16 | std::uint64_t{tag[7]} << 24;
      constexpr std::uint64_t kMiMatrix = 14;
      ok = type == kMiMatrix;
      at += 8 + (bytes + 7) / 8 * 8;
      ++count;
    }
    ::close(fd);
    if (!ok || at != size || count != variables_) {
      throw std::runtime_error("the .mat file " + path_ + " is incomplete as written (" +
                               std::to_string(size) + " bytes, " + std::to_string(count) + " of " +
                               std::to_string(variables_) +
                               " variables whole): the device is full or failing?");
    }
  }
  std::string path_;
  mat_t* mat_ = nullptr;
  std::size_t variables_ = 0;
};

}  // namespace

std::string mat_header_text() {
  return "MATLAB 5.0 MAT-file, written by smlc (sliding-mode based learning control); "
         "fixed header for reproducible bytes";
}

namespace {

// The .mat of a run written to `path` (created or truncated).
void write_mat(const analysis::RunResults& run, const std::string& path) {
  MatFile m(path);
  const auto n = run.sim.time_s.size();
  m.column("t_s", run.sim.time_s);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A trace cut short by a divergence is padded with NaN (a copy); a complete one is written
  // as it is (no copy: a long run's traces are most of its memory).
  std::vector<double> pad;
  auto padded = [&](const std::vector<double>& v) -> const std::vector<double>& {
    if (v.size() == n) return v;
    pad.assign(n, nan);
    std::copy(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(std::min(v.size(), n)),
              pad.begin());
    return pad;
  };
  for (std::size_t i = 0; i < run.controllers.size(); ++i) {
    const auto& c = run.controllers[i];
    const sim::Trace& t = run.sim.controllers[i].trace;
    for (const auto& sig : run.info.record_signals) {
      if (sig == "e") m.column("e_" + c.name + "_um", padded(t.e_um));
      if (sig == "u") m.column("u_" + c.name + "_a", padded(t.u_a));
      if (sig == "w" && c.learning) m.column("w_" + c.name + "_a", padded(t.w_a));
      if (sig == "s") m.column("s_" + c.name + "_um_per_s", padded(t.s));
      if (sig == "y") m.column("y_" + c.name + "_um", padded(t.y_um));
    }
    m.column("period_rms_" + c.name + "_um", c.metrics.period_rms_um);
    m.scalar("steady_rms_" + c.name + "_um", c.metrics.steady_rms_um.value_or(nan));
    m.scalar("u_rms_" + c.name + "_a", c.metrics.u_rms_a.value_or(nan));
    m.scalar("u_peak_" + c.name + "_a", c.metrics.u_peak_a.value_or(nan));
    if (!c.psd.density.empty()) m.column("psd_" + c.name + "_um2_per_hz", c.psd.density);
  }
  for (const auto& c : run.controllers) {
    if (!c.psd.frequency_hz.empty()) {
      m.column("psd_f_hz", c.psd.frequency_hz);
      break;
    }
  }
  m.text("summary_json", summary_json(run));
  m.close();
}

}  // namespace

void write_mat_file(const analysis::RunResults& run, const std::filesystem::path& path) {
  write_file_atomic_via(path, [&](const std::string& tmp) { write_mat(run, tmp); });
}

std::string mat_bytes(const analysis::RunResults& run) {
  std::string tmpl = (std::filesystem::temp_directory_path() / "smlc-mat-XXXXXX").string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw std::runtime_error("cannot create a temporary file for the .mat export");
  ::close(fd);
  const std::string path = tmpl;
  try {
    write_mat(run, path);
    // Our own file: read whole (read_text_file's 64 MiB guard is for user inputs).
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw std::runtime_error("cannot read back the temporary .mat file " + path);
    std::filesystem::remove(path);
    return bytes;
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    throw;
  }
}

}  // namespace smlc::io
