// Scenario loading: parse (TOML or JSON) -> raw tree with positions -> overrides -> key check
// -> typed values with defaults -> cross-key rules -> plant and closed-loop checks.
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "detail.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/io/files.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/plant/ieej.hpp"
#include "smlc/scenario/keys.hpp"
#include "smlc/scenario/limits.hpp"
#include "smlc/scenario/scenario.hpp"
#include "smlc/sim/simulation.hpp"

namespace smlc::scenario {

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string ScenarioProblem::to_string() const {
  // Every part escaped (escape_control): file names, run names and values come from the user.
  std::string out = escape_control(file);
  if (line > 0) out += ":" + std::to_string(line) + ":" + std::to_string(column);
  if (!out.empty()) out += ": ";
  if (!run.empty()) out += "run " + escape_control(run) + ": ";
  if (problem.key.empty()) {
    return out + (problem.severity == Problem::Severity::kWarning ? "warning: " : "") +
           escape_control(problem.message);
  }
  return out + problem.to_string();
}

std::string LoadResult::problems_text() const {
  std::string out;
  for (const auto& p : problems) out += p.to_string() + "\n";
  return out;
}

std::string RunsLoadResult::problems_text() const {
  std::string out;
  for (const auto& p : problems) out += p.to_string() + "\n";
  return out;
}

std::string_view event_value_key(std::string_view kind) noexcept {
  if (kind == "sensor_dropout") return "samples";
  if (kind == "measurement_glitch") return "size_um";
  if (kind == "actuator_limit") return "limit_a";
  if (kind == "disturbance_scale") return "factor";
  if (kind == "disturbance_phase_jump") return "phase_rad";
  if (kind == "disturbance_frequency") return "f0_hz";
  if (kind == "controller_period") return "period_s";
  return "";
}

std::int64_t Scenario::ticks() const noexcept {
  // Whole samples covering the duration (20 periods at 100 kHz / 60 Hz: 33334 samples, so that
  // period 20, which ends at ceil(20 x 5000/3), is complete); 1e-9 absorbs rounding.
  return static_cast<std::int64_t>(std::ceil(duration_s * sample_rate_hz - 1e-9));
}

std::vector<double> Scenario::harmonic_frequencies_hz() const {
  std::vector<double> f;
  for (int h : disturbance.harmonic_orders) f.push_back(h * disturbance.f0_hz);
  return f;
}

namespace detail {

std::string value_text(const json& v) {
  if (v.is_number_float()) {
    // A float that prints like an integer keeps its point: N = 25.0 is not N = 25.
    std::string t = format_value(v.get<double>());
    if (t.find_first_of(".eni") == std::string::npos) t += ".0";
    return t;
  }
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + value_text(v[i]);
    return out + "]";
  }
  if (v.is_object()) return "{...}";
  return v.dump();
}

namespace {

// --- raw trees: nested JSON objects, with the position of every leaf

// Thrown by from_toml past kMaxNesting (the pre-scan refuses such text first; this bounds the
// recursion whatever the parser accepted).
struct TooDeep {
  int line, column;
};

// The source text of scalar values (numbers, booleans) as written, for messages.
struct RawCapture {
  const std::string& text;
  std::vector<std::size_t> line_starts;  // byte offset of each line (1-based lines)
  Raw& raw;
  RawCapture(const std::string& t, Raw& r) : text(t), raw(r) {
    line_starts = {0, 0};
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '\n') line_starts.push_back(i + 1);
    }
  }
  void take(const std::string& path, const toml::node& v) const {
    if (!(v.is_integer() || v.is_floating_point() || v.is_boolean())) return;
    const auto& src = v.source();
    if (src.begin.line == 0 || src.begin.line != src.end.line ||
        src.begin.line >= line_starts.size() || src.end.column <= src.begin.column) {
      return;
    }
    const std::size_t from = line_starts[src.begin.line] + src.begin.column - 1;
    const std::size_t len = src.end.column - src.begin.column;
    if (from + len > text.size() || len > 64) return;
    const std::string slice = text.substr(from, len);
    // Columns count characters: a multi-byte character earlier on the line would shift the
    // slice; only a slice that looks like a number or boolean is taken.
    if (slice.find_first_not_of("0123456789abcdefABCDEFxXoOinfatrulsE_+-.") != std::string::npos) {
      return;
    }
    raw[path] = slice;
  }
};

json from_toml(const toml::node& n, const std::string& path, Positions& pos, int depth = 0,
               const RawCapture* cap = nullptr) {
  const auto& src = n.source();
  if (depth > kMaxNesting) {
    throw TooDeep{static_cast<int>(src.begin.line), static_cast<int>(src.begin.column)};
  }
  if (src.begin.line > 0) {
    pos[path] = {static_cast<int>(src.begin.line), static_cast<int>(src.begin.column)};
  }
  if (const auto* t = n.as_table()) {
    json o = json::object();
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      const std::string sub = path.empty() ? key : path + "." + key;
      const auto& ks = k.source();
      if (ks.begin.line > 0) {
        pos[sub] = {static_cast<int>(ks.begin.line), static_cast<int>(ks.begin.column)};
      }
      if (cap) cap->take(sub, v);
      o[key] = from_toml(v, sub, pos, depth + 1, cap);
      if (ks.begin.line > 0) {
        pos[sub] = {static_cast<int>(ks.begin.line), static_cast<int>(ks.begin.column)};
      }
    }
    return o;
  }
  if (const auto* a = n.as_array()) {
    json arr = json::array();
    for (std::size_t i = 0; i < a->size(); ++i) {
      // Tables in an array ([[events]], [[runs]]) keep positions as path[1], path[2], ...
      if (a->get(i)->is_table()) {
        arr.push_back(
            from_toml(*a->get(i), path + "[" + std::to_string(i + 1) + "]", pos, depth + 1, cap));
        continue;
      }
      Positions ignore;
      arr.push_back(from_toml(*a->get(i), path, ignore, depth + 1));
    }
    return arr;
  }
  if (const auto* v = n.as_integer()) return json(v->get());
  if (const auto* v = n.as_floating_point()) return json(v->get());
  if (const auto* v = n.as_boolean()) return json(v->get());
  if (const auto* v = n.as_string()) return json(v->get());
  return json("<a date or time>");
}

}  // namespace

bool parse_text(const std::string& text, const std::string& label, bool is_json, json& out,
                Positions& pos, std::vector<ScenarioProblem>& problems, Raw* raw) {
  // Sizes first: nothing is parsed or allocated for a text beyond the limits.
  if (const auto limit = check_text_limits(text, is_json)) {
    problems.push_back(
        {{"", "", "not read: " + limit->message}, label, limit->line, limit->column});
    return false;
  }
  if (is_json) {
    try {
      out = json::parse(text);
    } catch (const json::exception& e) {  // parse_error, and out_of_range for 1e999
      problems.push_back({{"", "", std::string("cannot be parsed as JSON: ") + e.what()}, label});
      return false;
    }
    if (!out.is_object()) {
      problems.push_back(
          {{"", "", "must hold a JSON object (a scenario or a summary.json)"}, label});
      return false;
    }
    // A summary.json: its resolved configuration.
    if (out.contains("schema_version") && out.contains("config") && out["config"].is_object()) {
      json cfg = out["config"];
      out = cfg;
    }
    return true;
  }
  try {
    toml::table t = toml::parse(text, label);
    Raw ignore;
    const RawCapture cap(text, raw ? *raw : ignore);
    out = from_toml(t, "", pos, 0, raw ? &cap : nullptr);
    return true;
  } catch (const toml::parse_error& e) {
    problems.push_back(
        {{"", "", std::string("cannot be parsed as TOML: ") + std::string(e.description())},
         label,
         static_cast<int>(e.source().begin.line),
         static_cast<int>(e.source().begin.column)});
    return false;
  } catch (const TooDeep& e) {
    problems.push_back({{"", "",
                         "not read: nested more than " + std::to_string(kMaxNesting) +
                             " levels deep; the limit is " + std::to_string(kMaxNesting)},
                        label,
                        e.line,
                        e.column});
    return false;
  }
}

json parse_override_value(const std::string& text) {
  // apply_override refuses text beyond the limits or with a control character (a newline would
  // let "7\nseed=9" add a second key); this only parses one value.
  if (check_text_limits("v = " + text, false)) return json(text);
  try {
    toml::table t = toml::parse("v = " + text);
    Positions ignore;
    const json j = from_toml(t, "", ignore);
    if (j.size() == 1 && j.contains("v")) return j["v"];
  } catch (const toml::parse_error&) {
  } catch (const TooDeep&) {
  }
  return json(text);  // a bare word: a string (--set plant.type=ss)
}

}  // namespace detail

}  // namespace smlc::scenario

