#pragma once
// Internal to the scenario loader: raw trees and their positions.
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

}  // namespace smlc::scenario::detail
