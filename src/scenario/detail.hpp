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

/// What a loader file outside load.cpp reads keys through (load.cpp's Loader behind it): typed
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

}  // namespace smlc::scenario::detail