namespace smlc::scenario {
namespace {

using detail::Positions;
using detail::value_text;

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

// A name as a message shows it: quoted, control characters and bad UTF-8 escaped.
std::string quoted_name(const std::string& name) {
  return json(name).dump(-1, ' ', true, json::error_handler_t::replace);
}
// The same without the quotes (a name inside a dotted key).
std::string shown_name(const std::string& name) {
  const std::string q = quoted_name(name);
  return q.substr(1, q.size() - 2);
}

std::string article(std::string_view noun) {
  return std::string(std::string_view("aeiou").find(noun[0]) != std::string_view::npos ? "an "
                                                                                       : "a ") +
         std::string(noun);
}

// The doc of a key up to its first ':' or ';' (a short "what it is" for messages).
std::string short_doc(const KeySpec& s) {
  std::string d(s.doc);
  const auto cut = d.find_first_of(":;");
  if (cut != std::string::npos) d = d.substr(0, cut);
  return d;
}

bool type_ok(KeyType t, const json& v) {
  auto all = [&](auto pred) { return v.is_array() && std::all_of(v.begin(), v.end(), pred); };
  switch (t) {
    case KeyType::kBool:
      return v.is_boolean();
    case KeyType::kInt:
      return v.is_number_integer();
    case KeyType::kFloat:
      return v.is_number();
    case KeyType::kString:
      return v.is_string();
    case KeyType::kIntArray:
      return all([](const json& x) { return x.is_number_integer(); });
    case KeyType::kFloatArray:
      return all([](const json& x) { return x.is_number(); });
    case KeyType::kStringArray:
      return all([](const json& x) { return x.is_string(); });
    case KeyType::kMatrix:
      return all([](const json& row) {
        return row.is_array() &&
               std::all_of(row.begin(), row.end(), [](const json& x) { return x.is_number(); });
      });
  }
  return false;
}

const std::set<std::string> kTables = {"plant",  "disturbance", "sensor",  "actuator",    "record",
                                       "runout", "flutter",     "metrics", "controllers", "blocks"};

/// Where an override came from: the command line (--set) or a run's `set` in the file.
struct Origin {
  std::string file = "--set";
  int line = 0, column = 0;
};

class Loader {
 public:
  Loader(std::string label, fs::path base_dir)
      : label_(std::move(label)), base_(std::move(base_dir)) {}

  std::vector<ScenarioProblem> problems;
  json tree = json::object();
  Positions pos;
  detail::Raw raw;  // scalar values as the user wrote them (file or --set)

  /// The value of a given key as the user wrote it (else as value_text prints it).
  [[nodiscard]] std::string shown(const std::string& key) const {
    if (auto it = raw.find(key); it != raw.end()) return it->second;
    const json* v = find(key);
    return v ? value_text(*v) : "";
  }
  /// The same for a value find() does not reach (an entry of [[events]] or [[runs]]).
  [[nodiscard]] std::string shown(const std::string& key, const json& v) const {
    if (auto it = raw.find(key); it != raw.end()) return it->second;
    return value_text(v);
  }

  void add(const std::string& key, const std::string& value, const std::string& message,
           Problem::Severity sev = Problem::Severity::kError) {
    ScenarioProblem p{{key, value, message, sev}, label_};
    p.run = run_;
    if (auto o = overridden_.find(key); o != overridden_.end()) {
      p.file = o->second.file;
      p.line = o->second.line;
      p.column = o->second.column;
    } else {
      // The key's own position, else its nearest table's.
      std::string k = key;
      while (!k.empty()) {
        if (auto it = pos.find(k); it != pos.end()) {
          p.line = it->second.first;
          p.column = it->second.second;
          break;
        }
        const auto dot = k.rfind('.');
        k = dot == std::string::npos ? "" : k.substr(0, dot);
      }
    }
    problems.push_back(std::move(p));
  }

  void set_run(const std::string& name) { run_ = name; }

  void apply_override(const std::string& kv, const Origin& origin = {}) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      ScenarioProblem p{{"", "",
                         "--set \"" + kv +
                             "\": must be key=value (for example --set "
                             "controllers.smlc.KL=1e-3)"},
                        origin.file,
                        origin.line,
                        origin.column,
                        run_};
      problems.push_back(p);
      return;
    }
    std::string key = kv.substr(0, eq);
    key.erase(key.find_last_not_of(" \t") + 1);
    std::string text = kv.substr(eq + 1);
    text.erase(0, text.find_first_not_of(" \t"));
    // One --set is one key = value on one line: a newline (or another control character) in
    // it would be a second key (--set $'seed=7\nseed=9') or reach the terminal raw.
    const auto control = std::find_if(kv.begin(), kv.end(), [](char c) {
      const auto u = static_cast<unsigned char>(c);
      return (u < 0x20 && c != '\t') || u == 0x7f;
    });
    std::string why;
    if (control != kv.end()) {
      why = "--set: holds a control character (" + escape_control(std::string(1, *control)) +
            "); one --set takes one key=value on one line";
    } else if (const auto k = check_key_path_limits(key)) {
      why = "--set: " + *k;
    } else if (const auto v = check_text_limits("v = " + text, false)) {
      why = "--set: the value is not read: " + v->message;
    }
    if (!why.empty()) {
      problems.push_back(
          {{escape_control(key.substr(0, 80)) + (key.size() > 80 ? "..." : ""),
            escape_control(text.substr(0, 80)) + (text.size() > 80 ? "..." : ""), why},
           origin.file,
           origin.line,
           origin.column,
           run_});
      return;
    }
    json* node = &tree;
    std::string path;
    std::size_t start = 0;
    while (true) {
      const auto dot = key.find('.', start);
      const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
      path = path.empty() ? part : path + "." + part;
      if (part.empty()) {
        problems.push_back({{key, text, "--set: empty component in the dotted key"},
                            origin.file,
                            origin.line,
                            origin.column,
                            run_});
        return;
      }
      if (dot == std::string::npos) {
        (*node)[part] = detail::parse_override_value(text);
        overridden_[key] = origin;
        raw[key] = text;
        return;
      }
      json& next = (*node)[part];
      if (next.is_null()) next = json::object();
      if (!next.is_object()) {
        problems.push_back({{key, text, "--set: " + path + " is a value, not a table"},
                            origin.file,
                            origin.line,
                            origin.column,
                            run_});
        return;
      }
      node = &next;
      start = dot + 1;
    }
  }

  void check_keys(const json& node, const std::string& path) {
    for (const auto& [k, v] : node.items()) {
      const std::string full = path.empty() ? k : path + "." + k;
      if (path.empty() && (k == "events" || k == "runs")) {
        check_array_of_tables(k, v);
        continue;
      }
      if (path == "controllers") {
        if (const std::string rule = io::name_rule_problem(k); !rule.empty()) {
          add("controllers." + shown_name(k), quoted_name(k), "controller names " + rule);
          bad_.insert(full);
        } else if (!v.is_object()) {
          add(full, value_text(v), "must be a table of controller keys ([controllers." + k + "])");
          bad_.insert(full);
        } else if (!starts_with(k, "pd") && !starts_with(k, "smlc") && !detail::is_lti_table(v)) {
          add(full, "{...}",
              "controller names must start with pd (a baseline) or smlc (a learning "
              "controller), or the table must have type = \"lti\" (docs/controller.md)");
          bad_.insert(full);
        } else {
          check_keys(v, full);
        }
        continue;
      }
      if (path == "blocks") {  // [blocks.<name>]: the feedback blocks (load_lti.cpp)
        if (!v.is_object()) {
          add(full, value_text(v), "must be a table of block keys ([blocks." + k + "])");
          bad_.insert(full);
        } else {
          check_keys(v, full);
        }
        continue;
      }
      if (v.is_object()) {
        if (path.empty() && kTables.count(k)) {
          check_keys(v, full);
        } else if (path.empty()) {
          const std::string hint = suggest_table(k);
          add(full, "{...}",
              "unknown table" + (hint.empty() ? "" : " (did you mean " + hint + "?)"));
          bad_.insert(full);
        } else {
          unknown(full, "{...}", "unknown table");
        }
        continue;
      }
      const KeySpec* spec = find_key(full);
      if (!spec) {
        if (starts_with(full, "controllers.") && !starts_with(full, "controllers.smlc") &&
            find_key("controllers.smlc." + k)) {
          add(full, shown(full, v),
              "applies to learning controllers only (names starting with smlc); a baseline "
              "(pd*) takes K, Lambda, Gamma, u_limit_a");
          bad_.insert(full);
        } else {
          unknown(full, shown(full, v), "unknown key");
        }
        continue;
      }
      if (!type_ok(spec->type, v)) {
        add(full, shown(full, v),
            "must be " + article(to_string(spec->type)) +
                (spec->unit == "-" ? "" : " (" + std::string(spec->unit) + ")") + " (" +
                short_doc(*spec) + ")");
        bad_.insert(full);
        continue;
      }
      check_range(*spec, full, v);
    }
  }

