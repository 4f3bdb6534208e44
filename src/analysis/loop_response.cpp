#include "smlc/analysis/loop_response.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace smlc::analysis {

Response parse_response(const std::string& name) {
  if (name == "plant") return Response::kPlant;
  if (name == "controller") return Response::kController;
  if (name == "loop") return Response::kLoop;
  if (name == "sensitivity") return Response::kSensitivity;
  if (name == "complementary") return Response::kComplementary;
  if (name == "disturbance") return Response::kDisturbance;
  throw std::invalid_argument("--response = \"" + name +
                              "\": must be one of plant, controller, loop, sensitivity, "
                              "complementary, disturbance");
}

StateSpace pid_controller_ss(const PidConfig& c, double dt) {
  Vector num, den;
  if (c.Gamma == 0) {
    // K ((z - 1)/(dt z) + Lambda) = K ((1/dt + Lambda) z - 1/dt) / z
    num = Vector{{c.K * (1.0 / dt + c.Lambda), -c.K / dt}};
    den = Vector{{1.0, 0.0}};
  } else {
    // K ((z-1)^2/dt + Lambda z (z-1) + Gamma dt z^2) / (z (z - 1))
    num = Vector{
        {c.K * (1.0 / dt + c.Lambda + c.Gamma * dt), c.K * (-2.0 / dt - c.Lambda), c.K / dt}};
    den = Vector{{1.0, -1.0, 0.0}};
  }
  return ss(tf(num, den, dt));
}

StateSpace loop_system(const StateSpace& plant, const PidConfig& c, int sensor_delay_samples,
                       Response which) {
  const double dt = plant.dt();
  if (!(dt > 0)) throw std::invalid_argument("loop_system: the plant must be discrete");
  return loop_system(plant, pid_controller_ss(c, dt), sensor_delay_samples, which);
}

StateSpace loop_system(const StateSpace& plant, const StateSpace& ctl, int sensor_delay_samples,
                       Response which) {
  const double dt = plant.dt();
  if (!(dt > 0)) throw std::invalid_argument("loop_system: the plant must be discrete");
  StateSpace feedback_path = ctl;
  if (sensor_delay_samples > 0) {
    feedback_path = series(discrete_delay(sensor_delay_samples, dt), ctl);
  }
  switch (which) {
    case Response::kPlant:
      return plant;
    case Response::kController:
      return ctl;
    case Response::kLoop:
      return series(plant, feedback_path);
    case Response::kSensitivity:
      return feedback(gain(1.0, dt), series(plant, feedback_path));
    case Response::kComplementary:
      return feedback(series(plant, feedback_path), 1.0);
    case Response::kDisturbance:
      return feedback(plant, feedback_path);
  }
  throw std::logic_error("loop_system: unknown response");
}

bool closed_loop_stable(const StateSpace& plant, const PidConfig& c, int sensor_delay_samples) {
  return is_stable(loop_system(plant, c, sensor_delay_samples, Response::kDisturbance));
}

StabilityMargins loop_margins(const StateSpace& plant, const PidConfig& c,
                              int sensor_delay_samples) {
  return stability_margins(loop_system(plant, c, sensor_delay_samples, Response::kLoop));
}

std::string describe_margins(const StabilityMargins& m) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "gain margin %.3g dB at %.6g Hz, phase margin %.3g deg at %.6g Hz, crossover "
                "%.6g Hz",
                m.gain_margin_db, m.gm_freq_hz, m.phase_margin_deg, m.pm_freq_hz, m.crossover_hz);
  return buf;
}

}  // namespace smlc::analysis
