// Scenario keys sample_rate_hz, duration_s / duration_periods and record.*: the run's timing
// and what it records, and the run's size limits. Called by load.cpp's build(); the keys are in
// the key table (keys.cpp).
#include <algorithm>
#include <cmath>

#include "loader.hpp"
#include "smlc/scenario/limits.hpp"

namespace smlc::scenario::detail {

using Sev = Problem::Severity;

void build_timing(Loader& L, Scenario& s) {
  s.sample_rate_hz = L.num("sample_rate_hz", 100e3);
  s.record.signals = L.list<std::string>("record.signals", s.record.signals);
  s.record.decimation = L.integer("record.decimation", 1);
  const DisturbanceConfig& d = s.disturbance;
  // Duration: seconds or periods, not both.
  if (L.given("duration_s") && L.given("duration_periods")) {
    L.add("duration_periods", L.shown("duration_periods"),
          "give either duration_s (s) or duration_periods (periods of 1/f0), not both");
  }
  if (L.usable("duration_s")) {
    s.duration_s = L.num("duration_s", 0.0);
  } else {
    s.duration_periods = L.num("duration_periods", 20.0);
    s.duration_s = *s.duration_periods / d.f0_hz;
  }
  const double periods = s.duration_s * d.f0_hz;
  const std::string dkey = L.usable("duration_s") ? "duration_s" : "duration_periods";
  const std::string dval =
      format_value(L.usable("duration_s") ? s.duration_s : s.duration_periods.value_or(0));
  if (!(periods >= 1.0 - 1e-12)) {
    L.add(dkey, dval,
          "must cover at least one disturbance period 1/f0 = " + format_value(1.0 / d.f0_hz) +
              " s (" + format_value(periods) + " periods given)");
  } else if (periods < 3.0 - 1e-12) {
    L.add(dkey, dval,
          "covers " + format_value(periods) +
              " periods: the steady-state metrics need at least 3 periods and will be null",
          Sev::kWarning);
  }
}

// Sizes of the run, checked before anything is allocated for it: samples, periods (each keeps
// its metrics), recorded values, harmonics.
bool check_run_size(Loader& L, const Scenario& s) {
  bool ok = true;
  const std::string dkey = L.usable("duration_s") ? "duration_s" : "duration_periods";
  const std::string dval = L.given(dkey) ? L.shown(dkey) : "20 (the default)";
  const double ticks = std::ceil(s.duration_s * s.sample_rate_hz - 1e-9);
  const double periods = s.duration_s * s.disturbance.f0_hz;
  const double steps = ticks * std::max(s.plant.substeps, 1);
  if (!(steps <= static_cast<double>(kMaxTicks))) {
    L.add(dkey, dval,
          "is " + format_value(ticks) + " samples at " + format_value(s.sample_rate_hz) + " Hz" +
              (s.plant.substeps > 1 ? " x " + std::to_string(s.plant.substeps) + " plant substeps"
                                    : std::string()) +
              "; a run takes at most " + std::to_string(kMaxTicks) +
              " samples (about 8 minutes per controller at the simulator's 20 M samples/s): "
              "shorten the run or lower sample_rate_hz");
    return false;
  }
  if (!(periods <= static_cast<double>(kMaxPeriods))) {
    L.add(dkey, dval,
          "is " + format_value(periods) + " periods of 1/f0; a run takes at most " +
              std::to_string(kMaxPeriods) +
              " periods (each keeps its per-period metrics, listed in summary.json): shorten "
              "the run");
    ok = false;
  }
  // What the run records: the time column and each signal of each controller, every
  // record.decimation-th sample (the metrics use every sample without recording it).
  const std::int64_t decimation = std::max<std::int64_t>(s.record.decimation, 1);
  const double recorded = std::ceil(ticks / static_cast<double>(decimation));
  const double columns = 1.0 + static_cast<double>(s.controllers.size()) *
                                   static_cast<double>(s.record.signals.size());
  if (recorded * columns > static_cast<double>(kMaxRecordedValues)) {
    const double need = std::ceil(ticks * columns / static_cast<double>(kMaxRecordedValues));
    L.add("record.decimation", L.given("record.decimation") ? L.shown("record.decimation") : "1",
          "the run records " + format_value(recorded) + " samples x " + format_value(columns) +
              " columns (t and " + std::to_string(s.record.signals.size()) + " signals of " +
              std::to_string(s.controllers.size()) +
              " controllers) = " + format_value(recorded * columns) + " values; the limit is " +
              std::to_string(kMaxRecordedValues) + " values (" +
              std::to_string(kMaxRecordedValues * 8 >> 20) +
              " MiB in memory, several times that as CSV): set record.decimation >= " +
              format_value(need) +
              ", record fewer signals (record.signals; the metrics use every sample anyway) or "
              "shorten the run");
    ok = false;
  }
  const std::size_t harmonics = s.disturbance.harmonic_orders.size();
  if (harmonics > static_cast<std::size_t>(kMaxHarmonics)) {
    L.add("disturbance.harmonic_orders", "[" + std::to_string(harmonics) + " entries]",
          "at most " + std::to_string(kMaxHarmonics) +
              " harmonics (each costs a sine per sample and a projection in every controller's "
              "metrics); a richer periodic reference can be given as samples of one period in "
              "rro_um");
    ok = false;
  }
  return ok;
}

}  // namespace smlc::scenario::detail
