#pragma once
/// The registry of built-in plants, by name, as scenario files and `smlc bode --plant` name them.
///   vcm        Eq. (22) with Table 1: rigid body + two resonances (5.2, 6.1 kHz) + delay T_d
///              (Pade order 3 by default, exact discrete delay or none selectable).
///   vcm_rigid  the nominal rigid-body model k/s^2 (no resonances, no delay).
///   ieej_v1    the IEEJ HDD benchmark's plant, case PlantOptions::ieej_case (smlc/plant/ieej.hpp):
///              7 modes, loop gain factor, 10 us delay; input A, output tracks.
/// Units: input current A, output position um, time s. Real-time: no (setup).
#include <string>
#include <vector>

#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"

namespace smlc {

/// Which part of Table 1's T_d the model uses (DESIGN.md section 2).
enum class DelayConvention {
  kTable1,         ///< T_d as Table 1 gives it (88 us, including its 11 kHz ZOH half-sample)
  kTransportOnly,  ///< T_d minus the half sample of Table 1's 11 kHz ZOH (42.55 us by default)
};
/// "table1" (alias "full") or "transport"; throws std::invalid_argument otherwise.
[[nodiscard]] DelayConvention parse_delay_convention(const std::string& name);
[[nodiscard]] std::string to_string(DelayConvention c);

/// Table 1's sampling frequency F_s (Hz), whose ZOH half-sample T_d includes.
inline constexpr double kTable1SampleRateHz = 11000.0;

/// How a built-in plant is built. Defaults: the paper's model (Table 1, Pade 3, T_d = 88 us).
struct PlantOptions {
  VcmParameters vcm{};                   ///< Table 1 values, overridable
  DelayModel delay = DelayModel::kPade;  ///< pade | exact | none
  int pade_order = 3;                    ///< 1..10 (the paper: 3)
  DelayConvention delay_convention = DelayConvention::kTable1;
  C2dMethod method = C2dMethod::kZoh;  ///< discretisation (delay pade/none; exact needs zoh)
  int ieej_case = 1;                   ///< ieej_v1: the benchmark case, 1..30
};

/// The Table 1 keys accepted by set_vcm_parameter: k, f1_hz, f2_hz, zeta1, zeta2, gamma1,
/// gamma2, Td_s (units: um/(A s^2), Hz, Hz, 1, 1, 1, 1, s).
[[nodiscard]] std::vector<std::string> vcm_parameter_keys();
/// Overrides one Table 1 value; throws naming the key (with the list of valid keys) when it is
/// unknown. The value is checked when the plant is built (validate(VcmParameters)).
void set_vcm_parameter(VcmParameters& p, const std::string& key, double value);

/// The delay the model uses (s): vcm.delay_s, minus 0.5 / 11 kHz for kTransportOnly (throws if
/// that would be negative).
[[nodiscard]] double effective_delay_s(const PlantOptions& o);

struct BuiltinPlantInfo {
  std::string name;
  std::string summary;
};
[[nodiscard]] std::vector<BuiltinPlantInfo> builtin_plants();
[[nodiscard]] bool is_builtin_plant(const std::string& name);

/// The continuous model (dt = 0). Throws for an unknown name (listing the known ones) and for
/// delay = exact (an exact delay exists only in discrete time).
[[nodiscard]] StateSpace builtin_plant_continuous(const std::string& name,
                                                  const PlantOptions& o = {});
/// The discrete model at sample_rate_hz: c2d of the continuous model by o.method, or for
/// delay = exact the ZOH with floor(Td fs) + 1 stored inputs (9 at 100 kHz with 88 us).
[[nodiscard]] StateSpace builtin_plant_discrete(const std::string& name, double sample_rate_hz,
                                                const PlantOptions& o = {});
/// A text description: the model, its parameters, its delay convention, and every state with
/// its unit, in state order (sample_rate_hz = 0: the continuous model).
[[nodiscard]] std::string builtin_plant_description(const std::string& name,
                                                    const PlantOptions& o = {},
                                                    double sample_rate_hz = 0.0);

}  // namespace smlc
