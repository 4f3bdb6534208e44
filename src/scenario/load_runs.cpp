// Scenario tables [[runs]]: each a folder name and a list of "key=value" overrides; a --run
// applies one, and load_scenario_runs loads every run of a file. Called by load.cpp; the keys
// (runs[].KEY) are in the key table (keys.cpp).
#include <cctype>
#include <set>

#include "loader.hpp"
#include "smlc/io/files.hpp"

namespace smlc::scenario {
namespace detail {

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

bool apply_run(Loader& L, const std::string& run, const std::string& file_label,
               std::vector<ScenarioProblem>& problems) {
  // A [[runs]] entry: its `set` first (positioned at the run's set in the file), then --set.
  L.set_run(run);
  const json* runs = L.find("runs");
  const json* entry = nullptr;
  std::size_t index = 0;
  if (runs && runs->is_array()) {
    for (std::size_t i = 0; i < runs->size(); ++i) {
      const json& t = (*runs)[i];
      if (t.is_object() && t.contains("name") && t["name"] == run) {
        entry = &t;
        index = i + 1;
      }
    }
  }
  if (!entry) {
    std::string names;
    if (runs && runs->is_array()) {
      for (const json& t : *runs) {
        if (t.is_object() && t.contains("name") && t["name"].is_string()) {
          names += (names.empty() ? "" : ", ") + t["name"].get<std::string>();
        }
      }
    }
    problems.push_back({{"--run", "\"" + run + "\"",
                         "no [[runs]] entry of that name (the file has " +
                             (names.empty() ? std::string("none") : names) + ")"},
                        file_label});
    return false;
  }
  Origin origin{file_label};
  const std::string key = "runs[" + std::to_string(index) + "].set";
  if (auto it = L.pos.find(key); it != L.pos.end()) {
    origin.line = it->second.first;
    origin.column = it->second.second;
  }
  if (entry->contains("set") && (*entry)["set"].is_array()) {
    for (const json& kv : (*entry)["set"]) {
      if (kv.is_string()) L.apply_override(kv.get<std::string>(), origin);
    }
  }
  return true;
}

}  // namespace detail

namespace fs = std::filesystem;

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
