#pragma once
// Internal to the scenario loader: raw trees and their positions.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "smlc/scenario/scenario.hpp"

namespace smlc::scenario::detail {

/// Dotted key -> (line, column) of where it was written.
using Positions = std::map<std::string, std::pair<int, int>>;

/// A value as messages print it: integers as they are, other numbers in their shortest
/// round-trip form with a decimal point or exponent (25.0, 1e+308, 0.1), strings quoted,
/// arrays.
std::string value_text(const nlohmann::json& v);

/// Dotted key -> the text of its scalar value as written in the file (or after --set's =).
using Raw = std::map<std::string, std::string>;

/// Parses TOML (or JSON) into nested objects; a summary.json gives its "config". On failure
/// appends the problem (with line and column) and returns false. The text is first checked
/// against the limits of scenario/limits.hpp. With `raw`, the TOML source text of each key's
/// scalar value is kept there (messages quote values as written).
bool parse_text(const std::string& text, const std::string& label, bool is_json,
                nlohmann::json& out, Positions& pos, std::vector<ScenarioProblem>& problems,
                Raw* raw = nullptr);

/// The value of a --set: a TOML value ("3", "1e-3", "[1, 2]", "true", "\"x\""), else the text as
/// a string (a bare word).
nlohmann::json parse_override_value(const std::string& text);

/// The resolved configuration as nested ordered JSON (to_json's tree).
nlohmann::ordered_json resolved_tree(const Scenario& s);

/// What load_sensor_side.cpp's runout/flutter/metrics read keys through (the Loader of
/// loader.hpp behind it, adapted by key_access): typed
/// values with defaults for absent or bad keys, and error reporting with the key's position.
struct KeyAccess {
  std::function<bool(const std::string&)> given;   ///< written (file or --set)
  std::function<bool(const std::string&)> usable;  ///< written and of the right type and range
  std::function<double(const std::string&, double)> num;
  std::function<bool(const std::string&, bool)> boolean;
  std::function<std::string(const std::string&, const std::string&)> str;
  std::function<std::vector<double>(const std::string&)> floats;  ///< empty when not usable
  std::function<std::vector<int>(const std::string&)> ints;       ///< empty when not usable
  std::function<std::string(const std::string&)> text;  ///< the value as messages print it
  /// An error at key: "key = value: rule".
  std::function<void(const std::string&, const std::string&, const std::string&)> error;
  std::filesystem::path base;  ///< the scenario's folder (relative files)
};

/// Keys runout.*, flutter.*, metrics.* (load_sensor_side.cpp): fills s.runout, s.flutter and
/// s.metrics, reading table files, and reports every problem through k.error. Needs
/// s.sample_rate_hz, s.seed and s.disturbance.f0_hz resolved.
void build_sensor_side(const KeyAccess& k, Scenario& s);
/// What load_lti.cpp needs of the loader (loader.hpp's Access adapts the Loader to it): values of
/// keys that were given with the right type, and problems placed at their key's position.
class LoaderAccess {
 public:
  virtual ~LoaderAccess() = default;
  /// The value of a key given with the right type (nullptr: absent, or already reported).
  [[nodiscard]] virtual const nlohmann::json* usable(const std::string& key) const = 0;
  [[nodiscard]] virtual bool given(const std::string& key) const = 0;
  virtual void add(const std::string& key, const std::string& value, const std::string& message,
                   Problem::Severity severity = Problem::Severity::kError) = 0;
  /// The folder relative paths are resolved against.
  [[nodiscard]] virtual const std::filesystem::path& base() const = 0;
};

// --- feedback blocks, lti controllers and the learning plug-in (load_lti.cpp)

/// A block's keys under `prefix` ("blocks.n1", or "controllers.pid" for an lti controller's own
/// block), with every problem of its own keys reported.
BlockConfig read_block(LoaderAccess& L, const std::string& prefix, const std::string& name,
                       double sample_rate_hz);
/// An lti controller's keys (type, its own block, filters).
void read_lti_controller(LoaderAccess& L, ControllerConfig& c, double sample_rate_hz);
/// The plug-in keys of an smlc* controller (feedback, learn_from, inject) and the rules they
/// put on K, Lambda and Gamma. Returns true when the controller is a plug-in.
bool read_plugin_keys(LoaderAccess& L, ControllerConfig& c);
/// The checks that need the whole scenario: filters and feedback name existing tables, every
/// block discretises at its rate, below Nyquist, stable, its rate dividing the plant's.
void check_feedback_blocks(LoaderAccess& L, const Scenario& s);
/// The closed loop of an lti controller (or a plug-in's feedback) on the scenario's plant,
/// lifted exactly to Ts (analysis::lifted_loop): an error when a pole is outside the unit circle.
void check_feedback_loop(LoaderAccess& L, const Scenario& s, const ControllerConfig& c);
/// Whether a [controllers.<name>] table is an lti controller (its `type` is "lti").
bool is_lti_table(const nlohmann::json& table);

// --- the peers: rc* and afc* (load_peers.cpp)

/// Whether a controller name is a peer's (rc..., afc...).
bool is_peer_name(std::string_view name);
/// A peer's keys (feedback, inject, period_s, its gains); gains not given are left to tune.
void read_peer_controller(LoaderAccess& L, ControllerConfig& c, const Scenario& s);
/// Tunes each peer's gains not given by its own analysis (docs/controllers.md) and checks its
/// stability on the loop (when `check_stability`); needs the controllers' feedback checked
/// (check_feedback_blocks).
void resolve_peers(LoaderAccess& L, Scenario& s, bool check_stability);
/// smlc* with target_factor: K_L tuned by the SMLC's own convergence analysis (the rule at the
/// definition); a warning when the target is not reached, an error when no K_L tried converges.
void resolve_smlc_gain(LoaderAccess& L, Scenario& s);

}  // namespace smlc::scenario::detail
