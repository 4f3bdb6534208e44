#include "smlc/io/peer_state.hpp"

#include <charconv>
#include <cmath>

#include "smlc/control/problem.hpp"

namespace smlc::io {

namespace {

constexpr const char* kMagic = "smlc-peer-state";
constexpr int kVersion = 1;

std::string num(double v) { return format_value(v); }

std::uint64_t fingerprint_of(const PeerState& s, const std::string& plant) {
  std::string t = s.kind + "|" + num(s.sample_time_s) + "|" + num(s.period_s) + "|";
  for (const auto& [k, v] : s.config) t += k + "=" + v + "|";
  return fnv1a64(t + plant);
}

// The lines of a text and a cursor, with errors naming the line.
struct Reader {
  std::vector<std::string> lines;
  std::size_t at = 0;
  std::string source;
  [[noreturn]] void fail(const std::string& why) const {
    throw LearnedStateError("peer state " + source + ": line " + std::to_string(at + 1) + ": " +
                            why);
  }
  std::vector<std::string> words(const std::string& key, std::size_t n) {
    if (at >= lines.size()) fail("missing '" + key + "' (truncated)");
    std::vector<std::string> w;
    std::size_t p = 0;
    const std::string& l = lines[at];
    while (p < l.size()) {
      const std::size_t q = l.find(' ', p);
      w.push_back(l.substr(p, q == std::string::npos ? std::string::npos : q - p));
      if (q == std::string::npos) break;
      p = q + 1;
    }
    if (w.empty() || w[0] != key) fail("expected '" + key + "', found '" + l + "'");
    if (w.size() != n + 1) fail("'" + key + "' takes " + std::to_string(n) + " values");
    ++at;
    return w;
  }
  double real(const std::string& t) const {
    double v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
      fail("'" + t + "' is not a finite number");
    }
    return v;
  }
  std::int64_t integer(const std::string& t, std::int64_t lo, std::int64_t hi) const {
    std::int64_t v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v < lo || v > hi) {
      fail("'" + t + "' is not an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    return v;
  }
  std::uint64_t u64(const std::string& t) const {
    std::uint64_t v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size()) fail("'" + t + "' is not unsigned");
    return v;
  }
};

PeerState header(const std::string& kind, double dt, double period) {
  PeerState s;
  s.kind = kind;
  s.sample_time_s = dt;
  s.period_s = period;
  return s;
}

// Every field of `saved` that differs from `current` (same kind), or "" when none.
std::string differences(const PeerState& saved, const PeerState& current) {
  std::string out;
  const auto diff = [&](const std::string& k, const std::string& a, const std::string& b) {
    if (a != b) out += "\n  " + k + ": file " + a + ", controller " + b;
  };
  diff("kind", saved.kind, current.kind);
  if (saved.kind != current.kind) return out;
  diff("sample_time_s", num(saved.sample_time_s), num(current.sample_time_s));
  diff("period_s", num(saved.period_s), num(current.period_s));
  for (std::size_t i = 0; i < current.config.size(); ++i) {
    const std::string& k = current.config[i].first;
    std::string a = "(absent)";
    for (const auto& [sk, sv] : saved.config) {
      if (sk == k) a = sv;
    }
    diff(k, a, current.config[i].second);
  }
  if (out.empty() && saved.fingerprint != current.fingerprint) {
    out += "\n  plant: learned on another plant (fingerprint " + hex64(saved.fingerprint) +
           ", this loop " + hex64(current.fingerprint) + ")";
  }
  return out;
}

}  // namespace

PeerState capture_peer_state(const RepetitiveController<double>& c, const std::string& plant) {
  const RepetitiveConfig& k = c.config();
  PeerState s = header("rc", c.sample_time_s(), k.period_s);
  s.config = {{"N", std::to_string(c.period_samples())},
              {"q_half_order", std::to_string(k.q_half_order)},
              {"q_cutoff_hz", num(k.q_cutoff_hz)},
              {"kr", num(k.kr)},
              {"lead_samples", std::to_string(k.lead_samples)}};
  s.fingerprint = fingerprint_of(s, plant);
  s.samples = c.sample_count();
  s.memory.assign(c.memory().begin(), c.memory().end());
  return s;
}

