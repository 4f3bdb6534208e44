#pragma once
#include <string>

namespace smlc {
/// The library version, "major.minor.patch".
[[nodiscard]] std::string version();
}  // namespace smlc
