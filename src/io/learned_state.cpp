#include "smlc/io/learned_state.hpp"

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "smlc/control/problem.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/io/files.hpp"

namespace smlc::io {

namespace {

constexpr const char* kMagic = "smlc-learned-state";
constexpr int kVersion = 1;

std::string num(double v) { return format_value(v); }

const char* norm_name(KernelNormalization k) {
  return k == KernelNormalization::kPeakOne ? "peak_one" : "unit_area";
}

/// Splits a text into lines (without the newline) and remembers where each starts.
struct Lines {
  std::vector<std::string_view> text;
  std::vector<std::size_t> offset;
};
Lines split_lines(std::string_view s) {
  Lines out;
  std::size_t start = 0;
  while (start < s.size()) {
    std::size_t end = s.find('\n', start);
    if (end == std::string_view::npos) end = s.size();
    out.text.push_back(s.substr(start, end - start));
    out.offset.push_back(start);
    start = end + 1;
  }
  return out;
}

class Parser {
 public:
  Parser(const Lines& lines, std::size_t count, const std::string& source)
      : lines_(lines), count_(count), source_(source) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw LearnedStateError("learned state " + source_ + ":" + std::to_string(reported_ + 1) +
                            ": " + what);
  }

  /// The next line's words; its first word must be `key`.
  std::vector<std::string> expect(const std::string& key, std::size_t words) {
    reported_ = line_;
    if (line_ >= count_) fail("missing line '" + key + "' (file truncated?)");
    std::istringstream in{std::string(lines_.text[line_])};
    std::vector<std::string> w;
    for (std::string x; in >> x;) w.push_back(x);
    if (w.empty() || w[0] != key) {
      fail("expected '" + key + "', found '" + std::string(lines_.text[line_]) + "'");
    }
    if (w.size() != words + 1) {
      fail("'" + key + "' needs " + std::to_string(words) + " value(s), found " +
           std::to_string(w.size() - 1));
    }
    ++line_;
    return w;
  }

  double real(const std::string& word) const {
    const char* b = word.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(b, &end);
    if (end == b || *end != '\0') fail("'" + word + "' is not a number");
    return v;
  }
  std::uint64_t uint(const std::string& word, int base = 10) const {
    const char* b = word.c_str();
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(b, &end, base);
    if (end == b || *end != '\0' || errno == ERANGE || word[0] == '-') {
      fail("'" + word + "' is not an unsigned integer");
    }
    return v;
  }
  int positive_int(const std::string& word, int max) const {
    const std::uint64_t v = uint(word);
    if (v < 1 || v > static_cast<std::uint64_t>(max)) {
      fail("'" + word + "' must be an integer in [1, " + std::to_string(max) + "]");
    }
    return static_cast<int>(v);
  }
  std::size_t line() const { return line_; }
  /// Whether the next line's first word is `key` (an optional line).
  [[nodiscard]] bool next_is(const std::string& key) const {
    if (line_ >= count_) return false;
    const std::string_view l = lines_.text[line_];
    return l.substr(0, key.size()) == key && l.size() > key.size() && l[key.size()] == ' ';
  }

 private:
  const Lines& lines_;
  std::size_t count_;
  const std::string& source_;
  std::size_t line_ = 0;
  std::size_t reported_ = 0;  // the line that messages name (the one being read)
};

}  // namespace

std::string hex64(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
  return buf;
}