PeerState capture_peer_state(const AdaptiveFeedforwardController<double>& c,
                             const std::string& plant) {
  const AfcConfig& k = c.config();
  // The AFC keeps no dt apart from its phase clock, whose rate (p/q or the fixed-point
  // increment) stands for T/dt: compared on restoring.
  PeerState s = header("afc", 0.0, k.period_s);
  s.config.push_back({"count", std::to_string(k.count)});
  for (int i = 0; i < k.count; ++i) {
    const AfcHarmonic& h = k.harmonics[static_cast<std::size_t>(i)];
    s.config.push_back({"harmonic" + std::to_string(i),
                        std::to_string(h.order) + " " + num(h.mu) + " " + num(h.phase_rad)});
    s.a.push_back(c.cos_coefficients()[static_cast<std::size_t>(i)]);
    s.b.push_back(c.sin_coefficients()[static_cast<std::size_t>(i)]);
  }
  s.fingerprint = fingerprint_of(s, plant);
  s.clock = c.clock().raw();
  return s;
}

std::string serialize_peer_state(const PeerState& s) {
  std::string o;
  auto line = [&o](const std::string& l) { o += l + '\n'; };
  line(std::string(kMagic) + " " + std::to_string(kVersion));
  line("kind " + s.kind);
  line("sample_time_s " + num(s.sample_time_s));
  line("period_s " + num(s.period_s));
  line("fingerprint " + hex64(s.fingerprint));
  for (const auto& [k, v] : s.config) line("config " + k + " " + v);
  line("end_config");
  if (s.kind == "rc") {
    line("samples " + std::to_string(s.samples));
    line("memory " + std::to_string(s.memory.size()));
    for (std::size_t i = 0; i < s.memory.size(); ++i) {
      line("v " + std::to_string(i) + " " + num(s.memory[i]));
    }
  } else {
    line("clock " + std::string(s.clock.rational ? "rational" : "fixed") + " " +
         std::to_string(s.clock.p) + " " + std::to_string(s.clock.q) + " " +
         std::to_string(s.clock.residue) + " " + std::to_string(s.clock.acc) + " " +
         std::to_string(s.clock.inc));
    line("harmonics " + std::to_string(s.a.size()));
    for (std::size_t i = 0; i < s.a.size(); ++i) {
      line("h " + std::to_string(i) + " " + num(s.a[i]) + " " + num(s.b[i]));
    }
  }
  line("checksum fnv1a64 " + hex64(fnv1a64(o)));
  return o;
}

