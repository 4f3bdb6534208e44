#include "smlc/version.hpp"

namespace smlc {
std::string version() { return SMLC_VERSION; }
}  // namespace smlc
