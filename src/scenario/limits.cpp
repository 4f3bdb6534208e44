// The pre-scan of scenario text (limits.hpp): a lexer that knows TOML's strings, comments,
// table headers, keys and values (and JSON's strings and brackets) just well enough to measure
// nesting, key lengths and counts. It never builds anything: linear time, O(depth) memory. The
// parsers still decide what is valid; this only refuses what is too big for them.
#include "smlc/scenario/limits.hpp"

#include <vector>

namespace smlc::scenario {
namespace {

struct Level {
  char kind;        // '[' array, '{' inline table (or JSON object)
  int depth;        // depth of the container's own entries' parent
  std::size_t len;  // key path bytes up to the container
};

class Scanner {
 public:
  Scanner(std::string_view t, std::int64_t max_values) : t_(t), max_values_(max_values) {}

  std::optional<TextLimitProblem> run_toml() {
    enum class Mode { kLineStart, kHeader, kAfterHeader, kKey, kValue };
    Mode mode = Mode::kLineStart;
    int header_depth = 0;  // parts of the current [table] header (+1 for [[array]])
    std::size_t header_len = 0;
    int parts = 0;            // parts of the key being read
    std::size_t key_len = 0;  // its bytes
    int key_base = 0;         // depth the key starts from
    std::size_t key_base_len = 0;
    int cur = 0;  // depth of the value being read
    std::size_t cur_len = 0;
    bool array_header = false;
    std::vector<Level> stack;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (c == '\n') {
        newline();
        if ((mode == Mode::kValue || mode == Mode::kKey) && !stack.empty()) continue;
        mode = Mode::kLineStart;
        continue;
      }
      if (c == ' ' || c == '\t' || c == '\r') {
        ++i_;
        continue;
      }
      if (c == '#') {
        while (i_ < t_.size() && t_[i_] != '\n') ++i_;
        continue;
      }
      switch (mode) {
        case Mode::kLineStart:
          if (c == '[') {
            mark();
            ++i_;
            array_header = i_ < t_.size() && t_[i_] == '[';
            if (array_header) ++i_;
            mode = Mode::kHeader;
            parts = 1;
            key_len = 0;
            continue;
          }
          mode = Mode::kKey;
          mark();
          parts = 1;
          key_len = 0;
          key_base = header_depth;
          key_base_len = header_len;
          stack.clear();
          continue;  // the character is read again as part of the key
        case Mode::kHeader:
          if (c == ']') {
            header_depth = parts + (array_header ? 1 : 0);
            header_len = key_len;
            while (i_ < t_.size() && t_[i_] == ']') ++i_;
            if (auto p = count_key()) return p;
            if (auto p = check_depth(header_depth, header_len)) return p;
            mode = Mode::kAfterHeader;
            continue;
          }
          if (auto p = key_char(parts, key_len)) return p;
          if (auto p = check_depth(parts + (array_header ? 1 : 0), key_len)) return p;
          continue;
        case Mode::kAfterHeader:
          ++i_;  // junk after a header: the parser reports it
          continue;
        case Mode::kKey:
          if (c == '}' && !stack.empty()) {  // an empty inline table, {}
            ++i_;
            cur = stack.back().depth;
            cur_len = stack.back().len;
            stack.pop_back();
            mode = Mode::kValue;
            continue;
          }
          if (c == '=') {
            ++i_;
            cur = key_base + parts;
            cur_len = key_base_len + key_len;
            if (auto p = count_key()) return p;
            if (auto p = count_value()) return p;
            if (auto p = check_depth(cur, cur_len)) return p;
            mode = Mode::kValue;
            continue;
          }
          if (auto p = key_char(parts, key_len)) return p;
          if (auto p = check_depth(key_base + parts, key_base_len + key_len)) return p;
          continue;
        case Mode::kValue:
          if (c == '"' || c == '\'') {
            skip_string();
            continue;
          }
          if (c == '[' || c == '{') {
            mark();
            ++i_;
            stack.push_back({c, cur, cur_len});
            if (c == '[') {
              ++cur;
              if (auto p = check_depth(cur, cur_len)) return p;
              if (auto p = count_value()) return p;
            } else {
              if (auto p = check_depth(cur + 1, cur_len)) return p;
              mode = Mode::kKey;
              parts = 1;
              key_len = 0;
              key_base = cur;
              key_base_len = cur_len;
            }
            continue;
          }
          if (c == ']' || c == '}') {
            ++i_;
            if (!stack.empty()) {
              cur = stack.back().depth;
              cur_len = stack.back().len;
              stack.pop_back();
            }
            continue;
          }
          if (c == ',') {
            mark();
            ++i_;
            if (auto p = count_value()) return p;
            if (!stack.empty() && stack.back().kind == '{') {
              mode = Mode::kKey;
              parts = 1;
              key_len = 0;
              key_base = stack.back().depth;
              key_base_len = stack.back().len;
            }
            continue;
          }
          ++i_;
          continue;
      }
    }
    return std::nullopt;
  }