PeerState parse_peer_state(std::string_view text, const std::string& source) {
  Reader r;
  r.source = source;
  std::size_t p = 0, last_start = 0;
  while (p < text.size()) {
    const std::size_t q = text.find('\n', p);
    if (q == std::string_view::npos) {
      throw LearnedStateError("peer state " + source + ": truncated (no final newline)");
    }
    last_start = p;
    r.lines.emplace_back(text.substr(p, q - p));
    p = q + 1;
  }
  if (r.lines.empty()) throw LearnedStateError("peer state " + source + ": empty file");
  const std::string prefix = "checksum fnv1a64 ";
  const std::string& tail = r.lines.back();
  if (tail.rfind(prefix, 0) != 0) {
    throw LearnedStateError("peer state " + source +
                            ": no checksum line at the end (truncated or not a peer-state file)");
  }
  const std::string actual = hex64(fnv1a64(text.substr(0, last_start)));
  if (tail.substr(prefix.size()) != actual) {
    throw LearnedStateError("peer state " + source + ": checksum mismatch (file says " +
                            tail.substr(prefix.size()) + ", content hashes to " + actual +
                            "): the file is corrupted");
  }
  r.lines.pop_back();
  PeerState s;
  if (r.integer(r.words(kMagic, 1)[1], 0, 1 << 30) != kVersion) {
    r.at = 0;
    r.fail("format version " + r.lines[0].substr(std::string(kMagic).size() + 1) +
           " is not supported (this smlc reads version 1)");
  }
  s.kind = r.words("kind", 1)[1];
  if (s.kind != "rc" && s.kind != "afc") {
    --r.at;
    r.fail("kind '" + s.kind + "': must be rc or afc");
  }
  s.sample_time_s = r.real(r.words("sample_time_s", 1)[1]);
  s.period_s = r.real(r.words("period_s", 1)[1]);
  {
    const std::string f = r.words("fingerprint", 1)[1];
    std::uint64_t v = 0;
    const auto res = std::from_chars(f.data(), f.data() + f.size(), v, 16);
    if (res.ec != std::errc() || f.size() != 16) {
      --r.at;
      r.fail("fingerprint '" + f + "': 16 hex digits");
    }
    s.fingerprint = v;
  }
  while (r.at < r.lines.size() && r.lines[r.at].rfind("config ", 0) == 0) {
    const std::string& l = r.lines[r.at];
    const std::size_t sp = l.find(' ', 7);
    if (sp == std::string::npos) r.fail("config line without a value");
    s.config.push_back({l.substr(7, sp - 7), l.substr(sp + 1)});
    ++r.at;
  }
  (void)r.words("end_config", 0);
  if (s.kind == "rc") {
    s.samples = r.integer(r.words("samples", 1)[1], 0, INT64_MAX);
    const std::int64_t n = r.integer(r.words("memory", 1)[1], 1, std::int64_t{1} << 26);
    for (std::int64_t i = 0; i < n; ++i) {
      const auto w = r.words("v", 2);
      if (r.integer(w[1], i, i) != i) r.fail("index out of order");
      s.memory.push_back(r.real(w[2]));
    }
  } else {
    const auto w = r.words("clock", 6);
    if (w[1] != "rational" && w[1] != "fixed") r.fail("clock kind '" + w[1] + "'");
    s.clock = {w[1] == "rational", r.u64(w[2]), r.u64(w[3]), r.u64(w[4]), r.u64(w[5]), r.u64(w[6])};
    const std::int64_t n = r.integer(r.words("harmonics", 1)[1], 1, kMaxAfcHarmonics);
    for (std::int64_t i = 0; i < n; ++i) {
      const auto h = r.words("h", 3);
      if (r.integer(h[1], i, i) != i) r.fail("index out of order");
      s.a.push_back(r.real(h[2]));
      s.b.push_back(r.real(h[3]));
    }
  }
  if (r.at != r.lines.size()) r.fail("unexpected line '" + r.lines[r.at] + "'");
  return s;
}

void apply_peer_state(const PeerState& saved, RepetitiveController<double>& c,
                      const std::string& plant, const std::string& source) {
  const PeerState cur = capture_peer_state(c, plant);
  std::string d = differences(saved, cur);
  if (d.empty() && saved.memory.size() != cur.memory.size()) {
    d = "\n  memory: file " + std::to_string(saved.memory.size()) + " values, controller " +
        std::to_string(cur.memory.size());
  }
  if (!d.empty()) {
    throw LearnedStateError("peer state " + source + " does not fit this controller:" + d);
  }
  for (std::size_t i = 0; i < saved.memory.size(); ++i) c.memory()[i] = saved.memory[i];
  c.set_sample_count(saved.samples);
}

void apply_peer_state(const PeerState& saved, AdaptiveFeedforwardController<double>& c,
                      const std::string& plant, const std::string& source) {
  const PeerState cur = capture_peer_state(c, plant);
  std::string d = differences(saved, cur);
  if (d.empty() && saved.a.size() != cur.a.size()) {
    d = "\n  harmonics: file " + std::to_string(saved.a.size()) + ", controller " +
        std::to_string(cur.a.size());
  }
  if (d.empty() &&
      (saved.clock.p != cur.clock.p || saved.clock.q != cur.clock.q ||
       saved.clock.rational != cur.clock.rational || saved.clock.inc != cur.clock.inc)) {
    d = "\n  clock: the file's phase clock runs at another rate";
  }
  if (!d.empty()) {
    throw LearnedStateError("peer state " + source + " does not fit this controller:" + d);
  }
  for (std::size_t i = 0; i < saved.a.size(); ++i) {
    c.cos_coefficients()[i] = saved.a[i];
    c.sin_coefficients()[i] = saved.b[i];
  }
  c.clock().set_raw(saved.clock);
}

}  // namespace smlc::io
