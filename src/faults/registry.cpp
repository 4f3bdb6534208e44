// The registry of the fault cases and the Markdown table of docs/robustness.md.
#include <filesystem>
#include <random>
#include <stdexcept>

#include "smlc/faults/bad_input.hpp"
#include "smlc/faults/faults.hpp"
#include "smlc/faults/hostile_input.hpp"
#include "smlc/faults/large_basis.hpp"

namespace smlc::faults {
namespace {

std::vector<FaultRow> one(FaultRow r) { return {std::move(r)}; }

std::string scratch(const FaultOptions& o, const std::string& leaf) {
  namespace fs = std::filesystem;
  if (!o.scratch_dir.empty()) return (fs::path(o.scratch_dir) / leaf).string();
  std::random_device rd;
  return (fs::temp_directory_path() / ("smlc-faults-" + std::to_string(rd()) + "-" + leaf))
      .string();
}

// Table cells: no newlines, no unescaped pipes.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\n') {
      out += ' ';
    } else if (c == '|') {
      out += "\\|";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

const std::vector<FaultCase>& fault_cases() {
  static const std::vector<FaultCase> cases = {
      {"dropout_1", "Sensor dropout, 1 sample", false,
       [](const FaultOptions&) { return one(sensor_dropout(1)); }},
      {"dropout_10", "Sensor dropout, 10 samples", false,
       [](const FaultOptions&) { return one(sensor_dropout(10)); }},
      {"dropout_100", "Sensor dropout, 100 samples", false,
       [](const FaultOptions&) { return one(sensor_dropout(100)); }},
      {"glitch", "Encoder glitch", false,
       [](const FaultOptions&) { return one(encoder_glitch()); }},
      {"saturation", "Actuator saturation", false,
       [](const FaultOptions&) { return one(actuator_saturation()); }},
      {"period_mismatch_01pct", "Period mismatch 0.1 %", false,
       [](const FaultOptions&) { return one(period_mismatch(0.001)); }},
      {"period_mismatch_1pct", "Period mismatch 1 %", false,
       [](const FaultOptions&) { return one(period_mismatch(0.01)); }},
      {"period_mismatch_5pct", "Period mismatch 5 %", false,
       [](const FaultOptions&) { return one(period_mismatch(0.05)); }},
      {"period_drift", "Period drift", false,
       [](const FaultOptions&) { return one(period_drift()); }},
      {"disturbance_step", "Disturbance amplitude step", false,
       [](const FaultOptions&) { return one(disturbance_amplitude_step()); }},
      {"disturbance_phase_jump", "Disturbance phase jump", false,
       [](const FaultOptions&) { return one(disturbance_phase_jump()); }},
      {"plant_variation", "Plant variation", false,
       [](const FaultOptions&) { return plant_variation(); }},
      {"restore", "Restored learned state", false,
       [](const FaultOptions& o) {
         const std::string dir = scratch(o, "restore");
         auto rows = restored_state(dir);
         std::error_code ec;
         if (o.scratch_dir.empty()) std::filesystem::remove_all(dir, ec);
         return rows;
       }},
      {"leakage", "Leakage", false, [](const FaultOptions&) { return one(leakage_cost()); }},
      {"analysis_large_basis", "Convergence analysis, large basis", false,
       [](const FaultOptions&) { return large_basis_analysis(); }},
      {"long_run", "Long run", true,
       [](const FaultOptions& o) { return one(long_run(o.long_run_samples)); }},
      {"fuzz_replay", "Fuzz corpus replay", false,
       [](const FaultOptions& o) { return fuzz_replay_rows(o.source_dir); }},
      {"cli", "Command line, bad input", false,
       [](const FaultOptions& o) {
         if (o.cli_path.empty()) return std::vector<FaultRow>{};
         const std::string dir = scratch(o, "cli");
         auto rows = cli_rows(o.cli_path, o.source_dir, dir);
         std::error_code ec;
         if (o.scratch_dir.empty()) std::filesystem::remove_all(dir, ec);
         return rows;
       }},
      {"hostile", "Hostile input", false,
       [](const FaultOptions& o) {
         if (o.cli_path.empty()) return std::vector<FaultRow>{};
         const std::string dir = scratch(o, "hostile");
         auto rows = hostile_rows(o.cli_path, dir);
         std::error_code ec;
         if (o.scratch_dir.empty()) std::filesystem::remove_all(dir, ec);
         return rows;
       }},
      {"outputs", "Outputs: names, full device, one unit, signals, FIFO, learned values", false,
       [](const FaultOptions& o) {
         const std::string dir = scratch(o, "outputs");
         auto rows = output_rows(o, dir);
         std::error_code ec;
         if (o.scratch_dir.empty()) std::filesystem::remove_all(dir, ec);
         return rows;
       }},
  };
  return cases;
}

std::vector<FaultRow> run_faults(const std::vector<std::string>& only,
                                 const FaultOptions& options) {
  for (const std::string& id : only) {
    // An empty id would be a prefix of every case: refused, never "everything".
    if (id.empty()) {
      throw std::invalid_argument(
          "--only: an empty case id (give ids separated by commas, for example --only "
          "dropout_10,glitch)");
    }
    bool found = false;
    for (const FaultCase& c : fault_cases())
      found = found || c.id.rfind(id, 0) == 0 || id.rfind(c.id, 0) == 0;
    if (!found) {
      std::string known;
      for (const FaultCase& c : fault_cases()) known += (known.empty() ? "" : ", ") + c.id;
      throw std::invalid_argument("--only " + id +
                                  ": no fault case starts with it (known: " + known + ")");
    }
  }
  std::vector<FaultRow> rows;
  for (const FaultCase& c : fault_cases()) {
    bool wanted = only.empty() && !c.slow;
    bool exact_row = false;  // an id naming one row of a multi-row case
    std::string row_id;
    for (const std::string& id : only) {
      // An exact id selects that case alone (dropout_1, not dropout_10); otherwise a prefix.
      bool exact_exists = false;
      for (const FaultCase& o : fault_cases()) exact_exists = exact_exists || o.id == id;
      if (exact_exists ? c.id == id : c.id.rfind(id, 0) == 0) wanted = true;
      if (id.rfind(c.id, 0) == 0 && id != c.id) {
        wanted = exact_row = true;
        row_id = id;
      }
    }
    if (!wanted) continue;
    for (FaultRow& r : c.run(options)) {
      if (exact_row && r.id != row_id) continue;
      rows.push_back(std::move(r));
    }
  }
  return rows;
}

std::string robustness_markdown(const std::vector<FaultRow>& rows,
                                const std::string& generated_by) {
  std::string md;
  md += "# Robustness: faults, bad input, long runs\n\n";
  md += "Generated by `" + generated_by +
        "`; do not edit by hand. Each row is also a test with the ctest label `faults` "
        "(tests/faults/), and each row's command reruns it alone.\n\n";
  md +=
      "Set-up of the fault rows (unless a row says otherwise): the paper's VCM (Eq. 22, "
      "Table 1, T_d = 88 us as a third-order Pade) at 100 kHz, d1 of Eq. (23) at 60 Hz, the PD "
      "of Section 3 (K = 3.383e-5 A/(um/s), Lambda = 1466 1/s: crossover ~755 Hz, phase margin "
      "~46 deg) and the SMLC with the same K and Lambda, N = 25, sp = 1.5 h, K_L = 0.1 A/um "
      "(K_L h / K = 1.97), Q = 0, side by side in two copies of the simulator's closed loop "
      "(the timing convention of DESIGN.md section 4) fed the same samples. Faults are "
      "injected after 30 periods (the SMLC is below 1 % of the PD's RMS from period 5). "
      "\"Back in N periods\": the per-period RMS of the true error stays from then on within "
      "the pre-fault level, taken for the PD as 1.01 x its pre-fault RMS and for the SMLC as "
      "max(2 x its pre-fault RMS, 1 % of the PD's) (its converged band: its own error keeps "
      "falling towards round-off, which \"equal to before\" would measure instead).\n\n";
  md +=
      "These cases are C++ (src/faults/) on the simulator's closed loop, so that each row "
      "can check its own criterion. The same faults can be written as `[[events]]` of a "
      "scenario file (docs/scenario.md: sensor_dropout, measurement_glitch, actuator_limit, "
      "disturbance_scale, disturbance_phase_jump, disturbance_frequency, controller_period); "
      "scenarios/examples/vcm_60hz_faults.toml is one, and a test checks that a scenario's "
      "10-sample dropout event gives the fault rig's error sequence bit for bit.\n\n";
  int passed = 0;
  for (const FaultRow& r : rows) passed += r.pass;
  md += "**" + std::to_string(passed) + " of " + std::to_string(rows.size()) + " rows pass.**\n\n";
  md += "| fault / input | injected | PD | SMLC | criterion | measured | result | reproduce |\n";
  md += "|---|---|---|---|---|---|---|---|\n";
  for (const FaultRow& r : rows) {
    md += "| " + cell(r.title) + " | " + cell(r.injected) + " | " + cell(r.pd) + " | " +
          cell(r.smlc) + " | " + cell(r.criterion) + " | " + cell(r.measured) + " | " +
          (r.pass ? "pass" : "**FAIL**") + " | `" + cell(r.command) + "` |\n";
  }
  md +=
      "\nThe long run is slow (label `slow`, Release build only): `ctest -L slow` or `smlc "
      "faults --only long_run`. The fuzzers: `scripts/fuzz.sh` (corpus replay + a fixed "
      "number of iterations; `scripts/fuzz.sh --campaign SECONDS` for a longer timed "
      "campaign).\n";
  return md;
}

}  // namespace smlc::faults