  std::optional<TextLimitProblem> run_json() {
    std::vector<Level> stack;
    std::size_t last_string = 0, pending = 0;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (c == '\n') {
        newline();
        continue;
      }
      if (c == '"') {
        const std::size_t from = i_;
        skip_string();
        last_string = i_ - from;
        continue;
      }
      if (c == '{' || c == '[') {
        mark();
        ++i_;
        const std::size_t len = (stack.empty() ? 0 : stack.back().len) + pending;
        stack.push_back({c, static_cast<int>(stack.size()) + 1, len});
        pending = 0;
        if (auto p = check_depth(static_cast<int>(stack.size()), len)) return p;
        if (auto p = count_value()) return p;
        continue;
      }
      if (c == '}' || c == ']') {
        ++i_;
        if (!stack.empty()) stack.pop_back();
        continue;
      }
      if (c == ':') {
        mark();
        ++i_;
        pending = last_string;
        if (auto p = count_key()) return p;
        const std::size_t len = (stack.empty() ? 0 : stack.back().len) + pending;
        if (auto p = check_depth(static_cast<int>(stack.size()), len)) return p;
        continue;
      }
      if (c == ',') {
        mark();
        ++i_;
        pending = 0;
        if (auto p = count_value()) return p;
        continue;
      }
      ++i_;
    }
    return std::nullopt;
  }

 private:
  void newline() {
    ++i_;
    ++line_;
    line_start_ = i_;
  }
  void mark() {
    mark_line_ = line_;
    mark_column_ = static_cast<int>(i_ - line_start_) + 1;
  }
  TextLimitProblem at(std::string message) const {
    return {mark_line_, mark_column_, std::move(message)};
  }

  // A character of a key or header: a dot separates parts; a quoted part is skipped whole.
  std::optional<TextLimitProblem> key_char(int& parts, std::size_t& key_len) {
    const std::size_t from = i_;
    const char c = t_[i_];
    if (c == '"' || c == '\'') {
      skip_string();
    } else {
      if (c == '.') ++parts;
      ++i_;
    }
    key_len += i_ - from;
    return std::nullopt;
  }

  std::optional<TextLimitProblem> check_depth(int depth, std::size_t len) const {
    if (depth > kMaxNesting) {
      return at("nested more than " + std::to_string(kMaxNesting) +
                " levels deep (table header parts + key parts + open arrays and inline "
                "tables); a scenario needs at most 4. The limit is " +
                std::to_string(kMaxNesting) + " levels");
    }
    if (len > kMaxKeyPathBytes) {
      return at("a key path (table header and key) longer than " +
                std::to_string(kMaxKeyPathBytes) +
                " bytes; scenario keys are under 64. The limit is " +
                std::to_string(kMaxKeyPathBytes) + " bytes");
    }
    return std::nullopt;
  }
  std::optional<TextLimitProblem> count_key() {
    if (++keys_ > kMaxKeys) {
      return at("more than " + std::to_string(kMaxKeys) +
                " keys and tables; a scenario has under a few hundred. The limit is " +
                std::to_string(kMaxKeys) + " (split the runs over several files)");
    }
    return std::nullopt;
  }
  std::optional<TextLimitProblem> count_value() {
    if (++values_ > max_values_) {
      return at("more than " + std::to_string(max_values_) +
                " values (keys and array entries); the longest table a scenario takes, "
                "rro_um, needs one per sample of a period. The limit is " +
                std::to_string(max_values_));
    }
    return std::nullopt;
  }

  // Skips a TOML or JSON string starting at i_ ("...", '...', """...""", '''...''').
  void skip_string() {
    const char q = t_[i_];
    const bool triple = t_.substr(i_, 3) == std::string_view(q == '"' ? "\"\"\"" : "'''");
    i_ += triple ? 3 : 1;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (c == '\\' && q == '"') {
        i_ += 2;
        continue;
      }
      if (c == '\n') {
        if (!triple) return;  // an unterminated one-line string: the parser reports it
        newline();
        continue;
      }
      if (c == q &&
          (!triple || t_.substr(i_, 3) == std::string_view(q == '"' ? "\"\"\"" : "'''"))) {
        i_ += triple ? 3 : 1;
        return;
      }
      ++i_;
    }
  }

  std::string_view t_;
  std::size_t i_ = 0, line_start_ = 0;
  int line_ = 1, mark_line_ = 1, mark_column_ = 1;
  std::int64_t max_values_;
  std::int64_t keys_ = 0, values_ = 0;
};

}  // namespace

std::optional<TextLimitProblem> check_text_limits(std::string_view text, bool is_json) {
  const std::size_t max_bytes = is_json ? kMaxJsonTextBytes : kMaxTextBytes;
  if (text.size() > max_bytes) {
    return TextLimitProblem{0, 0,
                            std::to_string(text.size()) + " bytes: larger than the limit of " +
                                std::to_string(max_bytes) + " bytes for a " +
                                (is_json ? "JSON scenario or summary.json"
                                         : "scenario or plant file (the paper's scenarios are "
                                           "under 4 kB)")};
  }
  Scanner s(text, is_json ? kMaxJsonValues : kMaxValues);
  return is_json ? s.run_json() : s.run_toml();
}

std::optional<std::string> check_key_path_limits(std::string_view key) {
  int parts = 1;
  for (char c : key) parts += c == '.';
  if (parts > kMaxNesting) {
    return "the key has " + std::to_string(parts) + " parts; the limit is " +
           std::to_string(kMaxNesting) + " (a scenario key has at most 3)";
  }
  if (key.size() > kMaxKeyPathBytes) {
    return "the key is " + std::to_string(key.size()) + " bytes long; the limit is " +
           std::to_string(kMaxKeyPathBytes) + " bytes";
  }
  return std::nullopt;
}

}  // namespace smlc::scenario
