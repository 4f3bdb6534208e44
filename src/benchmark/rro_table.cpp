// The IEEJ benchmark's RRO table: a seeded generator with the public table's statistics, and
// the loader of the user's own table (.mat via libmatio, CSV, TOML).
#include <matio.h>
#include <toml++/toml.h>

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

#include "smlc/benchmark/ieej.hpp"
#include "smlc/disturbance/random.hpp"
#include "smlc/io/files.hpp"

namespace smlc::ieej {

namespace {

constexpr int kHalf = kSectors / 2;  // 110: the Nyquist bin (13.2 kHz)
constexpr double kRevolutionHz = kRpm / 60.0;

// The band (0..6) of DFT bin k: the number of edges at or below its frequency.
int band_of(int k) {
  const double f = k * kRevolutionHz;
  int b = 0;
  while (b < static_cast<int>(kRroBandEdgesHz.size()) && f >= kRroBandEdgesHz[b]) ++b;
  return b;
}

[[noreturn]] void bad_table(const std::filesystem::path& path, const std::string& what) {
  throw std::invalid_argument("rro table " + path.string() + ": " + what);
}

std::vector<double> checked(const std::filesystem::path& path, std::vector<double> v,
                            const std::string& where) {
  if (v.size() != static_cast<std::size_t>(kSectors)) {
    bad_table(path, where + " has " + std::to_string(v.size()) +
                        " values: must have exactly 220 (one per servo sector, in tracks)");
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      bad_table(path, where + " value " + std::to_string(i + 1) +
                          " is not finite: every value "
                          "must be a finite number of tracks");
    }
  }
  return v;
}

struct MatCloser {
  mat_t* m;
  ~MatCloser() {
    if (m) Mat_Close(m);
  }
};
struct VarFree {
  matvar_t* v;
  ~VarFree() {
    if (v) Mat_VarFree(v);
  }
};

std::vector<double> load_mat(const std::filesystem::path& path) {
  MatCloser mat{Mat_Open(path.c_str(), MAT_ACC_RDONLY)};
  if (!mat.m) bad_table(path, "cannot be opened as a MATLAB .mat file (libmatio)");
  VarFree var{Mat_VarRead(mat.m, "RROSequence")};
  if (!var.v) {
    std::string names;
    Mat_Rewind(mat.m);
    while (matvar_t* info = Mat_VarReadNextInfo(mat.m)) {
      if (info->name) names += (names.empty() ? "" : ", ") + std::string(info->name);
      Mat_VarFree(info);
    }
    bad_table(path, "has no variable RROSequence (variables found: " +
                        (names.empty() ? std::string("none") : names) +
                        "): the benchmark's table is the variable RROSequence, 220 values");
  }
  if (var.v->isComplex || var.v->data == nullptr ||
      (var.v->class_type != MAT_C_DOUBLE && var.v->class_type != MAT_C_SINGLE)) {
    bad_table(path, "variable RROSequence is not a real double or single array");
  }
  std::size_t n = 1;
  for (int d = 0; d < var.v->rank; ++d) n *= var.v->dims[d];
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = var.v->class_type == MAT_C_DOUBLE ? static_cast<const double*>(var.v->data)[i]
                                             : static_cast<const float*>(var.v->data)[i];
  }
  return checked(path, std::move(v), "variable RROSequence");
}

std::vector<double> load_csv(const std::filesystem::path& path) {
  std::istringstream in(io::read_text_file(path));
  std::vector<double> v;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    for (char& c : line) {
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    }
    std::istringstream items(line);
    std::string item;
    while (items >> item) {
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(item, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != item.size()) {
        bad_table(path, "line " + std::to_string(line_no) + ": \"" + item +
                            "\" is not a number (a CSV table holds 220 numbers in tracks)");
      }
      v.push_back(x);
    }
  }
  return checked(path, std::move(v), "the CSV");
}

