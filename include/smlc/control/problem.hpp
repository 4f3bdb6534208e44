#pragma once
/// One problem found in a configuration: the dotted key the user typed, its value at full
/// precision, the rule it breaks (with its unit), and whether it is an error or a warning.
/// Shared by the controller validation (smlc/control/validate.hpp) and the scenario validator.
/// Real-time: no.
#include <string>
#include <string_view>
#include <vector>

namespace smlc {

struct Problem {
  enum class Severity : unsigned char { kError = 0, kWarning = 1 };
  std::string key;      ///< dotted key, e.g. "controllers.smlc.N"
  std::string value;    ///< the offending value as text, numbers at full precision (%.17g)
  std::string message;  ///< the rule, with its unit, e.g. "must be > 0 s (the learning period)"
  Severity severity = Severity::kError;

  /// "key = value: message" (with "warning: " in front for a warning), control characters
  /// escaped (escape_control).
  [[nodiscard]] std::string to_string() const;
};

/// A number at full precision (%.17g), as every message prints it; "nan", "inf", "-inf" too.
[[nodiscard]] std::string format_value(double v);

/// Text as a message shows it: control characters (bytes below 0x20 and 0x7f) written as \n,
/// \t, \r or \xHH, so that nothing a user typed reaches the terminal raw (an escape sequence,
/// a carriage return overwriting the line, a newline faking a second message). With
/// keep_newlines, '\n' and '\t' stay (a multi-line report). Other bytes are unchanged.
[[nodiscard]] std::string escape_control(std::string_view text, bool keep_newlines = false);

/// True when any problem is an error.
[[nodiscard]] bool has_errors(const std::vector<Problem>& problems) noexcept;

/// The errors (or the warnings) alone.
[[nodiscard]] std::vector<Problem> errors_of(const std::vector<Problem>& problems);
[[nodiscard]] std::vector<Problem> warnings_of(const std::vector<Problem>& problems);

/// All problems, one per line (to_string()), in order.
[[nodiscard]] std::string join_problems(const std::vector<Problem>& problems);

}  // namespace smlc
