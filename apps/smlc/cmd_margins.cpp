// smlc margins --scenario FILE [--json]: the loop margins of every controller of a scenario.
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::cli {

void add_margins_command(CLI::App& app) {
  struct Options {
    std::string file;
    std::vector<std::string> set;
    std::string run;
    bool json = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "margins",
      "Loop margins of each controller's feedback part (PD/PID; the SMLC's with w~ = 0, Q = 0) "
      "on the scenario's plant at the controller rate, sensor delay included; a multirate lti "
      "chain's loop lifted exactly to Ts at the sensor sample (docs/lti.md): crossover = the "
      "lowest 0 dB crossing, gain and phase margins = the minimum over all crossings.\n"
      "Example: smlc margins --scenario scenarios/examples/vcm_60hz_pd_vs_smlc.toml --json");
  cmd->add_option("--scenario", opt->file, "scenario file")->required();
  cmd->add_option("--set", opt->set, "override a key: --set key=value");
  cmd->add_option("--run", opt->run, "one of the scenario's [[runs]] (by name)");
  cmd->add_flag("--json", opt->json, "JSON instead of a table");
  cmd->callback([opt] {
    // The margins of an unstable loop are what the user asks for: no closed-loop refusal.
    const scenario::Scenario s = load_or_exit("margins", opt->file, opt->set, false, opt->run);
    const StateSpace plant = scenario::loop_plant(s);
    nlohmann::ordered_json out;
    const auto num = [](double v) {
      return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
    };
    for (const auto& c : s.controllers) {
      StabilityMargins m;
      bool stable = false;
      if (c.is_lti() || c.is_plugin()) {
        // Its chain C(z) on the plant; a multirate chain's loop lifted exactly to Ts at the
        // sensor sample (scenario_response), not the margins of a PD with zero gains.
        m = stability_margins(scenario::scenario_response(s, c.name, analysis::Response::kLoop));
        stable =
            is_stable(scenario::scenario_response(s, c.name, analysis::Response::kDisturbance));
      } else {
        const PidConfig pid = scenario::linear_part(c);
        m = analysis::loop_margins(plant, pid, 0);
        stable = analysis::closed_loop_stable(plant, pid, 0);
      }
      if (opt->json) {
        auto& j = out[c.name];
        j["closed_loop_stable"] = stable;
        j["gain_margin_db"] = num(m.gain_margin_db);
        j["gm_freq_hz"] = num(m.gm_freq_hz);
        j["phase_margin_deg"] = num(m.phase_margin_deg);
        j["pm_freq_hz"] = num(m.pm_freq_hz);
        j["crossover_hz"] = num(m.crossover_hz);
        j["crossings_hz"] = m.crossings_hz;
        j["peak_sensitivity"] = num(m.peak_sensitivity);
        j["peak_sensitivity_hz"] = num(m.peak_sensitivity_hz);
      } else {
        std::cout << c.name << ": " << (stable ? "stable" : "UNSTABLE") << ", "
                  << analysis::describe_margins(m) << ", peak |S| " << m.peak_sensitivity << " at "
                  << m.peak_sensitivity_hz << " Hz, " << m.crossings_hz.size()
                  << " 0 dB crossings\n";
      }
    }
    if (opt->json) std::cout << out.dump(2) << "\n";
  });
}

}  // namespace smlc::cli
