#include "smlc/analysis/convergence_json.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

namespace smlc::analysis {

std::string report_json(const ConvergenceReport& r, int indent) {
  const nlohmann::json j = {{"verdict", to_string(r.verdict)},
                            {"convergence_factor", r.exact.factor_per_period},
                            {"phase_limit_hz", std::isfinite(r.frequency.phase_limit_hz)
                                                   ? nlohmann::json(r.frequency.phase_limit_hz)
                                                   : nlohmann::json(nullptr)},
                            {"rational_approximation", r.exact.rational_approximation},
                            {"hints", r.hints},
                            {"notes", r.notes}};
  return j.dump(indent);
}

}  // namespace smlc::analysis
