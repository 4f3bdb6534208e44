// Scenario keys disturbance.*: the input-side periodic disturbance (bias, harmonics of f0,
// a table of one period), input noise, and their cross-key rules. Called by load.cpp's build();
// the keys are in the key table (keys.cpp).
#include "loader.hpp"
#include "smlc/scenario/limits.hpp"

namespace smlc::scenario::detail {

void read_disturbance(Loader& L, Scenario& s) {
  DisturbanceConfig& d = s.disturbance;
  d.f0_hz = L.num("disturbance.f0_hz", 60.0);
  d.bias_a = L.num("disturbance.bias_a", d.bias_a);
  d.harmonic_orders = L.list<int>("disturbance.harmonic_orders", d.harmonic_orders);
  d.harmonic_amplitudes_a =
      L.list<double>("disturbance.harmonic_amplitudes_a", d.harmonic_amplitudes_a);
  d.harmonic_phases_rad = L.list<double>("disturbance.harmonic_phases_rad",
                                         std::vector<double>(d.harmonic_orders.size(), 0.0));
  if (d.harmonic_phases_rad.empty()) d.harmonic_phases_rad.assign(d.harmonic_orders.size(), 0.0);
  d.input_noise_std_a = L.num("disturbance.input_noise_std_a", 0.0);
  d.rro_um = L.list<double>("disturbance.rro_um", {});
}

void check_disturbance(Loader& L, const Scenario& s) {
  const DisturbanceConfig& d = s.disturbance;
  const std::size_t n = d.harmonic_orders.size();
  if (d.harmonic_amplitudes_a.size() != n && !L.is_bad("disturbance.harmonic_amplitudes_a")) {
    L.add("disturbance.harmonic_amplitudes_a", value_text(json(d.harmonic_amplitudes_a)),
          "must have one amplitude (A) per entry of harmonic_orders (" + std::to_string(n) + ")");
  }
  if (!d.harmonic_phases_rad.empty() && d.harmonic_phases_rad.size() != n &&
      !L.is_bad("disturbance.harmonic_phases_rad")) {
    L.add("disturbance.harmonic_phases_rad", value_text(json(d.harmonic_phases_rad)),
          "must have one phase (rad) per entry of harmonic_orders (" + std::to_string(n) +
              "), or be empty (all 0)");
  }
  const double nyquist = s.sample_rate_hz / 2;
  for (int h : d.harmonic_orders) {
    const double f = h * d.f0_hz;
    if (!(f < nyquist)) {
      L.add("disturbance.harmonic_orders", std::to_string(h),
            "harmonic " + std::to_string(h) + " x f0 = " + format_value(f) +
                " Hz must be below the Nyquist frequency sample_rate_hz / 2 = " +
                format_value(nyquist) + " Hz");
    }
  }
  if (d.rro_um.size() == 1) {
    L.add("disturbance.rro_um", value_text(json(d.rro_um)),
          "must hold at least 2 samples of one period (um), or be empty");
  }
  if (!(s.sample_rate_hz / d.f0_hz >= 2)) {
    L.add("disturbance.f0_hz", format_value(d.f0_hz),
          "must be <= sample_rate_hz / 2 = " + format_value(nyquist) +
              " Hz: a period must span at least two samples");
  }
}

}  // namespace smlc::scenario::detail