std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char b : bytes) {
    h ^= b;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::uint64_t learned_state_fingerprint(const LearnedState& s) {
  char sp[40];
  std::snprintf(sp, sizeof sp, "%.12g", s.sp_over_h);
  const std::string text = "K=" + num(s.K) + ";Lambda=" + num(s.Lambda) + ";Gamma=" + num(s.Gamma) +
                           ";Q=" + num(s.Q) + ";KL=" + num(s.KL) +
                           ";kernel_normalization=" + norm_name(s.kernel_normalization) +
                           ";sp_over_h=" + sp + ";plant=" + hex64(s.plant_hash) +
                           // Only a Fourier basis adds its name: hat files keep their bytes.
                           (s.basis == BasisKind::kFourier ? ";basis=fourier" : "");
  return fnv1a64(text);
}

std::string serialize_learned_state(const LearnedState& s) {
  std::string o;
  auto line = [&o](const std::string& l) { o += l + '\n'; };
  line(std::string(kMagic) + " " + std::to_string(kVersion));
  line("dof " + std::to_string(s.dof));
  line("N " + std::to_string(s.n));
  line("period_s " + num(s.period_s));
  line("sample_time_s " + num(s.sample_time_s));
  line("K " + num(s.K));
  line("Lambda " + num(s.Lambda));
  line("Gamma " + num(s.Gamma));
  line("Q " + num(s.Q));
  line("KL " + num(s.KL));
  line(std::string("kernel_normalization ") + norm_name(s.kernel_normalization));
  if (s.basis == BasisKind::kFourier) line("basis fourier");  // absent: the hats
  line("sp_over_h " + num(s.sp_over_h));
  line("norm_scale " + num(s.norm_scale));
  line("plant_fnv1a64 " + hex64(s.plant_hash));
  line("fingerprint " + hex64(s.fingerprint));
  line("clock " + std::string(s.clock.rational ? "rational" : "fixed") + " " +
       std::to_string(s.clock.p) + " " + std::to_string(s.clock.q) + " " +
       std::to_string(s.clock.residue) + " " + std::to_string(s.clock.acc) + " " +
       std::to_string(s.clock.inc));
  for (int d = 0; d < s.dof; ++d) {
    line("surface " + std::to_string(d) + " " + num(s.e_prev[d]) + " " + num(s.integral[d]) + " " +
         std::to_string(s.restart_derivative[d]) + " " + num(s.feedback_hold[d]) + " " +
         num(s.s_hold[d]));
  }
  for (int i = 0; i < s.n; ++i) {
    std::string l = "c ";
    l += std::to_string(i);
    for (int d = 0; d < s.dof; ++d) {
      l += ' ';  // appended piecewise: GCC 12 -O3 warns falsely (-Wrestrict) on " " + string
      l += num(s.coefficients[static_cast<std::size_t>(i) * s.dof + d]);
    }
    line(l);
  }
  line("checksum fnv1a64 " + hex64(fnv1a64(o)));
  return o;
}

namespace {

// Every value of a parsed state checked as the scenario loader checks a controller's keys (the
// gains, T, N, sp and dt by find_problems), and the learned values for being finite and within
// stated bounds: a file with a valid checksum can still carry NaN or 1e308. Every problem is
// listed, each with its field, its value and the rule.
void check_values(const LearnedState& s, const std::string& source) {
  std::vector<std::string> bad;
  SmlcConfig cfg;
  cfg.K = s.K;
  cfg.Lambda = s.Lambda;
  cfg.Gamma = s.Gamma;
  cfg.Q = s.Q;
  cfg.KL = s.KL;
  cfg.N = s.n;
  cfg.period_s = s.period_s;
  cfg.kernel_normalization = s.kernel_normalization;
  cfg.basis = s.basis;
  cfg.allow_undersampled_basis = true;  // the file's N was accepted when it was learned
  cfg.sp_s = std::isfinite(s.sp_over_h) && s.sp_over_h >= 0 && s.n > 0
                 ? s.sp_over_h * s.period_s / s.n
                 : std::numeric_limits<double>::quiet_NaN();
  for (const Problem& p : find_problems(cfg, s.sample_time_s, "")) {
    if (p.severity != Problem::Severity::kError) continue;
    bad.push_back(p.key == "sp_s" ? "sp_over_h = " + format_value(s.sp_over_h) +
                                        ": must be a finite number >= 0 with sp = sp_over_h T/N "
                                        "<= T (the kernel span of Fig. 4)"
                                  : p.to_string());
  }
  if (!(std::isfinite(s.sample_time_s) && s.sample_time_s > 0) &&
      std::none_of(bad.begin(), bad.end(),
                   [](const std::string& b) { return b.rfind("sample_time_s", 0) == 0; })) {
    bad.push_back("sample_time_s = " + format_value(s.sample_time_s) +
                  ": must be a finite number > 0 s (the controller's sample time dt)");
  }
  // T/dt samples per period: the phase clock's 64-bit fixed-point increment 2^64 dt/T keeps at
  // least 2^24 steps of resolution up to 1e12.
  constexpr double kMaxSamplesPerPeriod = 1e12;
  if (std::isfinite(s.period_s) && s.period_s > 0 && std::isfinite(s.sample_time_s) &&
      s.sample_time_s > 0 && !(s.period_s / s.sample_time_s <= kMaxSamplesPerPeriod)) {
    bad.push_back("period_s = " + format_value(s.period_s) +
                  ": T/dt = " + format_value(s.period_s / s.sample_time_s) +
                  " samples per period must be <= 1e12 (the phase clock's resolution)");
  }
  // The learned feedforward w~ = sum c_i z_i, z_i of size norm_scale: c_i norm_scale is in A.
  // 1e6 A bounds a corrupted or overflowing table, five orders above any servo's current.
  constexpr double kMaxFeedforwardA = 1e6;
  std::size_t shown = 0, count = 0;
  for (std::size_t i = 0; i < s.coefficients.size(); ++i) {
    const double c = s.coefficients[i];
    if (std::isfinite(c) && std::abs(c) * s.norm_scale <= kMaxFeedforwardA) continue;
    ++count;
    if (shown++ < 5) {
      bad.push_back("c " + std::to_string(i / static_cast<std::size_t>(s.dof)) + " = " +
                    format_value(c) + ": a coefficient must be finite with |c| x norm_scale <= " +
                    "1e6 A (the learned feedforward, Eq. 11)");
    }
  }
  if (count > shown) {
    bad.push_back("and " + std::to_string(count - shown) + " more coefficients out of range");
  }
  // The sliding surface of Eq. (8) and the held outputs: finite, and within 1e12 of their unit
  // (um, um s, A, um/s): beyond that the next step overflows or outputs a current no drive has.
  constexpr double kMaxSurface = 1e12;
  const auto surface = [&](const char* what, const std::vector<double>& v, double max) {
    for (std::size_t d = 0; d < v.size(); ++d) {
      if (std::isfinite(v[d]) && std::abs(v[d]) <= max) continue;
      bad.push_back(std::string("surface ") + std::to_string(d) + " " + what + " = " +
                    format_value(v[d]) + ": must be finite with magnitude <= " + format_value(max));
    }
  };
  surface("e_prev (um)", s.e_prev, kMaxSurface);
  surface("integral (um s)", s.integral, kMaxSurface);
  surface("feedback_hold (A)", s.feedback_hold, kMaxFeedforwardA);
  surface("s_hold (um/s)", s.s_hold, kMaxSurface);
  if (bad.empty()) return;
  std::string msg = "learned state " + source + ": " + std::to_string(bad.size()) +
                    (bad.size() == 1 ? " value" : " values") +
                    " out of range (the checksum is valid: written so, or by another tool); "
                    "nothing restored:";
  for (const std::string& b : bad) msg += "\n  " + b;
  throw LearnedStateError(msg);
}

}  // namespace

LearnedState parse_learned_state(std::string_view text, const std::string& source) {
  const Lines lines = split_lines(text);
  if (lines.text.empty()) throw LearnedStateError("learned state " + source + ": empty file");
  // The checksum first: a corrupted file is reported as such, not as its first odd value.
  const std::size_t last = lines.text.size() - 1;
  const std::string_view tail = lines.text[last];
  const std::string prefix = "checksum fnv1a64 ";
  if (tail.substr(0, prefix.size()) != prefix) {
    throw LearnedStateError("learned state " + source +
                            ": no checksum line at the end (truncated or not a learned-state "
                            "file)");
  }
  if (text.back() != '\n') {
    throw LearnedStateError("learned state " + source + ": truncated (no final newline)");
  }
  const std::uint64_t actual = fnv1a64(text.substr(0, lines.offset[last]));
  const std::string stored(tail.substr(prefix.size()));
  if (stored != hex64(actual)) {
    throw LearnedStateError("learned state " + source + ": checksum mismatch (file says " + stored +
                            ", content hashes to " + hex64(actual) + "): the file is corrupted");
  }
  Parser p(lines, last, source);
  LearnedState s;
  {
    const auto w = p.expect(kMagic, 1);
    const std::uint64_t v = p.uint(w[1]);
    if (v != static_cast<std::uint64_t>(kVersion)) {
      p.fail("format version " + w[1] + " is not supported (this smlc reads version " +
             std::to_string(kVersion) + ")");
    }
    s.version = kVersion;
  }
  s.dof = p.positive_int(p.expect("dof", 1)[1], 64);
  s.n = p.positive_int(p.expect("N", 1)[1], 1 << 28);
  s.period_s = p.real(p.expect("period_s", 1)[1]);
  s.sample_time_s = p.real(p.expect("sample_time_s", 1)[1]);
  s.K = p.real(p.expect("K", 1)[1]);
  s.Lambda = p.real(p.expect("Lambda", 1)[1]);
  s.Gamma = p.real(p.expect("Gamma", 1)[1]);
  s.Q = p.real(p.expect("Q", 1)[1]);
  s.KL = p.real(p.expect("KL", 1)[1]);
  {
    const std::string k = p.expect("kernel_normalization", 1)[1];
    if (k == "unit_area") {
      s.kernel_normalization = KernelNormalization::kUnitArea;
    } else if (k == "peak_one") {
      s.kernel_normalization = KernelNormalization::kPeakOne;
    } else {
      p.fail("kernel_normalization '" + k + "' must be unit_area or peak_one");
    }
  }
  if (p.next_is("basis")) {  // optional (files of the hat basis have no such line)
    const std::string b = p.expect("basis", 1)[1];
    if (b != "fourier") p.fail("basis '" + b + "' must be fourier (the hats have no basis line)");
    s.basis = BasisKind::kFourier;
  }
  s.sp_over_h = p.real(p.expect("sp_over_h", 1)[1]);
  s.norm_scale = p.real(p.expect("norm_scale", 1)[1]);
  if (!(s.norm_scale > 0) || !std::isfinite(s.norm_scale)) p.fail("norm_scale must be > 0");
  s.plant_hash = p.uint(p.expect("plant_fnv1a64", 1)[1], 16);
  s.fingerprint = p.uint(p.expect("fingerprint", 1)[1], 16);
  if (s.fingerprint != learned_state_fingerprint(s)) {
    p.fail("fingerprint does not match the gains and plant stored in the file");
  }
  {
    const auto w = p.expect("clock", 6);
    if (w[1] != "rational" && w[1] != "fixed") p.fail("clock must be 'rational' or 'fixed'");
    s.clock.rational = w[1] == "rational";
    s.clock.p = p.uint(w[2]);
    s.clock.q = p.uint(w[3]);
    s.clock.residue = p.uint(w[4]);
    s.clock.acc = p.uint(w[5]);
    s.clock.inc = p.uint(w[6]);
    if (s.clock.rational && (s.clock.p == 0 || s.clock.residue >= s.clock.p)) {
      p.fail("rational clock needs 0 <= residue < p and p > 0");
    }
  }
  for (int d = 0; d < s.dof; ++d) {
    const auto w = p.expect("surface", 6);
    if (p.uint(w[1]) != static_cast<std::uint64_t>(d)) p.fail("surface index out of order");
    s.e_prev.push_back(p.real(w[2]));
    s.integral.push_back(p.real(w[3]));
    const std::uint64_t r = p.uint(w[4]);
    if (r > 1) p.fail("restart flag must be 0 or 1");
    s.restart_derivative.push_back(static_cast<int>(r));
    s.feedback_hold.push_back(p.real(w[5]));
    s.s_hold.push_back(p.real(w[6]));
  }
  s.coefficients.reserve(static_cast<std::size_t>(s.n) * s.dof);
  for (int i = 0; i < s.n; ++i) {
    const auto w = p.expect("c", static_cast<std::size_t>(s.dof) + 1);
    if (p.uint(w[1]) != static_cast<std::uint64_t>(i)) p.fail("coefficient index out of order");
    for (int d = 0; d < s.dof; ++d) s.coefficients.push_back(p.real(w[2 + d]));
  }
  if (p.line() != last) {
    throw LearnedStateError("learned state " + source + ":" + std::to_string(p.line() + 1) +
                            ": unexpected extra line before the checksum");
  }
  check_values(s, source);
  return s;
}

std::string check_compatible(const LearnedState& saved, const LearnedState& cur,
                             const std::string& source) {
  std::vector<std::string> diffs;
  auto differ_num = [&](const char* name, double file, double ctrl) {
    if (format_value(file) != format_value(ctrl)) {
      diffs.push_back(std::string(name) + ": file " + format_value(file) + ", controller " +
                      format_value(ctrl));
    }
  };
  if (saved.dof != cur.dof) {
    diffs.push_back("Dof: file " + std::to_string(saved.dof) + ", controller " +
                    std::to_string(cur.dof));
  }
  if (saved.n != cur.n) {
    diffs.push_back("N: file " + std::to_string(saved.n) + ", controller " + std::to_string(cur.n));
  }
  differ_num("sample_time_s", saved.sample_time_s, cur.sample_time_s);
  if (saved.plant_hash != cur.plant_hash) {
    diffs.push_back("plant: file fnv1a64 " + hex64(saved.plant_hash) + ", controller " +
                    hex64(cur.plant_hash) + " (learned on another plant description)");
  }
  differ_num("K", saved.K, cur.K);
  differ_num("Lambda", saved.Lambda, cur.Lambda);
  differ_num("Gamma", saved.Gamma, cur.Gamma);
  differ_num("Q", saved.Q, cur.Q);
  differ_num("KL", saved.KL, cur.KL);
  if (saved.basis != cur.basis) {
    const auto name = [](BasisKind b) { return b == BasisKind::kFourier ? "fourier" : "hat"; };
    diffs.push_back(std::string("basis: file ") + name(saved.basis) + ", controller " +
                    name(cur.basis));
  }
  if (saved.kernel_normalization != cur.kernel_normalization) {
    diffs.push_back(std::string("kernel_normalization: file ") +
                    norm_name(saved.kernel_normalization) + ", controller " +
                    norm_name(cur.kernel_normalization));
  }
  // sp/h is a ratio recomputed from sp_s, T and N: equal to 1e-9 is the same kernel.
  if (!(std::abs(saved.sp_over_h - cur.sp_over_h) <= 1e-9 * std::max(1.0, cur.sp_over_h))) {
    diffs.push_back("sp/h: file " + format_value(saved.sp_over_h) + ", controller " +
                    format_value(cur.sp_over_h));
  }
  if (diffs.empty() && saved.fingerprint != cur.fingerprint) {
    diffs.push_back("fingerprint: file " + hex64(saved.fingerprint) + ", controller " +
                    hex64(cur.fingerprint));
  }
  if (!diffs.empty()) {
    std::string msg =
        "learned state " + source + " does not fit this controller; nothing restored. Differences:";
    for (const std::string& d : diffs) msg += "\n  " + d;
    throw LearnedStateError(msg);
  }
  if (format_value(saved.period_s) == format_value(cur.period_s)) return "";
  std::string note = "period changed from T = " + format_value(saved.period_s) +
                     " s to T = " + format_value(cur.period_s) +
                     " s: the coefficients were carried over on the normalised periodic axis";
  if (saved.norm_scale != cur.norm_scale) {
    note += " and rescaled by " + format_value(saved.norm_scale / cur.norm_scale) +
            " (peak-one kernel area sp/2) so that the learned feedforward is unchanged";
  }
  return note;
}

void write_learned_state_file(const std::filesystem::path& path, const LearnedState& state) {
  write_file_atomic(path, serialize_learned_state(state));
}

LearnedState read_learned_state_file(const std::filesystem::path& path) {
  std::string text;
  try {
    text = read_text_file(path);
  } catch (const std::exception& e) {
    throw LearnedStateError(std::string("learned state: ") + e.what());
  }
  return parse_learned_state(text, path.string());
}

}  // namespace smlc::io
