// The Loader of scenario files: parse (TOML or JSON) -> raw tree with positions -> overrides
// -> key check against the key table (keys.cpp). The parts' loader files read their keys
// through it (loader.hpp).
#include "loader.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "smlc/io/files.hpp"
#include "smlc/scenario/limits.hpp"

namespace smlc::scenario::detail {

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

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

std::string quoted_name(const std::string& name) {
  return json(name).dump(-1, ' ', true, json::error_handler_t::replace);
}
std::string shown_name(const std::string& name) {
  const std::string q = quoted_name(name);
  return q.substr(1, q.size() - 2);
}

namespace {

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

}  // namespace

void Loader::add(const std::string& key, const std::string& value, const std::string& message,
                 Problem::Severity sev) {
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

void Loader::apply_override(const std::string& kv, const Origin& origin) {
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
    problems.push_back({{escape_control(key.substr(0, 80)) + (key.size() > 80 ? "..." : ""),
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

void Loader::check_keys(const json& node, const std::string& path) {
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
      } else if (!starts_with(k, "pd") && !starts_with(k, "smlc") && !detail::is_peer_name(k) &&
                 !detail::is_lti_table(v)) {
        add(full, "{...}",
            "controller names must start with pd (a baseline), smlc (a learning controller), "
            "rc or afc (the peers: docs/controllers.md), or the table must have type = \"lti\" "
            "(docs/controller.md)");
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
        add(full, "{...}", "unknown table" + (hint.empty() ? "" : " (did you mean " + hint + "?)"));
        bad_.insert(full);
      } else {
        unknown(full, "{...}", "unknown table");
      }
      continue;
    }
    const KeySpec* spec = find_key(full);
    if (!spec) {
      if (starts_with(full, "controllers.") && !starts_with(full, "controllers.smlc") &&
          !detail::is_peer_name(full.substr(12)) && find_key("controllers.smlc." + k)) {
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

const json* Loader::find(const std::string& key) const {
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

Matrix Loader::matrix(const std::string& key, bool& ok) {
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

void Loader::unknown(const std::string& full, const std::string& value, const std::string& what) {
  const std::string hint = suggest_key(full);
  add(full, value, what + (hint.empty() ? "" : " (did you mean " + hint + "?)"));
  bad_.insert(full);
}

void Loader::check_range(const KeySpec& spec, const std::string& key, const json& v) {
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

void Loader::check_array_of_tables(const std::string& name, const json& v) {
  const bool all_tables =
      v.is_array() && std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_object(); });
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

}  // namespace smlc::scenario::detail