  // --- typed access (defaults for absent or bad keys)
  [[nodiscard]] const json* find(const std::string& key) const {
    const json* node = &tree;
    std::size_t start = 0;
    while (true) {
      const auto dot = key.find('.', start);
      const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
      if (!node->is_object() || !node->contains(part)) return nullptr;
      node = &(*node)[part];
      if (dot == std::string::npos) return node;
      start = dot + 1;
    }
  }
  [[nodiscard]] bool given(const std::string& key) const { return find(key) != nullptr; }
  [[nodiscard]] bool usable(const std::string& key) const { return given(key) && !bad_.count(key); }
  double num(const std::string& key, double def) const {
    return usable(key) ? find(key)->get<double>() : def;
  }
  std::int64_t integer(const std::string& key, std::int64_t def) const {
    return usable(key) ? find(key)->get<std::int64_t>() : def;
  }
  bool boolean(const std::string& key, bool def) const {
    return usable(key) ? find(key)->get<bool>() : def;
  }
  std::string str(const std::string& key, const std::string& def) const {
    return usable(key) ? find(key)->get<std::string>() : def;
  }
  template <typename T>
  std::vector<T> list(const std::string& key, std::vector<T> def) const {
    return usable(key) ? find(key)->get<std::vector<T>>() : def;
  }
  Matrix matrix(const std::string& key, bool& ok) {
    ok = false;
    if (!usable(key)) return {};
    const json& m = *find(key);
    const std::size_t rows = m.size();
    const std::size_t cols = rows ? m[0].size() : 0;
    for (const auto& r : m) {
      if (r.size() != cols) {
        add(key, value_text(m), "every row must have the same length");
        return {};
      }
    }
    Matrix out(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
    for (std::size_t i = 0; i < rows; ++i) {
      for (std::size_t j = 0; j < cols; ++j) out(i, j) = m[i][j].get<double>();
    }
    ok = true;
    return out;
  }
  void mark_bad(const std::string& key) { bad_.insert(key); }
  [[nodiscard]] bool is_bad(const std::string& key) const { return bad_.count(key) > 0; }
  [[nodiscard]] const std::string& label() const { return label_; }
  [[nodiscard]] const fs::path& base() const { return base_; }

 private:
  void unknown(const std::string& full, const std::string& value, const std::string& what) {
    const std::string hint = suggest_key(full);
    add(full, value, what + (hint.empty() ? "" : " (did you mean " + hint + "?)"));
    bad_.insert(full);
  }

  void check_range(const KeySpec& spec, const std::string& key, const json& v) {
    if (!spec.choices.empty()) {
      const auto check_one = [&](const json& x) {
        const std::string sv = x.get<std::string>();
        if (std::find(spec.choices.begin(), spec.choices.end(), sv) != spec.choices.end()) {
          return true;
        }
        std::string list;
        for (std::size_t i = 0; i < spec.choices.size(); ++i) {
          list += (i ? ", " : "") + std::string(spec.choices[i]);
        }
        add(key, value_text(v), "must be one of " + list + " (" + short_doc(spec) + ")");
        bad_.insert(key);
        return false;
      };
      if (v.is_array()) {
        for (const auto& x : v) {
          if (!check_one(x)) return;
        }
      } else {
        check_one(v);
      }
      return;
    }
    // Controller gains: the control library's find_problems states their rules.
    if (starts_with(key, "controllers.")) return;
    const auto in_range = [&](double x) {
      return std::isfinite(x) && (spec.lo_open ? x > spec.lo : x >= spec.lo) && x <= spec.hi;
    };
    bool ok = true;
    if (v.is_number()) {
      ok = in_range(v.get<double>());
    } else if (v.is_array()) {
      for (const auto& x : v) {
        if (x.is_number() && !in_range(x.get<double>())) ok = false;
        if (x.is_array()) {
          for (const auto& y : x) ok = ok && in_range(y.get<double>());
        }
      }
    }
    if (!ok) {
      add(key, v.is_array() ? value_text(v) : shown(key, v),
          range_rule(spec) + (v.is_array() ? " (every entry; " : " (") + short_doc(spec) + ")");
      bad_.insert(key);
    }
  }

  // [[events]] / [[runs]]: an array of tables, each checked against the events[].KEY /
  // runs[].KEY entries of the key table (messages name events[i].KEY, i from 1).
  void check_array_of_tables(const std::string& name, const json& v) {
    const bool all_tables = v.is_array() && std::all_of(v.begin(), v.end(), [](const json& x) {
                              return x.is_object();
                            });
    if (!all_tables) {
      add(name, value_text(v), "must be an array of tables ([[" + name + "]] sections)");
      bad_.insert(name);
      return;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string pre = name + "[" + std::to_string(i + 1) + "]";
      for (const auto& [k, x] : v[i].items()) {
        const std::string full = pre + "." + k;
        const KeySpec* spec = find_key(full);
        if (!spec) {
          unknown(full, shown(full, x), "unknown key");
          continue;
        }
        if (!type_ok(spec->type, x)) {
          add(full, shown(full, x),
              "must be " + article(to_string(spec->type)) +
                  (spec->unit == "-" ? "" : " (" + std::string(spec->unit) + ")") + " (" +
                  short_doc(*spec) + ")");
          bad_.insert(full);
          continue;
        }
        check_range(*spec, full, x);
      }
    }
  }

  std::string label_;
  fs::path base_;
  std::map<std::string, Origin> overridden_;
  std::set<std::string> bad_;
  std::string run_;
};

// The loader as the part loaders' files see it (detail::LoaderAccess).
class Access final : public detail::LoaderAccess {
 public:
  explicit Access(Loader& l) : l_(l) {}
  [[nodiscard]] const json* usable(const std::string& key) const override {
    return l_.usable(key) ? l_.find(key) : nullptr;
  }
  [[nodiscard]] bool given(const std::string& key) const override { return l_.given(key); }
  void add(const std::string& key, const std::string& value, const std::string& message,
           Problem::Severity severity) override {
    l_.add(key, value, message, severity);
    l_.mark_bad(key);
  }
  [[nodiscard]] const fs::path& base() const override { return l_.base(); }

 private:
  Loader& l_;
};

}  // namespace
}  // namespace smlc::scenario