std::vector<double> load_toml(const std::filesystem::path& path) {
  toml::table t;
  try {
    t = toml::parse(io::read_text_file(path), path.string());
  } catch (const toml::parse_error& e) {
    bad_table(path, std::string("is not valid TOML: ") + std::string(e.description()));
  }
  const toml::array* a = t["RROSequence"].as_array();
  if (!a) {
    bad_table(path, "has no array RROSequence: write RROSequence = [ ... 220 values in tracks ]");
  }
  std::vector<double> v;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const auto x = (*a)[i].value<double>();
    if (!x) {
      bad_table(path, "RROSequence[" + std::to_string(i) + "] is not a number");
    }
    v.push_back(*x);
  }
  return checked(path, std::move(v), "RROSequence");
}

}  // namespace

std::vector<double> generate_rro_table(std::uint64_t seed) {
  std::array<double, kRroCumulativeFraction.size() + 1> band_var{};
  double prev = 0;
  for (std::size_t b = 0; b < kRroCumulativeFraction.size(); ++b) {
    band_var[b] = kRroCumulativeFraction[b] - prev;
    prev = kRroCumulativeFraction[b];
  }
  band_var.back() = 1.0 - prev;
  std::array<int, band_var.size()> bins{};
  for (int k = 1; k <= kHalf; ++k) ++bins[static_cast<std::size_t>(band_of(k))];
  PortableNormal rng(derive_seed(seed, 0x52524f));  // "RRO"
  std::vector<double> x(kSectors, 0.0);
  const double var_total = kRroTableSigma * kRroTableSigma;
  for (int k = 1; k <= kHalf; ++k) {
    const std::size_t b = static_cast<std::size_t>(band_of(k));
    const double var_k = var_total * band_var[b] / bins[b];  // variance carried by bin k
    const double phase = 2.0 * M_PI * rng.uniform();
    if (k == kHalf) {
      // The Nyquist term (-1)^n a has variance a^2: its sign is the random part.
      const double a = std::sqrt(var_k) * (std::cos(phase) >= 0 ? 1.0 : -1.0);
      for (int n = 0; n < kSectors; ++n) x[n] += (n % 2 == 0 ? a : -a);
    } else {
      const double a = std::sqrt(2.0 * var_k);  // a cos(.) has variance a^2 / 2
      for (int n = 0; n < kSectors; ++n) {
        x[n] += a * std::cos(2.0 * M_PI * k * n / kSectors + phase);
      }
    }
  }
  // Rounding only: the mean is 0 and sigma 0.0144 by construction; make them exact.
  double mean = 0;
  for (double v : x) mean += v / kSectors;
  double var = 0;
  for (double& v : x) {
    v -= mean;
    var += v * v / kSectors;
  }
  const double scale = kRroTableSigma / std::sqrt(var);
  for (double& v : x) v *= scale;
  return x;
}

std::vector<double> load_rro_table(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (!std::filesystem::is_regular_file(path)) {
    bad_table(path, "does not exist or is not a file");
  }
  if (ext == ".mat") return load_mat(path);
  if (ext == ".csv" || ext == ".txt") return load_csv(path);
  if (ext == ".toml") return load_toml(path);
  bad_table(path, "extension \"" + ext +
                      "\": must be .mat (variable RROSequence), .csv (or .txt) or .toml "
                      "(RROSequence = [...])");
}

std::vector<double> variance_fraction_below(const std::vector<double>& table,
                                            const std::vector<double>& freqs_hz) {
  const int n = static_cast<int>(table.size());
  std::vector<double> power(static_cast<std::size_t>(n / 2 + 1), 0.0);
  double total = 0;
  for (int k = 1; k <= n / 2; ++k) {
    std::complex<double> s = 0;
    for (int j = 0; j < n; ++j) {
      s += table[j] * std::polar(1.0, -2.0 * M_PI * k * j / n);
    }
    const double p = std::norm(s) * ((2 * k == n) ? 1.0 : 2.0);
    power[static_cast<std::size_t>(k)] = p;
    total += p;
  }
  std::vector<double> out;
  for (double f : freqs_hz) {
    double below = 0;
    for (int k = 1; k <= n / 2; ++k) {
      if (k * kRevolutionHz < f) below += power[static_cast<std::size_t>(k)];
    }
    out.push_back(total > 0 ? below / total : 0.0);
  }
  return out;
}

}  // namespace smlc::ieej
