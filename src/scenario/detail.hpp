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

/// A value as messages print it: numbers at full precision (%.17g), strings quoted, arrays.
std::string value_text(const nlohmann::json& v);

/// Parses TOML (or JSON) into nested objects; a summary.json gives its "config". On failure
/// appends the problem (with line and column) and returns false.
bool parse_text(const std::string& text, const std::string& label, bool is_json,
                nlohmann::json& out, Positions& pos, std::vector<ScenarioProblem>& problems);

/// The value of a --set: a TOML value ("3", "1e-3", "[1, 2]", "true", "\"x\""), else the text as
/// a string (a bare word).
nlohmann::json parse_override_value(const std::string& text);

/// The resolved configuration as nested ordered JSON (to_json's tree).
nlohmann::ordered_json resolved_tree(const Scenario& s);

}  // namespace smlc::scenario::detail
