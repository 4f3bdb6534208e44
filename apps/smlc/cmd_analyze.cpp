// smlc analyze: the convergence analysis of the learning loop (docs/convergence.md) for a
// built-in plant and gains given as options; prints the verdict first, or JSON with --json.
// Invalid options: std::invalid_argument naming the option (exit 2).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/analysis/convergence.hpp"
#include "smlc/analysis/convergence_json.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::cli {
namespace {

// The PD design of docs/convergence.md: 700 Hz crossover, Lambda = omega_c / 3, K from
// |L(j omega_c)| = 1 on the rigid body k/s^2.
const double kDefaultLambda = 2.0 * std::numbers::pi * 700.0 / 3.0;
const double kDefaultK = 2.0 * std::numbers::pi * 700.0 / (1.3e8 * std::sqrt(1.0 + 1.0 / 9.0));

struct AnalyzeOptions {
  std::string plant = "vcm";
  double sample_rate_hz = 100e3;
  double K = kDefaultK;
  double Lambda = kDefaultLambda;
  double Gamma = 0.0;
  std::optional<double> KL;
  double natural_gain = 1.0;
  int N = 0;
  std::optional<double> period_s;
  std::optional<double> f0_hz;
  std::optional<double> sp_over_h;
  std::optional<double> sp_s;
  int lead_samples = 0;
  std::string kernel_normalization = "unit_area";
  std::string delay = "pade";
  std::string delay_convention = "table1";
  std::string method = "auto";
  bool json = false;
  std::string file;               // a scenario file instead of the options above
  std::vector<std::string> sets;  // its --set overrides
  std::string run;                // one of its [[runs]] ("" = the file itself)
};

std::string fmt17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string option_of(const std::string& key) {
  std::string s = "--" + key;
  for (char& c : s) c = c == '_' ? '-' : c;
  return s;
}

void require(bool ok, const std::string& option, double value, const std::string& rule) {
  if (!ok) throw std::invalid_argument(option + " = " + fmt17(value) + ": " + rule);
}

// Every learning controller of a scenario file, through the same analysis.
void run_analyze_scenario(const AnalyzeOptions& o) {
  const scenario::Scenario s = load_or_exit("analyze", o.file, o.sets, false, o.run);
  nlohmann::json all = nlohmann::json::object();
  int learning = 0;
  for (const scenario::ControllerConfig& c : s.controllers) {
    if (!c.learning || c.is_peer()) continue;  // the peers: smlc compare reports theirs
    ++learning;
    analysis::ConvergenceInputs in = scenario::convergence_inputs(s, c);
    in.progress = [&](const std::string& line) {
      std::cerr << "smlc analyze: controllers." << c.name << ": " << line << "\n";
    };
    const analysis::ConvergenceReport r = analysis::analyze_convergence(in);
    if (o.json) {
      all[c.name] = nlohmann::json::parse(analysis::report_json(r));
    } else {
      std::cout << "controller " << c.name << ":\n" << analysis::format_report(r) << "\n";
    }
  }
  if (o.json) std::cout << all.dump(2) << "\n";
  if (learning == 0 && !o.json) std::cout << o.file << ": no learning controller to analyze\n";
}

void run_analyze(const AnalyzeOptions& o) {
  if (!o.file.empty()) {
    run_analyze_scenario(o);
    return;
  }
  if (o.N == 0) throw std::invalid_argument("--N is required without a scenario FILE");
  require(std::isfinite(o.sample_rate_hz) && o.sample_rate_hz > 0, "--sample-rate-hz",
          o.sample_rate_hz, "must be positive and finite (Hz)");
  if (o.period_s.has_value() == o.f0_hz.has_value()) {
    throw std::invalid_argument(
        "--period-s / --f0-hz: give exactly one (the learning period T in s, or the "
        "disturbance fundamental f0 in Hz with T = 1/f0)");
  }
  if (o.f0_hz) {
    require(std::isfinite(*o.f0_hz) && *o.f0_hz > 0, "--f0-hz", *o.f0_hz,
            "must be positive and finite (Hz)");
  }
  if (o.sp_over_h && o.sp_s) {
    throw std::invalid_argument("--sp-over-h / --sp-s: give at most one (the kernel span)");
  }
  require(o.N >= 2, "--N", o.N, "must be an integer >= 2 (Eq. 14: N independent shape functions)");
  SmlcConfig c;
  c.K = o.K;
  c.Lambda = o.Lambda;
  c.Gamma = o.Gamma;
  c.N = o.N;
  c.period_s = o.period_s ? *o.period_s : 1.0 / *o.f0_hz;
  require(std::isfinite(c.period_s) && c.period_s > 0, "--period-s", c.period_s,
          "must be positive and finite (s)");
  const double h = c.period_s / c.N;
  if (o.sp_over_h) {
    require(std::isfinite(*o.sp_over_h) && *o.sp_over_h >= 0, "--sp-over-h", *o.sp_over_h,
            "must be finite and >= 0 (kernel span in units of h = T/N)");
  }
  c.sp_s = o.sp_s ? *o.sp_s : (o.sp_over_h ? *o.sp_over_h * h : 0.0);
  require(std::isfinite(o.natural_gain) && o.natural_gain >= 0, "--natural-gain", o.natural_gain,
          "must be finite and >= 0 (K_L h / K)");
  // Derived K_L: from a valid K only, so that a bad --K is reported once, under its name.
  c.KL = o.KL ? *o.KL : o.natural_gain * (o.K >= 0 ? o.K : 0.0) / h;
  c.lead_samples = o.lead_samples;
  if (o.kernel_normalization == "unit_area") {
    c.kernel_normalization = KernelNormalization::kUnitArea;
  } else if (o.kernel_normalization == "peak_one") {
    c.kernel_normalization = KernelNormalization::kPeakOne;
  } else {
    throw std::invalid_argument("--kernel-normalization = " + o.kernel_normalization +
                                ": must be unit_area or peak_one");
  }
  const auto problems = errors_of(find_problems(c, 1.0 / o.sample_rate_hz, ""));
  if (!problems.empty()) {
    std::string msg;
    for (const Problem& p : problems) {
      msg += (msg.empty() ? "" : "\n") + option_of(p.key) + " = " + p.value + ": " + p.message;
    }
    throw std::invalid_argument(msg);
  }
  PlantOptions po;
  po.delay = parse_delay_model(o.delay);
  po.delay_convention = parse_delay_convention(o.delay_convention);
  analysis::ConvergenceInputs in;
  in.plant = builtin_plant_discrete(o.plant, o.sample_rate_hz, po);
  in.sample_rate_hz = o.sample_rate_hz;
  in.smlc = c;
  if (o.method == "auto") {
    in.method = analysis::EigenMethod::kAuto;
  } else if (o.method == "dense") {
    in.method = analysis::EigenMethod::kDense;
  } else if (o.method == "iterative") {
    in.method = analysis::EigenMethod::kIterative;
  } else if (o.method == "structured") {
    in.method = analysis::EigenMethod::kStructured;
  } else {
    throw std::invalid_argument("--method = " + o.method +
                                ": must be auto, dense, structured or iterative");
  }
  in.progress = [](const std::string& line) { std::cerr << "smlc analyze: " << line << "\n"; };
  const analysis::ConvergenceReport r = analysis::analyze_convergence(in);
  if (o.json) {
    nlohmann::json j;
    j["verdict"] = analysis::to_string(r.verdict);
    j["convergence_factor"] = r.exact.factor_per_period;
    j["feedback_factor"] = r.exact.feedback_factor_per_period;
    j["rho_window"] = r.exact.rho_window;
    j["dominant_eigenvalue"] = {r.exact.dominant_eigenvalue.real(),
                                r.exact.dominant_eigenvalue.imag()};
    j["window_samples"] = r.exact.window_samples;
    j["window_periods"] = r.exact.window_periods;
    j["rational_approximation"] = r.exact.rational_approximation;
    j["period_used_s"] = r.exact.period_used_s;
    j["dimension"] = r.exact.dimension;
    j["method"] = r.exact.method;
    j["eigensolver_converged"] = r.exact.converged;
    j["accuracy"] = r.exact.accuracy;
    j["phase_limit_hz"] = std::isfinite(r.frequency.phase_limit_hz)
                              ? nlohmann::json(r.frequency.phase_limit_hz)
                              : nlohmann::json(nullptr);
    j["basis_content_hz"] = r.frequency.basis_content_hz;
    j["basis_beyond_limit"] = r.frequency.basis_beyond_limit;
    j["harmonics_within"] = r.frequency.harmonics_within;
    j["harmonics_beyond_hz"] = r.frequency.harmonics_beyond_hz;
    j["natural_gain"] = r.natural_gain;
    j["hints"] = r.hints;
    j["notes"] = r.notes;
    j["config"] = {{"plant", o.plant},
                   {"delay", o.delay},
                   {"delay_convention", o.delay_convention},
                   {"sample_rate_hz", o.sample_rate_hz},
                   {"K", c.K},
                   {"Lambda", c.Lambda},
                   {"Gamma", c.Gamma},
                   {"KL", c.KL},
                   {"N", c.N},
                   {"period_s", c.period_s},
                   {"sp_s", c.sp_s},
                   {"kernel_normalization", o.kernel_normalization},
                   {"lead_samples", c.lead_samples}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << analysis::format_report(r);
  std::cout << "config: plant " << o.plant << " (delay " << o.delay << ", Td " << o.delay_convention
            << ") at " << fmt17(o.sample_rate_hz) << " Hz; K = " << fmt17(c.K)
            << ", Lambda = " << fmt17(c.Lambda) << ", Gamma = " << fmt17(c.Gamma)
            << ", KL = " << fmt17(c.KL) << ", N = " << c.N << ", T = " << fmt17(c.period_s)
            << " s, sp = " << fmt17(c.sp_s) << " s, lead = " << c.lead_samples << "\n";
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto o = std::make_shared<AnalyzeOptions>();
  auto* cmd = app.add_subcommand(
      "analyze",
      "Convergence analysis of the learning loop: the phase limit of w~ -> K s and the exact "
      "convergence factor per period of the Q = 0 loop (docs/convergence.md).\n"
      "Example: smlc analyze --N 100 --f0-hz 60      (diverges)\n"
      "         smlc analyze --N 25 --f0-hz 60 --natural-gain 3 --sp-over-h 1.5");
  cmd->add_option("--plant", o->plant, "Built-in plant")->capture_default_str();
  cmd->add_option("--sample-rate-hz", o->sample_rate_hz, "Controller sample rate fs (Hz)")
      ->capture_default_str();
  cmd->add_option("--K", o->K, "K = K_D of Eq. (10), A/(um/s)")->capture_default_str();
  cmd->add_option("--Lambda", o->Lambda, "Lambda of Eq. (8), 1/s")->capture_default_str();
  cmd->add_option("--Gamma", o->Gamma, "Gamma of Eq. (8), 1/s^2")->capture_default_str();
  cmd->add_option("--KL", o->KL, "K_L of Eq. (13), A/um (default: from --natural-gain)");
  cmd->add_option("--natural-gain", o->natural_gain,
                  "K_L h / K when --KL is not given (fastest near 3, divergent above ~5)")
      ->capture_default_str();
  cmd->add_option("FILE", o->file,
                  "Scenario file: analyze each of its learning controllers (then the other "
                  "options are not used)");
  cmd->add_option("--set", o->sets, "Override a scenario key, key=value (with FILE)");
  cmd->add_option("--run", o->run, "With FILE: one of its [[runs]] (by name)");
  cmd->add_option("--N", o->N, "Number of shape functions (Eq. 14)");
  cmd->add_option("--period-s", o->period_s, "Learning period T (s)");
  cmd->add_option("--f0-hz", o->f0_hz, "Disturbance fundamental (Hz): T = 1/f0");
  cmd->add_option("--sp-over-h", o->sp_over_h, "Kernel span sp in units of h = T/N (default 0)");
  cmd->add_option("--sp-s", o->sp_s, "Kernel span sp (s)");
  cmd->add_option("--lead-samples", o->lead_samples, "Phase lead of the update (samples)")
      ->capture_default_str();
  cmd->add_option("--kernel-normalization", o->kernel_normalization, "unit_area | peak_one")
      ->capture_default_str();
  cmd->add_option("--delay", o->delay, "Plant delay model: pade | exact")->capture_default_str();
  cmd->add_option("--delay-convention", o->delay_convention, "table1 | transport")
      ->capture_default_str();
  cmd->add_option("--method", o->method, "Eigenvalues: auto | dense | structured | iterative")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "Print JSON instead of text");
  cmd->callback([o] { run_analyze(*o); });
}

}  // namespace smlc::cli