namespace smlc::scenario {
namespace {

using Sev = Problem::Severity;

// The Loader behind the interface of the loader files outside this one (detail.hpp).
detail::KeyAccess key_access(Loader& L) {
  detail::KeyAccess k;
  k.given = [&L](const std::string& key) { return L.given(key); };
  k.usable = [&L](const std::string& key) { return L.usable(key); };
  k.num = [&L](const std::string& key, double def) { return L.num(key, def); };
  k.boolean = [&L](const std::string& key, bool def) { return L.boolean(key, def); };
  k.str = [&L](const std::string& key, const std::string& def) { return L.str(key, def); };
  k.floats = [&L](const std::string& key) { return L.list<double>(key, {}); };
  k.ints = [&L](const std::string& key) { return L.list<int>(key, {}); };
  k.text = [&L](const std::string& key) {
    const json* v = L.find(key);
    return v ? value_text(*v) : std::string("(missing)");
  };
  k.error = [&L](const std::string& key, const std::string& value, const std::string& rule) {
    L.add(key, value, rule);
  };
  k.base = L.base();
  return k;
}

void read_plant_file(Loader& L, PlantConfig& p) {
  fs::path file = p.file;
  if (file.is_relative()) file = L.base() / file;
  std::error_code ec;
  const fs::path abs = fs::weakly_canonical(file, ec);
  p.file = (ec ? file : abs).string();
  std::string text;
  try {
    text = io::read_text_file(p.file);
  } catch (const std::invalid_argument& e) {
    L.add("plant.file", "\"" + p.file + "\"", std::string("cannot be read: ") + e.what());
    return;
  }
  Loader sub(p.file, L.base());
  json tree;
  if (!detail::parse_text(text, p.file, fs::path(p.file).extension() == ".json", tree, sub.pos,
                          L.problems)) {
    return;
  }
  sub.tree = json::object();
  sub.tree["plant"] = tree;
  // Offsets: the file's keys are written without the plant. prefix.
  Positions shifted;
  for (const auto& [k, v] : sub.pos) shifted["plant." + k] = v;
  sub.pos = shifted;
  static const std::set<std::string> allowed = {"A", "B", "C", "D", "num", "den", "dt_s"};
  for (const auto& [k, v] : tree.items()) {
    if (!allowed.count(k)) {
      sub.add("plant." + k, value_text(v),
              "unknown key in a plant file (allowed: A, B, C, D, num, den, dt_s)");
      sub.mark_bad("plant." + k);
    }
  }
  sub.check_keys(sub.tree, "");
  bool ok = false;
  if (sub.given("plant.A")) {
    p.a = sub.matrix("plant.A", ok);
    p.b = sub.matrix("plant.B", ok);
    p.c = sub.matrix("plant.C", ok);
    p.d = sub.given("plant.D") ? sub.matrix("plant.D", ok) : Matrix::Zero(1, 1);
    p.type = "file";
  } else if (sub.given("plant.num")) {
    const auto num = sub.list<double>("plant.num", {});
    const auto den = sub.list<double>("plant.den", {});
    p.num = Eigen::Map<const Vector>(num.data(), static_cast<Eigen::Index>(num.size()));
    p.den = Eigen::Map<const Vector>(den.data(), static_cast<Eigen::Index>(den.size()));
  } else {
    sub.add("", "", "a plant file must give A, B, C (and D) or num and den");
  }
  p.dt_s = sub.num("plant.dt_s", 0.0);
  L.problems.insert(L.problems.end(), sub.problems.begin(), sub.problems.end());
}

PlantConfig build_plant(Loader& L) {
  PlantConfig p;
  p.type = L.str("plant.type", "vcm");
  // Keys of another plant type are errors, not silently ignored.
  for (const KeySpec& spec : key_table()) {
    if (spec.applies_to.empty() || !starts_with(spec.key, "plant.")) continue;
    const std::string key(spec.key);
    if (!L.given(key) || L.is_bad(key)) continue;
    const bool applies =
        spec.applies_to == p.type || (key == "plant.dt_s" && (p.type == "ss" || p.type == "tf"));
    if (!applies) {
      L.add(key, L.shown(key),
            "applies only to plant.type = " + std::string(spec.applies_to) + " (plant.type is \"" +
                p.type + "\")");
      L.mark_bad(key);
    }
  }
  const VcmParameters def;
  p.vcm.gain = L.num("plant.k", def.gain);
  p.vcm.f1_hz = L.num("plant.f1_hz", def.f1_hz);
  p.vcm.f2_hz = L.num("plant.f2_hz", def.f2_hz);
  p.vcm.zeta1 = L.num("plant.zeta1", def.zeta1);
  p.vcm.zeta2 = L.num("plant.zeta2", def.zeta2);
  p.vcm.gamma1 = L.num("plant.gamma1", def.gamma1);
  p.vcm.gamma2 = L.num("plant.gamma2", def.gamma2);
  p.delay_convention = L.str("plant.delay_convention", "table1");
  p.ieej_case = static_cast<int>(L.integer("plant.case", 1));
  if (p.type == "ieej_v1" && L.given("plant.delay_s")) {
    // The benchmark fixes its plant, delay included (IEEJ.md: Td = 10 us exact).
    L.add("plant.delay_s", L.shown("plant.delay_s"),
          "the ieej_v1 plant has its own delay (10 us): remove plant.delay_s");
    L.mark_bad("plant.delay_s");
  }
  const double given_delay = L.num("plant.delay_s", p.type == "vcm"       ? def.delay_s
                                                    : p.type == "ieej_v1" ? ieej::kDelayS
                                                                          : 0.0);
  p.vcm.delay_s = given_delay;
  p.delay_s = given_delay;
  if (p.type != "vcm") p.delay_convention = "table1";
  if (p.type == "vcm" && p.delay_convention == "transport") {
    const double zoh = 0.5 / 11000.0;
    p.delay_s = given_delay - zoh;
    if (!(p.delay_s >= 0)) {
      L.add("plant.delay_s", format_value(given_delay),
            "must be >= " + format_value(zoh) +
                " s with delay_convention = \"transport\" (Table 1's 11 kHz ZOH half sample is "
                "subtracted from it)");
      p.delay_s = 0;
    }
  }
  // The benchmark's delay is exact (IEEJ.md); every other plant keeps the paper's Pade default.
  const std::string model = L.str("plant.delay_model", p.type == "ieej_v1" ? "exact" : "pade");
  p.delay_model = parse_delay_model(model);
  p.pade_order = static_cast<int>(L.integer("plant.pade_order", 3));
  p.substeps = static_cast<int>(L.integer("plant.substeps", 1));
  bool ok = false;
  if (p.type == "ss") {
    for (const char* m : {"plant.A", "plant.B", "plant.C"}) {
      if (!L.given(m)) L.add(m, "(missing)", "required with plant.type = \"ss\" (a matrix)");
    }
    p.a = L.matrix("plant.A", ok);
    p.b = L.matrix("plant.B", ok);
    p.c = L.matrix("plant.C", ok);
    p.d = L.given("plant.D") ? L.matrix("plant.D", ok) : Matrix::Zero(1, 1);
  } else if (p.type == "tf") {
    for (const char* m : {"plant.num", "plant.den"}) {
      if (!L.given(m)) L.add(m, "(missing)", "required with plant.type = \"tf\" (an array)");
    }
    const auto num = L.list<double>("plant.num", {});
    const auto den = L.list<double>("plant.den", {});
    p.num = Eigen::Map<const Vector>(num.data(), static_cast<Eigen::Index>(num.size()));
    p.den = Eigen::Map<const Vector>(den.data(), static_cast<Eigen::Index>(den.size()));
  } else if (p.type == "file") {
    if (!L.given("plant.file")) {
      L.add("plant.file", "(missing)", "required with plant.type = \"file\" (a path)");
    } else if (L.usable("plant.file")) {
      p.file = L.str("plant.file", "");
      read_plant_file(L, p);
    }
  }
  if (p.type != "file") p.dt_s = L.num("plant.dt_s", 0.0);
  return p;
}

ControllerConfig build_controller(Loader& L, const std::string& name, const Scenario& s) {
  ControllerConfig c;
  c.name = name;
  Access access(L);
  if (!starts_with(name, "pd") && !starts_with(name, "smlc")) {
    detail::read_lti_controller(access, c, s.sample_rate_hz);
    return c;
  }
  c.learning = starts_with(name, "smlc");
  const std::string pre = "controllers." + name + ".";
  const bool plugin = c.learning && detail::read_plugin_keys(access, c);
  const auto required = [&](const char* leaf, const char* what) {
    if (!L.given(pre + leaf)) {
      L.add(pre + leaf, "(missing)", std::string("required: ") + what);
      L.mark_bad(pre + leaf);
    }
  };
  if (!plugin) required("K", "K of Eq. (10) (= K_D), A/(um/s)");
  if (!plugin || c.learn_from == "surface") {
    required("Lambda", "Lambda of Eq. (8) (= K_P/K_D), 1/s");
  }
  const double limit = L.num(pre + "u_limit_a", s.actuator_saturation_a);
  if (!c.learning) {
    c.pid.K = L.num(pre + "K", 0.0);
    c.pid.Lambda = L.num(pre + "Lambda", 0.0);
    c.pid.Gamma = L.num(pre + "Gamma", 0.0);
    c.pid.u_limit_a = limit;
    return c;
  }
  required("KL", "the learning gain K_L of Eq. (13), A/um");
  const bool fourier = L.str(pre + "basis", "hat") == "fourier";
  if (!fourier) {
    required("N", "the number of shape functions on the period (Eq. 14)");
  } else {
    required("H", "the number of harmonics of the Fourier basis (N = 2H + 1 coefficients)");
    if (L.given(pre + "N")) {
      L.add(pre + "N", L.shown(pre + "N"),
            "is the hat basis' size; with basis = \"fourier\" give H, the harmonics (N = 2H + 1)");
    }
  }
  SmlcConfig& k = c.smlc;
  k.basis = fourier ? BasisKind::kFourier : BasisKind::kHat;
  k.K = L.num(pre + "K", 0.0);
  k.Lambda = L.num(pre + "Lambda", 0.0);
  k.Gamma = L.num(pre + "Gamma", 0.0);
  k.Q = L.num(pre + "Q", 0.0);
  k.KL = L.num(pre + "KL", 0.0);
  if (fourier) {
    // Clamped so that N = 2H + 1 fits an int; find_problems reports H out of its bounds.
    k.N = 2 * static_cast<int>(std::clamp<std::int64_t>(L.integer(pre + "H", 1), 0,
                                                        std::int64_t{kMaxFourierHarmonics} + 1)) +
          1;
  } else {
    k.N = static_cast<int>(
        std::clamp<std::int64_t>(L.integer(pre + "N", 2), 0, std::int64_t{kMaxShapeFunctions} + 1));
  }
  k.period_s = L.num(pre + "period_s", s.period_s());
  if (L.given(pre + "sp_s") && L.given(pre + "sp_over_h")) {
    L.add(pre + "sp_over_h", L.shown(pre + "sp_over_h"),
          "give either sp_s (s) or sp_over_h (knot spacings h = T/N), not both");
  }
  if (L.usable(pre + "sp_over_h")) {
    // With N < 2 (reported under N) the span is left at 0 rather than reported twice.
    k.sp_s = k.N >= 2 ? L.num(pre + "sp_over_h", 0.0) * k.period_s / k.N : 0.0;
  } else {
    k.sp_s = L.num(pre + "sp_s", 0.0);
  }
  k.kernel_normalization = L.str(pre + "kernel_normalization", "unit_area") == "peak_one"
                               ? KernelNormalization::kPeakOne
                               : KernelNormalization::kUnitArea;
  // Clamped into int for the rules of find_problems, which report the value as written.
  k.lead_samples = static_cast<int>(std::clamp<std::int64_t>(L.integer(pre + "lead_samples", 0), -1,
                                                             std::numeric_limits<int>::max()));
  k.boundary_layer = L.num(pre + "boundary_layer", 0.0);
  k.leakage_per_s = L.num(pre + "leakage_per_s", 0.0);
  k.u_limit_a = limit;
  k.allow_undersampled_basis = s.allow_undersampled_basis;
  return c;
}

void check_disturbance(Loader& L, const Scenario& s) {
  const DisturbanceConfig& d = s.disturbance;
  const std::size_t n = d.harmonic_orders.size();
  if (d.harmonic_amplitudes_a.size() != n && !L.is_bad("disturbance.harmonic_amplitudes_a")) {
    L.add("disturbance.harmonic_amplitudes_a", value_text(json(d.harmonic_amplitudes_a)),
          "must have one amplitude (A) per entry of harmonic_orders (" + std::to_string(n) + ")");
  }
  if (!d.harmonic_phases_rad.empty() && d.harmonic_phases_rad.size() != n &&
      !L.is_bad("disturbance.harmonic_phases_rad")) {
    L.add("disturbance.harmonic_phases_rad", value_text(json(d.harmonic_phases_rad)),
          "must have one phase (rad) per entry of harmonic_orders (" + std::to_string(n) +
              "), or be empty (all 0)");
  }
  const double nyquist = s.sample_rate_hz / 2;
  for (int h : d.harmonic_orders) {
    const double f = h * d.f0_hz;
    if (!(f < nyquist)) {
      L.add("disturbance.harmonic_orders", std::to_string(h),
            "harmonic " + std::to_string(h) + " x f0 = " + format_value(f) +
                " Hz must be below the Nyquist frequency sample_rate_hz / 2 = " +
                format_value(nyquist) + " Hz");
    }
  }
  if (d.rro_um.size() == 1) {
    L.add("disturbance.rro_um", value_text(json(d.rro_um)),
          "must hold at least 2 samples of one period (um), or be empty");
  }
  if (!(s.sample_rate_hz / d.f0_hz >= 2)) {
    L.add("disturbance.f0_hz", format_value(d.f0_hz),
          "must be <= sample_rate_hz / 2 = " + format_value(nyquist) +
              " Hz: a period must span at least two samples");
  }
}

// Sizes of the run, checked before anything is allocated for it: samples, periods (each keeps
// its metrics), recorded values, harmonics. Returns false when one is beyond its limit.
bool check_run_size(Loader& L, const Scenario& s) {
  bool ok = true;
  const std::string dkey = L.usable("duration_s") ? "duration_s" : "duration_periods";
  const std::string dval = L.given(dkey) ? L.shown(dkey) : "20 (the default)";
  const double ticks = std::ceil(s.duration_s * s.sample_rate_hz - 1e-9);
  const double periods = s.duration_s * s.disturbance.f0_hz;
  const double steps = ticks * std::max(s.plant.substeps, 1);
  if (!(steps <= static_cast<double>(kMaxTicks))) {
    L.add(dkey, dval,
          "is " + format_value(ticks) + " samples at " + format_value(s.sample_rate_hz) + " Hz" +
              (s.plant.substeps > 1 ? " x " + std::to_string(s.plant.substeps) + " plant substeps"
                                    : std::string()) +
              "; a run takes at most " + std::to_string(kMaxTicks) +
              " samples (about 8 minutes per controller at the simulator's 20 M samples/s): "
              "shorten the run or lower sample_rate_hz");
    return false;
  }
  if (!(periods <= static_cast<double>(kMaxPeriods))) {
    L.add(dkey, dval,
          "is " + format_value(periods) + " periods of 1/f0; a run takes at most " +
              std::to_string(kMaxPeriods) +
              " periods (each keeps its per-period metrics, listed in summary.json): shorten "
              "the run");
    ok = false;
  }
  // What the run records: the time column and each signal of each controller, every
  // record.decimation-th sample (the metrics use every sample without recording it).
  const std::int64_t decimation = std::max<std::int64_t>(s.record.decimation, 1);
  const double recorded = std::ceil(ticks / static_cast<double>(decimation));
  const double columns = 1.0 + static_cast<double>(s.controllers.size()) *
                                   static_cast<double>(s.record.signals.size());
  if (recorded * columns > static_cast<double>(kMaxRecordedValues)) {
    const double need = std::ceil(ticks * columns / static_cast<double>(kMaxRecordedValues));
    L.add("record.decimation", L.given("record.decimation") ? L.shown("record.decimation") : "1",
          "the run records " + format_value(recorded) + " samples x " + format_value(columns) +
              " columns (t and " + std::to_string(s.record.signals.size()) + " signals of " +
              std::to_string(s.controllers.size()) +
              " controllers) = " + format_value(recorded * columns) + " values; the limit is " +
              std::to_string(kMaxRecordedValues) + " values (" +
              std::to_string(kMaxRecordedValues * 8 >> 20) +
              " MiB in memory, several times that as CSV): set record.decimation >= " +
              format_value(need) +
              ", record fewer signals (record.signals; the metrics use every sample anyway) or "
              "shorten the run");
    ok = false;
  }
  const std::size_t harmonics = s.disturbance.harmonic_orders.size();
  if (harmonics > static_cast<std::size_t>(kMaxHarmonics)) {
    L.add("disturbance.harmonic_orders", "[" + std::to_string(harmonics) + " entries]",
          "at most " + std::to_string(kMaxHarmonics) +
              " harmonics (each costs a sine per sample and a projection in every controller's "
              "metrics); a richer periodic reference can be given as samples of one period in "
              "rro_um");
    ok = false;
  }
  return ok;
}

// [[events]]: each with a kind, a time (s or periods, not both) and its kind's parameter.
void build_events(Loader& L, Scenario& s) {
  const json* ev = L.find("events");
  if (!ev || L.is_bad("events")) return;
  const double fs = s.sample_rate_hz;
  const std::int64_t ticks = s.ticks();
  static const std::vector<std::string> kValueKeys = {"samples",   "size_um", "limit_a", "factor",
                                                      "phase_rad", "f0_hz",   "period_s"};
  for (std::size_t i = 0; i < ev->size(); ++i) {
    const json& t = (*ev)[i];
    const std::string pre = "events[" + std::to_string(i + 1) + "]";
    const auto ok = [&](const std::string& leaf) {
      return t.contains(leaf) && !L.is_bad(pre + "." + leaf);
    };
    EventConfig e;
    if (!t.contains("kind")) {
      L.add(pre + ".kind", "(missing)",
            "required: sensor_dropout, measurement_glitch, actuator_limit, disturbance_scale, "
            "disturbance_phase_jump, disturbance_frequency or controller_period");
      continue;
    }
    if (!ok("kind")) continue;
    e.kind = t["kind"].get<std::string>();
    const std::string vkey(event_value_key(e.kind));
    // The kind's parameter is required; the other kinds' parameters are errors.
    for (const std::string& k : kValueKeys) {
      if (k != vkey && t.contains(k)) {
        std::string owner;
        for (const char* kind :
             {"sensor_dropout", "measurement_glitch", "actuator_limit", "disturbance_scale",
              "disturbance_phase_jump", "disturbance_frequency", "controller_period"}) {
          if (event_value_key(kind) == k) owner = kind;
        }
        L.add(pre + "." + k, L.shown(pre + "." + k, t[k]),
              "applies to kind = \"" + owner + "\" only (this event's kind is \"" + e.kind +
                  "\"; it takes " + vkey + ")");
      }
    }
    if (t.contains("controller") && e.kind != "controller_period") {
      L.add(
          pre + ".controller", value_text(t["controller"]),
          "applies to kind = \"controller_period\" only (this event's kind is \"" + e.kind + "\")");
    }
    bool value_ok = true;
    if (!t.contains(vkey)) {
      const KeySpec* spec = find_key("events[]." + vkey);
      L.add(pre + "." + vkey, "(missing)",
            "required with kind = \"" + e.kind + "\": " + std::string(spec ? spec->doc : "") +
                (spec && spec->unit != "-" ? " (" + std::string(spec->unit) + ")" : ""));
      value_ok = false;
    } else if (!ok(vkey)) {
      value_ok = false;
    } else if (vkey == "samples") {
      e.samples = t[vkey].get<std::int64_t>();
    } else {
      e.value = t[vkey].get<double>();
    }
    // When: seconds or periods of 1/f0, inside the run.
    const bool has_s = t.contains("time_s"), has_p = t.contains("time_periods");
    if (has_s && has_p) {
      L.add(pre + ".time_periods", L.shown(pre + ".time_periods", t["time_periods"]),
            "give either time_s (s) or time_periods (periods of 1/f0), not both");
    } else if (!has_s && !has_p) {
      L.add(pre + ".time_s", "(missing)",
            "required: when the event happens, time_s (s) or time_periods (periods of 1/f0)");
    } else if (has_s && ok("time_s")) {
      e.time_s = t["time_s"].get<double>();
      const double x = *e.time_s * fs;
      // A time on a tick to 1e-9 of a sample is that tick (0.3 s at 100 kHz: tick 30000); a
      // tick beyond any int64 is not converted (the cast would be undefined).
      const double tick = std::abs(x - std::round(x)) < 1e-9 ? std::round(x) : std::ceil(x);
      e.tick =
          tick < 9e18 ? static_cast<std::int64_t>(tick) : std::numeric_limits<std::int64_t>::max();
      if (!(e.tick < ticks)) {
        L.add(pre + ".time_s", format_value(*e.time_s),
              "must be < the duration " + format_value(s.duration_s) +
                  " s (the event falls on tick " + std::to_string(e.tick) + " of " +
                  std::to_string(ticks) + ")");
      }
    } else if (has_p && ok("time_periods")) {
      e.time_periods = t["time_periods"].get<double>();
      const double p = *e.time_periods;
      // Whole periods start where the metrics' periods do: tick ceil(j fs T), exactly.
      const double tick = std::ceil(p * fs * s.period_s() - 1e-9);
      e.tick = !(tick < 9e18) ? std::numeric_limits<std::int64_t>::max()
               : p == std::floor(p) && p < 1e12
                   ? sim::period_start_tick(fs, s.period_s(), static_cast<std::int64_t>(p))
                   : static_cast<std::int64_t>(tick);
      if (!(e.tick < ticks)) {
        L.add(pre + ".time_periods", format_value(p),
              "must be < the duration " + format_value(s.duration_s * s.disturbance.f0_hz) +
                  " periods (the event falls on tick " + std::to_string(e.tick) + " of " +
                  std::to_string(ticks) + ")");
      }
    }
    // Cross-key rules of the kinds.
    if (e.kind == "sensor_dropout" && value_ok && e.tick < ticks && e.samples > ticks - e.tick) {
      // Never silently nothing: a dropout past the end of the run lasts to its end.
      L.add(pre + ".samples", L.shown(pre + ".samples", t["samples"]),
            "runs past the end of the run (" + std::to_string(ticks - e.tick) +
                " samples are left after the event's tick " + std::to_string(e.tick) +
                "): the measurement is missing to the end of the run",
            Sev::kWarning);
      e.samples = ticks - e.tick;
    }
    if (e.kind == "controller_period") {
      if (std::none_of(s.controllers.begin(), s.controllers.end(),
                       [](const ControllerConfig& c) { return c.learning; })) {
        L.add(pre + ".kind", "\"controller_period\"",
              "needs a learning controller (smlc*): the scenario has none to tell the period");
      }
      if (ok("controller")) {
        e.controller = t["controller"].get<std::string>();
        const auto it =
            std::find_if(s.controllers.begin(), s.controllers.end(),
                         [&](const ControllerConfig& c) { return c.name == e.controller; });
        if (it == s.controllers.end() || !it->learning) {
          std::string names;
          for (const auto& c : s.controllers) {
            if (c.learning) names += (names.empty() ? "" : ", ") + c.name;
          }
          L.add(pre + ".controller", "\"" + e.controller + "\"",
                "must name a learning controller of the scenario (" +
                    (names.empty() ? std::string("it has none") : names) + ")");
        }
      }
      if (value_ok) {
        for (const auto& c : s.controllers) {
          if (!c.learning || (!e.controller.empty() && c.name != e.controller)) continue;
          if (c.smlc.N >= 2 && !s.allow_undersampled_basis &&
              !basis_fits(c.smlc, e.value, 1 / fs)) {
            L.add(pre + ".period_s", format_value(e.value),
                  c.smlc.basis == BasisKind::kFourier
                      ? "controllers." + c.name + " needs T > 2 H dt = " +
                            format_value(2 * fourier_harmonics(c.smlc) / fs) +
                            " s (its highest harmonic H/T below the Nyquist frequency)"
                      : "controllers." + c.name + " needs T/N >= dt = " + format_value(1 / fs) +
                            " s with N = " + std::to_string(c.smlc.N) +
                            " (Eq. 14: the support d = 2T/N spans at least two samples)");
          }
        }
      }
    }
    if (e.kind == "disturbance_frequency" && value_ok) {
      for (int h : s.disturbance.harmonic_orders) {
        if (!(h * e.value < fs / 2)) {
          L.add(pre + ".f0_hz", format_value(e.value),
                "harmonic " + std::to_string(h) + " x f0_hz = " + format_value(h * e.value) +
                    " Hz must be below the Nyquist frequency sample_rate_hz / 2 = " +
                    format_value(fs / 2) + " Hz");
          break;
        }
      }
    }
    s.events.push_back(e);
  }
}

// [[runs]]: each a plain, unique folder name and a list of "key=value" overrides.
void build_runs(Loader& L, Scenario& s) {
  const json* runs = L.find("runs");
  if (!runs || L.is_bad("runs")) return;
  std::set<std::string> names;
  for (std::size_t i = 0; i < runs->size(); ++i) {
    const json& t = (*runs)[i];
    const std::string pre = "runs[" + std::to_string(i + 1) + "]";
    RunSpec r;
    if (!t.contains("name")) {
      L.add(pre + ".name", "(missing)", "required: a non-empty string (the run's folder)");
    } else if (!L.is_bad(pre + ".name")) {
      r.name = t["name"].get<std::string>();
      // Each run has its folder: distinct names, also on a case-insensitive file system.
      std::string folded = r.name;
      for (char& c : folded) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (const std::string rule = io::name_rule_problem(r.name); !rule.empty()) {
        L.add(pre + ".name", quoted_name(r.name), rule + " (the run's folder)");
      } else if (!names.insert(folded).second) {
        L.add(pre + ".name", quoted_name(r.name),
              "duplicate run name, letter case aside (each run has its folder)");
      }
    }
    if (t.contains("set") && !L.is_bad(pre + ".set")) {
      r.set = t["set"].get<std::vector<std::string>>();
      for (const std::string& kv : r.set) {
        const auto eq = kv.find('=');
        if (eq == std::string::npos || eq == 0) {
          L.add(pre + ".set", "\"" + kv + "\"",
                "every entry must be \"key=value\" (for example \"disturbance.f0_hz=5\")");
        }
      }
    }
    s.runs.push_back(std::move(r));
  }
  if (runs->empty()) L.add("runs", "[]", "at least one [[runs]] table, or none at all");
}

}  // namespace

StateSpace discrete_plant(const Scenario& s) {
  const PlantConfig& p = s.plant;
  const double fs = s.sample_rate_hz * p.substeps;
  const double dt = 1.0 / fs;
  if (p.type == "vcm" || p.type == "vcm_rigid" || p.type == "ieej_v1") {
    PlantOptions o;
    o.vcm = p.vcm;
    o.delay = p.delay_model;
    o.pade_order = p.pade_order;
    o.delay_convention = parse_delay_convention(p.delay_convention);
    o.ieej_case = p.ieej_case;
    if (p.type != "ieej_v1") return builtin_plant_discrete(p.type, fs, o);
    // Positions are um in a scenario; the benchmark's plant gives tracks.
    StateSpace tracks = builtin_plant_discrete(p.type, fs, o);
    return StateSpace(tracks.A(), tracks.B(), tracks.C() * ieej::kTrackPitchUm,
                      tracks.D() * ieej::kTrackPitchUm, tracks.dt());
  }
  StateSpace cont;
  if (p.a.size() > 0 || p.type == "ss") {
    cont = StateSpace(p.a, p.b, p.c, p.d, p.dt_s);
  } else {
    cont = ss(TransferFunction(p.num, p.den, p.dt_s));
  }
  if (cont.is_discrete()) {
    if (std::abs(cont.dt() - dt) > 1e-12 * dt) {
      throw std::invalid_argument(
          "plant.dt_s = " + format_value(cont.dt()) +
          ": must be 0 (continuous) or 1/(sample_rate_hz x substeps) = " + format_value(dt) + " s");
    }
    const StateSpace again(cont.A(), cont.B(), cont.C(), cont.D(), dt);
    if (p.delay_s == 0 || p.delay_model == DelayModel::kNone) return again;
    const double samples = p.delay_s / dt;
    if (std::abs(samples - std::round(samples)) > 1e-9) {
      throw std::invalid_argument("plant.delay_s = " + format_value(p.delay_s) +
                                  ": a discrete plant takes a whole number of samples of " +
                                  format_value(dt) + " s");
    }
    return series(discrete_delay(static_cast<int>(std::llround(samples)), dt), again);
  }
  if (p.delay_s == 0 || p.delay_model == DelayModel::kNone) return c2d(cont, dt);
  if (p.delay_model == DelayModel::kExact) return c2d_with_input_delay(cont, dt, p.delay_s);
  return c2d(series(ss(pade(p.delay_s, p.pade_order)), cont), dt);
}

namespace {

StateSpace controller_rate_plant(const Scenario& s) {
  Scenario at_fs = s;
  at_fs.plant.substeps = 1;
  if (at_fs.plant.dt_s > 0) at_fs.plant.dt_s = 1.0 / s.sample_rate_hz;  // ZOH is exact at fs
  return discrete_plant(at_fs);
}

constexpr int kMaxPlantStates = 16;  // the simulator's sim::LtiPlant<16>

// The discretised plant's state count from the configuration alone: an exact delay of 0.5 s
// at 100 kHz would be a 50 000-state system (20 GB of matrices) before the state limit was
// checked on it.
bool check_plant_size(Loader& L, const Scenario& s) {
  const PlantConfig& p = s.plant;
  const double fs = s.sample_rate_hz * p.substeps;
  std::string order_key = "plant";
  double order = 6;  // the VCM of Eq. (22): 1/s^2 and two second-order modes
  if (p.type == "ieej_v1") {
    order = 2 * ieej::kModes;  // seven modes, each a [position; velocity] pair
  } else if (p.type != "vcm") {
    order_key = p.a.size() > 0 ? "plant.A" : "plant.den";
    order = p.a.size() > 0 ? static_cast<double>(p.a.rows())
                           : std::max(0.0, static_cast<double>(p.den.size()) - 1);
  }
  if (order > kMaxPlantStates) {
    L.add(order_key, format_value(order) + " states",
          "the plant must have at most " + std::to_string(kMaxPlantStates) +
              " states (delay included) for the simulator");
    return false;
  }
  if (p.delay_s == 0 || p.delay_model == DelayModel::kNone) return true;
  const bool discrete = p.type != "vcm" && p.type != "ieej_v1" && p.dt_s > 0;
  const double samples = p.delay_s * fs;
  const double delay_states = discrete                              ? std::round(samples)
                              : p.delay_model == DelayModel::kExact ? std::ceil(samples - 1e-9)
                                                                    : p.pade_order;
  if (order + delay_states > kMaxPlantStates) {
    const std::string how = discrete ? "a discrete plant delays by whole samples, one state each"
                                     : "delay_model = \"exact\" stores floor(T_d/dt) + 1 input "
                                       "samples, one state each";
    L.add("plant.delay_s",
          L.given("plant.delay_s") ? L.shown("plant.delay_s") : format_value(p.delay_s),
          "at " + format_value(fs) + " Hz the delay takes " + format_value(delay_states) +
              " states (" + how + ") on top of the plant's " + format_value(order) +
              "; the simulator's plant takes at most " + std::to_string(kMaxPlantStates) +
              ": use delay_model = \"pade\" (pade_order states), a shorter delay or a lower "
              "sample rate");
    return false;
  }
  return true;
}

std::optional<Scenario> build(Loader& L, const LoadOptions& options, const std::string& stem) {
  Scenario s;
  s.source_file = L.label();
  // The name names the .mat file: one naming rule (io::name_rule_problem); a name taken from the
  // file's stem is made to follow it.
  s.name = L.str("name", io::to_rule_name(stem));
  if (L.usable("name")) {
    if (const std::string rule = io::name_rule_problem(s.name); !rule.empty()) {
      L.add("name", quoted_name(s.name), rule);
    }
  }
  s.description = L.str("description", "");
  s.seed = static_cast<std::uint64_t>(L.integer("seed", 1));
  s.sample_rate_hz = L.num("sample_rate_hz", 100e3);
  s.allow_undersampled_basis = L.boolean("allow_undersampled_basis", false);
  s.divergence_bound_factor = L.num("divergence_bound_factor", 1000.0);
  s.divergence_bound_um = L.num("divergence_bound_um", 0.0);
  DisturbanceConfig& d = s.disturbance;
  d.f0_hz = L.num("disturbance.f0_hz", 60.0);
  d.bias_a = L.num("disturbance.bias_a", d.bias_a);
  d.harmonic_orders = L.list<int>("disturbance.harmonic_orders", d.harmonic_orders);
  d.harmonic_amplitudes_a =
      L.list<double>("disturbance.harmonic_amplitudes_a", d.harmonic_amplitudes_a);
  d.harmonic_phases_rad = L.list<double>("disturbance.harmonic_phases_rad",
                                         std::vector<double>(d.harmonic_orders.size(), 0.0));
  if (d.harmonic_phases_rad.empty()) d.harmonic_phases_rad.assign(d.harmonic_orders.size(), 0.0);
  d.input_noise_std_a = L.num("disturbance.input_noise_std_a", 0.0);
  d.rro_um = L.list<double>("disturbance.rro_um", {});
  s.sensor.noise_std_um = L.num("sensor.noise_std_um", 0.0);
  s.sensor.quantization_um = L.num("sensor.quantization_um", 0.0);
  s.sensor.delay_samples = static_cast<int>(L.integer("sensor.delay_samples", 0));
  s.actuator_saturation_a = L.num("actuator.saturation_a", 0.0);
  s.record.signals = L.list<std::string>("record.signals", s.record.signals);
  s.record.decimation = L.integer("record.decimation", 1);
  // Duration: seconds or periods, not both.
  if (L.given("duration_s") && L.given("duration_periods")) {
    L.add("duration_periods", L.shown("duration_periods"),
          "give either duration_s (s) or duration_periods (periods of 1/f0), not both");
  }
  if (L.usable("duration_s")) {
    s.duration_s = L.num("duration_s", 0.0);
  } else {
    s.duration_periods = L.num("duration_periods", 20.0);
    s.duration_s = *s.duration_periods / d.f0_hz;
  }
  const double periods = s.duration_s * d.f0_hz;
  const std::string dkey = L.usable("duration_s") ? "duration_s" : "duration_periods";
  const std::string dval =
      format_value(L.usable("duration_s") ? s.duration_s : s.duration_periods.value_or(0));
  if (!(periods >= 1.0 - 1e-12)) {
    L.add(dkey, dval,
          "must cover at least one disturbance period 1/f0 = " + format_value(1.0 / d.f0_hz) +
              " s (" + format_value(periods) + " periods given)");
  } else if (periods < 3.0 - 1e-12) {
    L.add(dkey, dval,
          "covers " + format_value(periods) +
              " periods: the steady-state metrics need at least 3 periods and will be null",
          Sev::kWarning);
  }
  check_disturbance(L, s);
  s.plant = build_plant(L);
  detail::build_sensor_side(key_access(L), s);
  if (const json* blocks = L.find("blocks"); blocks && blocks->is_object()) {
    Access access(L);
    for (const auto& [name, v] : blocks->items()) {
      if (L.is_bad("blocks." + name)) continue;
      s.blocks.push_back(detail::read_block(access, "blocks." + name, name, s.sample_rate_hz));
    }
  }
  // Controllers.
  if (const json* ctl = L.find("controllers"); ctl && ctl->is_object() && !ctl->empty()) {
    for (const auto& [name, v] : ctl->items()) {
      if (L.is_bad("controllers." + name)) continue;
      s.controllers.push_back(build_controller(L, name, s));
    }
  } else {
    L.add("controllers", "(missing)",
          "at least one controller is required: [controllers.pd] (a baseline: K, Lambda) "
          "and/or [controllers.smlc] (learning: K, Lambda, KL, N)");
  }
  // Controller names whose .mat variables would be one (pd-a and pd_a both write e_pd_a_um).
  std::map<std::string, std::string> mat_names;
  for (const ControllerConfig& c : s.controllers) {
    const auto [it, fresh] = mat_names.emplace(io::mat_variable_name(c.name), c.name);
    if (!fresh) {
      L.add("controllers." + c.name, quoted_name(c.name),
            "collides with controllers." + it->second + ": both become the .mat variables " + "*_" +
                it->first + "_* (- is written as _); rename one");
    }
  }
  const double dt = 1.0 / s.sample_rate_hz;
  for (const ControllerConfig& c : s.controllers) {
    if (c.is_lti()) continue;  // its blocks: check_feedback_blocks
    const std::string pre = "controllers." + c.name;
    std::vector<Problem> found =
        c.learning ? find_problems(c.smlc, dt, pre) : find_problems(c.pid, dt, pre);
    for (Problem& p : found) {
      if (L.is_bad(p.key)) continue;           // already reported (missing or wrong type)
      if (p.key == "sample_time_s") continue;  // sample_rate_hz has its own message
      // The value as the user wrote it (not as the configuration holds it: N = -3 is held as
      // 0, N = 1099511627776 as its clamp); a derived value (sp_s from sp_over_h) as computed.
      const json* given = L.find(p.key);
      const bool scalar = given && !given->is_object() && !given->is_array();
      L.add(p.key, scalar ? L.shown(p.key) : p.value, p.message, p.severity);
    }
  }
  {
    Access access(L);
    detail::check_feedback_blocks(access, s);
  }
  if (!check_run_size(L, s)) return std::nullopt;
  build_events(L, s);
  build_runs(L, s);
  if (std::any_of(L.problems.begin(), L.problems.end(),
                  [](const ScenarioProblem& p) { return p.is_error(); })) {
    return std::nullopt;
  }
  // The plant's size from its configuration, before it is built; then the plant and each
  // closed loop (a failure of a loop's analysis is the controller's, not the plant's).
  if (!check_plant_size(L, s)) return std::nullopt;
  try {
    const StateSpace pd = discrete_plant(s);
    if (pd.nstates() > kMaxPlantStates) {
      L.add("plant", std::to_string(pd.nstates()) + " states",
            "the discretised plant (delay included) must have at most 16 states for the "
            "simulator");
    } else if (pd.D().cwiseAbs().maxCoeff() != 0) {
      L.add("plant.D", format_value(pd.D()(0, 0)),
            "must be 0: the simulator measures q[k] before u[k] is applied (strictly proper "
            "plant; DESIGN.md section 4)");
    } else if (options.check_closed_loop) {
      const StateSpace pfs = controller_rate_plant(s);
      for (const ControllerConfig& c : s.controllers) {
        if (c.is_lti() || c.is_plugin()) {
          Access access(L);
          detail::check_feedback_loop(access, s, c);
          continue;
        }
        const PidConfig lin = c.learning ? PidConfig{c.smlc.K, c.smlc.Lambda, c.smlc.Gamma, 0.0}
                                         : PidConfig{c.pid.K, c.pid.Lambda, c.pid.Gamma, 0.0};
        const std::string pre = "controllers." + c.name + ".";
        const auto gain = [&](const char* leaf, double v) {
          return std::string(leaf) + " = " +
                 (L.given(pre + leaf) ? L.shown(pre + leaf) : format_value(v));
        };
        const std::string gains =
            gain("K", lin.K) + ", " + gain("Lambda", lin.Lambda) + ", " + gain("Gamma", lin.Gamma);
        try {
          if (!analysis::closed_loop_stable(pfs, lin, s.sensor.delay_samples)) {
            const auto m = analysis::loop_margins(pfs, lin, s.sensor.delay_samples);
            L.add("controllers." + c.name, gains,
                  "the closed loop of this controller's feedback part on the plant is unstable (" +
                      analysis::describe_margins(m) + "); lower K or Lambda");
          }
        } catch (const std::exception& e) {
          L.add("controllers." + c.name, gains,
                std::string("the closed loop of this controller's feedback part on the plant "
                            "cannot be analysed (") +
                    e.what() + "): gains this large overflow the arithmetic; lower K or Lambda");
        }
      }
    }
  } catch (const std::invalid_argument& e) {
    L.add("plant", "\"" + s.plant.type + "\"", std::string("cannot be built: ") + e.what());
  }
  if (std::any_of(L.problems.begin(), L.problems.end(),
                  [](const ScenarioProblem& p) { return p.is_error(); })) {
    return std::nullopt;
  }
  return s;
}

}  // namespace

LoadResult load_scenario_text(const std::string& text, const std::string& file_label,
                              const fs::path& base_dir, const LoadOptions& options, bool is_json) {
  LoadResult r;
  Loader L(file_label, base_dir);
  if (!detail::parse_text(text, file_label, is_json, L.tree, L.pos, L.problems, &L.raw)) {
    r.problems = L.problems;
    return r;
  }
  if (!options.run.empty()) {
    // A [[runs]] entry: its `set` first (positioned at the run's set in the file), then --set.
    L.set_run(options.run);
    const json* runs = L.find("runs");
    const json* run = nullptr;
    std::size_t index = 0;
    if (runs && runs->is_array()) {
      for (std::size_t i = 0; i < runs->size(); ++i) {
        const json& t = (*runs)[i];
        if (t.is_object() && t.contains("name") && t["name"] == options.run) {
          run = &t;
          index = i + 1;
        }
      }
    }
    if (!run) {
      std::string names;
      if (runs && runs->is_array()) {
        for (const json& t : *runs) {
          if (t.is_object() && t.contains("name") && t["name"].is_string()) {
            names += (names.empty() ? "" : ", ") + t["name"].get<std::string>();
          }
        }
      }
      r.problems.push_back({{"--run", "\"" + options.run + "\"",
                             "no [[runs]] entry of that name (the file has " +
                                 (names.empty() ? std::string("none") : names) + ")"},
                            file_label});
      return r;
    }
    Origin origin{file_label};
    const std::string key = "runs[" + std::to_string(index) + "].set";
    if (auto it = L.pos.find(key); it != L.pos.end()) {
      origin.line = it->second.first;
      origin.column = it->second.second;
    }
    if (run->contains("set") && (*run)["set"].is_array()) {
      for (const json& kv : (*run)["set"]) {
        if (kv.is_string()) L.apply_override(kv.get<std::string>(), origin);
      }
    }
  }
  for (const auto& kv : options.overrides) L.apply_override(kv);
  L.check_keys(L.tree, "");
  r.scenario = build(L, options, fs::path(file_label).stem().string());
  if (r.scenario && !options.run.empty()) {
    r.scenario->run = options.run;
    r.scenario->runs.clear();
  }
  r.problems = L.problems;
  return r;
}

LoadResult load_scenario(const fs::path& file, const LoadOptions& options) {
  if (options.text) {
    return load_scenario_text(*options.text, file.string(), file.parent_path(), options,
                              file.extension() == ".json");
  }
  std::string text;
  try {
    text = io::read_text_file(file);
  } catch (const std::invalid_argument& e) {
    LoadResult r;
    r.problems.push_back({{"", "", e.what()}, ""});
    return r;
  }
  return load_scenario_text(text, file.string(), file.parent_path(), options,
                            file.extension() == ".json");
}

namespace {

// Every run of a scenario: `load(options)` loads the source with the options given.
template <typename Load>
RunsLoadResult load_runs_with(const LoadOptions& options, const Load& load) {
  RunsLoadResult out;
  LoadOptions base_options = options;
  base_options.run.clear();
  LoadResult base = load(base_options);
  out.problems = base.problems;
  if (!base.ok()) return out;
  out.file_scenario = base.scenario;
  if (base.scenario->runs.empty()) {
    out.scenarios.push_back(std::move(*base.scenario));
    return out;
  }
  out.runs = base.scenario->runs;
  std::set<std::string> seen;
  for (const auto& p : base.problems) seen.insert(p.to_string());
  bool failed = false;
  std::vector<Scenario> runs;
  for (const RunSpec& spec : base.scenario->runs) {
    LoadOptions o = options;
    o.run = spec.name;
    LoadResult r = load(o);
    for (ScenarioProblem& p : r.problems) {
      // A problem of the file itself shows once, not once per run.
      ScenarioProblem without = p;
      without.run.clear();
      if (seen.count(without.to_string())) continue;
      out.problems.push_back(std::move(p));
    }
    if (r.ok()) {
      runs.push_back(std::move(*r.scenario));
    } else {
      failed = true;
    }
  }
  if (!failed) out.scenarios = std::move(runs);
  return out;
}

}  // namespace

RunsLoadResult load_scenario_runs(const fs::path& file, const LoadOptions& options_in) {
  // The file is read once (a FIFO has one reading), then each run loads from its text.
  LoadOptions options = options_in;
  if (!options.text) {
    try {
      options.text = std::make_shared<const std::string>(io::read_text_file(file));
    } catch (const std::invalid_argument& e) {
      RunsLoadResult out;
      out.problems.push_back({{"", "", e.what()}, ""});
      return out;
    }
  }
  return load_runs_with(options, [&](const LoadOptions& o) { return load_scenario(file, o); });
}

RunsLoadResult load_scenario_runs_text(const std::string& text, const std::string& file_label,
                                       const fs::path& base_dir, const LoadOptions& options,
                                       bool json) {
  return load_runs_with(options, [&](const LoadOptions& o) {
    return load_scenario_text(text, file_label, base_dir, o, json);
  });
}

}  // namespace smlc::scenario
