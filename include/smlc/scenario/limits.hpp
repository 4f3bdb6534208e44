#pragma once
/// Size limits of scenario input and of the runs it asks for, checked before anything is parsed
/// or allocated for them (the loader refuses a scenario beyond one, naming the limit). The
/// text is pre-scanned (a small lexer that skips strings and comments) for its size, nesting
/// depth, key lengths and number of keys and values, so that a hostile file (a dotted header of
/// 24 000 parts, a million keys) is refused with its line and the limit instead of exhausting
/// the stack or memory in the TOML/JSON parsers and the loader's own tree walk. Every limit is
/// far above what a scenario needs (docs/scenario.md, "Limits"). Real-time: no.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace smlc::scenario {

/// Bytes of a scenario or plant file's text (the paper's scenarios are under 4 kB; an rro_um
/// table of 100 000 samples is about 2 MB).
inline constexpr std::size_t kMaxTextBytes = std::size_t{8} << 20;
/// Nesting depth: table header parts + key parts + open arrays and inline tables (a scenario
/// needs at most 4: [plant] A = [[...]]; summary.json about 6).
inline constexpr int kMaxNesting = 32;
/// Bytes of a full dotted key path (table header and key together).
inline constexpr std::size_t kMaxKeyPathBytes = 512;
/// Keys (key = value pairs, inline ones included, and table headers).
inline constexpr std::int64_t kMaxKeys = 20'000;
/// Values (array entries and keys' values).
inline constexpr std::int64_t kMaxValues = 2'000'000;
/// The same two limits for JSON, which is also a summary.json (its config is read, beside the
/// per-period metrics of a long run: 1e5 periods of 2 controllers are about 8 MB).
inline constexpr std::size_t kMaxJsonTextBytes = std::size_t{64} << 20;
inline constexpr std::int64_t kMaxJsonValues = 8'000'000;

/// Samples of a run (about 8 minutes per controller at the simulator's 20 M samples/s).
inline constexpr std::int64_t kMaxTicks = 10'000'000'000;
/// Disturbance periods of a run (each keeps its per-period metrics, listed in summary.json).
inline constexpr std::int64_t kMaxPeriods = 1'000'000;
/// Recorded values of a run: samples / record.decimation x (1 + controllers x signals)
/// (8 bytes each in memory: 256 MiB).
inline constexpr std::int64_t kMaxRecordedValues = std::int64_t{1} << 25;
/// Harmonics of the periodic disturbance.
inline constexpr int kMaxHarmonics = 1000;

/// A limit the text exceeds: where (1-based; 0 when not one place) and what.
struct TextLimitProblem {
  int line = 0, column = 0;
  std::string message;  ///< names the quantity, its value and the limit
};

/// Pre-scans TOML (or JSON) text against the limits above. Linear in the text, O(depth) memory.
[[nodiscard]] std::optional<TextLimitProblem> check_text_limits(std::string_view text,
                                                                bool is_json);

/// The same rules for the dotted key of a --set override (parts and length).
[[nodiscard]] std::optional<std::string> check_key_path_limits(std::string_view key);

}  // namespace smlc::scenario
