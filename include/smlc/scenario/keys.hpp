#pragma once
/// The one key table of scenario files, `--set` and summary.json's `config` (DESIGN.md
/// section 6; docs/scenario.md shows it). Controller keys are written controllers.<pd*>.KEY
/// (baselines: names starting with "pd") and controllers.<smlc*>.KEY (learning controllers).
/// Real-time: no.
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace smlc::scenario {

enum class KeyType : unsigned char {
  kBool,
  kInt,
  kFloat,
  kString,
  kIntArray,
  kFloatArray,
  kStringArray,
  kMatrix,  ///< array of rows, each an array of floats
};
[[nodiscard]] std::string_view to_string(KeyType t) noexcept;

struct KeySpec {
  std::string_view key;  ///< dotted; "controllers.<pd*>.K" for every baseline
  KeyType type;
  std::string_view unit;          ///< "Hz", "A/(um/s)", "-" for none
  std::string_view default_text;  ///< as written in docs ("" = required or derived, see doc)
  std::string_view doc;           ///< what it is (with the paper's equation)
  double lo = -std::numeric_limits<double>::infinity();  ///< numeric range (arrays: each item)
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;                     ///< lo itself not allowed
  std::vector<std::string_view> choices{};  ///< allowed strings (empty: any)
  std::string_view applies_to{};            ///< plant.type values it applies to ("" = always)
};

/// Every key, in documentation (and resolved-output) order.
[[nodiscard]] const std::vector<KeySpec>& key_table();

/// The spec of a concrete key ("controllers.smlc_paper.KL" matches controllers.<smlc*>.KL);
/// nullptr when unknown.
[[nodiscard]] const KeySpec* find_key(std::string_view key);

/// The closest valid key to an unknown one (edit distance on the last component among the keys
/// of the same table, then on the whole key); "" when nothing is close.
[[nodiscard]] std::string suggest_key(std::string_view unknown);

/// The closest top-level table name to an unknown table ("plantt" -> "plant"); "" if none.
[[nodiscard]] std::string suggest_table(std::string_view unknown);

/// Levenshtein distance.
[[nodiscard]] int edit_distance(std::string_view a, std::string_view b);

/// The rule of a numeric key as text with its unit: "must be > 0 Hz", "must be in [1, 10]".
[[nodiscard]] std::string range_rule(const KeySpec& spec);

/// The key table as a Markdown table (docs/scenario.md embeds it; a test keeps them equal).
[[nodiscard]] std::string key_table_markdown();

}  // namespace smlc::scenario
