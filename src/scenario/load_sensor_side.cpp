// Scenario keys sensor.* (noise, quantisation, delay), runout.*, flutter.*, metrics.*: the
// sensor itself, the sensor-side runout (harmonics of the
// rotation, a table of one value per sector from the file or a file), shaped noise, and the
// repeatable / non-repeatable metrics' discard and units. Called by load.cpp's build().
#include <cmath>
#include <cstdio>
#include <numbers>

#include "loader.hpp"
#include "smlc/disturbance/random.hpp"
#include "smlc/io/table_file.hpp"

namespace smlc::scenario::detail {
namespace {

namespace fs = std::filesystem;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The number of sectors per revolution, when fs / f0 is a whole number (else 0).
std::int64_t sectors_per_revolution(const Scenario& s) {
  const double r = s.sample_rate_hz / s.disturbance.f0_hz;
  const double n = std::round(r);
  if (!(n >= 1) || std::abs(r - n) > 1e-9 * n) return 0;
  return static_cast<std::int64_t>(n);
}

void build_runout(const KeyAccess& k, Scenario& s) {
  RunoutConfig& r = s.runout;
  r.harmonic_orders = k.ints("runout.harmonic_orders");
  r.harmonic_amplitudes_um = k.floats("runout.harmonic_amplitudes_um");
  r.random_phases = k.boolean("runout.random_phases", false);
  const std::size_t n = r.harmonic_orders.size();
  if (k.usable("runout.harmonic_amplitudes_um") && r.harmonic_amplitudes_um.size() != n) {
    k.error("runout.harmonic_amplitudes_um", k.text("runout.harmonic_amplitudes_um"),
            "must have one amplitude (um) per entry of runout.harmonic_orders (" +
                std::to_string(n) + ")");
  } else if (n > 0 && !k.given("runout.harmonic_amplitudes_um")) {
    k.error("runout.harmonic_amplitudes_um", "(missing)",
            "required with runout.harmonic_orders: one amplitude (um) per order");
  }
  if (r.random_phases && k.given("runout.harmonic_phases_rad")) {
    k.error("runout.harmonic_phases_rad", k.text("runout.harmonic_phases_rad"),
            "give either runout.harmonic_phases_rad or runout.random_phases = true, not both");
  }
  if (r.random_phases) {
    // Drawn in order of the harmonics from the seed's own stream.
    PortableNormal draw(derive_seed(s.seed, kRunoutPhaseStream));
    for (std::size_t i = 0; i < n; ++i) {
      r.harmonic_phases_rad.push_back(2.0 * std::numbers::pi * draw.uniform());
    }
    r.random_phases = false;  // resolved: the configuration holds the phases drawn
  } else {
    r.harmonic_phases_rad = k.floats("runout.harmonic_phases_rad");
    if (r.harmonic_phases_rad.empty()) r.harmonic_phases_rad.assign(n, 0.0);
    if (r.harmonic_phases_rad.size() != n) {
      k.error("runout.harmonic_phases_rad", k.text("runout.harmonic_phases_rad"),
              "must have one phase (rad) per entry of runout.harmonic_orders (" +
                  std::to_string(n) + "), or be empty (all 0)");
    }
  }
  const double nyquist = s.sample_rate_hz / 2;
  for (int h : r.harmonic_orders) {
    const double f = h * s.disturbance.f0_hz;
    if (!(f < nyquist)) {
      k.error("runout.harmonic_orders", std::to_string(h),
              "harmonic " + std::to_string(h) + " x disturbance.f0_hz = " + fmt(f) +
                  " Hz must be below the Nyquist frequency sample_rate_hz / 2 = " + fmt(nyquist) +
                  " Hz");
    }
  }
  // The table: inline or from a file.
  r.table_scale = k.num("runout.table_scale", 1.0);
  r.table_variable = k.str("runout.table_variable", "RROSequence");
  const bool inline_table = k.given("runout.table_um");
  const bool file_table = k.given("runout.table_file");
  if (inline_table && file_table) {
    k.error("runout.table_file", k.text("runout.table_file"),
            "give either runout.table_um (inline) or runout.table_file, not both");
    return;
  }
  if (!file_table) {
    if (k.given("runout.table_variable") || k.given("runout.table_scale")) {
      const std::string key =
          k.given("runout.table_variable") ? "runout.table_variable" : "runout.table_scale";
      k.error(key, k.text(key), "applies only with runout.table_file");
    }
    r.table_um = k.floats("runout.table_um");
  } else if (k.usable("runout.table_file")) {
    fs::path file = k.str("runout.table_file", "");
    if (file.is_relative()) file = k.base / file;
    std::error_code ec;
    const fs::path abs = fs::weakly_canonical(file, ec);
    r.table_file = (ec ? file : abs).string();
    try {
      r.table_um = io::read_number_table(r.table_file, r.table_variable);
    } catch (const std::invalid_argument& e) {
      k.error("runout.table_file", k.text("runout.table_file"),
              std::string("cannot be used: ") + e.what());
      return;
    }
    for (double& v : r.table_um) v *= r.table_scale;
  }
  if (r.table_um.empty() && !file_table) return;  // no table (an empty inline one is none)
  const std::string key = file_table ? "runout.table_file" : "runout.table_um";
  const std::int64_t sectors = sectors_per_revolution(s);
  if (sectors == 0) {
    k.error(key, k.text(key),
            "a table of one value per sector needs sample_rate_hz / disturbance.f0_hz = " +
                fmt(s.sample_rate_hz / s.disturbance.f0_hz) + " to be a whole number");
  } else if (static_cast<std::int64_t>(r.table_um.size()) != sectors) {
    k.error(key, k.text(key),
            "holds " + std::to_string(r.table_um.size()) +
                " values: must hold one per sector, sample_rate_hz / disturbance.f0_hz = " +
                std::to_string(sectors));
  }
  for (std::size_t i = 0; i < r.table_um.size(); ++i) {
    if (!std::isfinite(r.table_um[i])) {
      k.error(key, k.text(key),
              "value " + std::to_string(i) + " is " + fmt(r.table_um[i]) + ": must be finite");
      break;
    }
  }
}

void build_flutter(const KeyAccess& k, Scenario& s) {
  FlutterConfig& f = s.flutter;
  f.location = k.str("flutter.location", "sensor");
  f.frequencies_hz = k.floats("flutter.frequencies_hz");
  f.damping = k.floats("flutter.damping");
  f.gains = k.floats("flutter.gains");
  const std::size_t n = f.frequencies_hz.size();
  for (const char* key : {"flutter.damping", "flutter.gains"}) {
    const std::size_t m = std::string(key) == "flutter.damping" ? f.damping.size() : f.gains.size();
    if (k.usable(key) || (n > 0 && !k.given(key))) {
      if (m != n) {
        k.error(key, k.given(key) ? k.text(key) : "(missing)",
                "must have one entry per flutter.frequencies_hz (" + std::to_string(n) + ")");
      }
    }
  }
  for (double z : f.damping) {
    if (!(z < 1)) {
      k.error("flutter.damping", fmt(z), "must be < 1 (a resonance: 0 < damping < 1)");
    }
  }
  const double nyquist =
      f.location == "input" ? s.sample_rate_hz * s.plant.substeps / 2 : s.sample_rate_hz / 2;
  for (double hz : f.frequencies_hz) {
    if (!(hz < nyquist)) {
      k.error("flutter.frequencies_hz", fmt(hz),
              "must be below the Nyquist frequency of the " + f.location + " rate, " +
                  fmt(nyquist) + " Hz");
    }
  }
}

void build_metrics(const KeyAccess& k, Scenario& s) {
  MetricsConfig& m = s.metrics;
  if (k.usable("metrics.discard_s")) {
    m.discard_s = k.num("metrics.discard_s", 0.0);
    if (!(*m.discard_s < s.duration_s)) {
      k.error("metrics.discard_s", k.text("metrics.discard_s"),
              "must be shorter than the run, " + fmt(s.duration_s) + " s");
    }
  }
  m.position_unit = k.str("metrics.position_unit", "um");
  m.track_pitch_um = k.num("metrics.track_pitch_um", 0.0);
  if (m.position_unit == "track" && !(m.track_pitch_um > 0)) {
    k.error("metrics.track_pitch_um",
            k.given("metrics.track_pitch_um") ? k.text("metrics.track_pitch_um") : "(missing)",
            "must be > 0 um with metrics.position_unit = \"track\"");
  }
}

}  // namespace

void build_sensor_side(const KeyAccess& k, Scenario& s) {
  s.disturbance.input_noise_at_plant_rate =
      k.boolean("disturbance.input_noise_at_plant_rate", false);
  build_runout(k, s);
  build_flutter(k, s);
  build_metrics(k, s);
}

void read_sensor(Loader& L, Scenario& s) {
  s.sensor.noise_std_um = L.num("sensor.noise_std_um", 0.0);
  s.sensor.quantization_um = L.num("sensor.quantization_um", 0.0);
  s.sensor.delay_samples = static_cast<int>(L.integer("sensor.delay_samples", 0));
}

}  // namespace smlc::scenario::detail
