// Scenario loading: parse (TOML or JSON) -> raw tree with positions -> overrides -> key check
// -> typed values with defaults -> cross-key rules -> plant and closed-loop checks. This file is
// the driver: build() calls each part's loader (loader.hpp lists the files) in an order that
// fixes the order of the problems reported; every key is in the one key table (keys.cpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "loader.hpp"
#include "smlc/io/files.hpp"
#include "smlc/scenario/limits.hpp"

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

namespace {

using detail::Loader;

std::optional<Scenario> build(Loader& L, const LoadOptions& options, const std::string& stem) {
  Scenario s;
  s.source_file = L.label();
  // The name names the .mat file: one naming rule (io::name_rule_problem); a name taken from the
  // file's stem is made to follow it.
  s.name = L.str("name", io::to_rule_name(stem));
  if (L.usable("name")) {
    if (const std::string rule = io::name_rule_problem(s.name); !rule.empty()) {
      L.add("name", detail::quoted_name(s.name), rule);
    }
  }
  s.description = L.str("description", "");
  s.seed = static_cast<std::uint64_t>(L.integer("seed", 1));
  s.allow_undersampled_basis = L.boolean("allow_undersampled_basis", false);
  s.divergence_bound_factor = L.num("divergence_bound_factor", 1000.0);
  s.divergence_bound_um = L.num("divergence_bound_um", 0.0);
  detail::read_disturbance(L, s);
  detail::read_sensor(L, s);
  detail::build_timing(L, s);
  detail::check_disturbance(L, s);
  detail::build_plant(L, s);
  detail::build_sensor_side(detail::key_access(L), s);
  detail::build_controllers(L, s);
  if (!detail::check_run_size(L, s)) return std::nullopt;
  detail::build_events(L, s);
  detail::build_runs(L, s);
  if (std::any_of(L.problems.begin(), L.problems.end(),
                  [](const ScenarioProblem& p) { return p.is_error(); })) {
    return std::nullopt;
  }
  // The plant's size from its configuration, before it is built; then the plant and each
  // closed loop (a failure of a loop's analysis is the controller's, not the plant's).
  if (!detail::check_plant_size(L, s)) return std::nullopt;
  try {
    const StateSpace pd = discrete_plant(s);
    if (detail::check_discrete_plant(L, pd) && options.check_closed_loop) {
      detail::check_closed_loops(L, s);
    }
  } catch (const std::invalid_argument& e) {
    L.add("plant", "\"" + s.plant.type + "\"", std::string("cannot be built: ") + e.what());
  }
  if (std::any_of(L.problems.begin(), L.problems.end(),
                  [](const ScenarioProblem& p) { return p.is_error(); })) {
    return std::nullopt;
  }
  {
    detail::Access access(L);  // rc*, afc*: their tuning and check on the loop (load_peers.cpp)
    detail::resolve_peers(access, s, options.check_closed_loop);
    detail::resolve_smlc_gain(access, s);  // smlc* with target_factor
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
  if (!options.run.empty() && !detail::apply_run(L, options.run, file_label, r.problems)) {
    return r;  // no [[runs]] entry of that name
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

}  // namespace smlc::scenario
