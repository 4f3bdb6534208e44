// smlc bode: the frequency response of a built-in plant, or of a scenario's plant, controller or
// loop, as CSV (DESIGN.md section 6), and a PNG.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/io/files.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::cli {
namespace {

struct BodeOptions {
  std::string plant = "vcm";
  double sample_rate_hz = 0.0;  // 0: continuous
  std::vector<double> freq_hz;
  std::string out;
  std::string plot;
  std::string delay = "pade";
  int pade_order = 3;
  int ieej_case = 1;
  std::string method = "zoh";
  std::string delay_convention = "table1";
  std::string scenario;  // --scenario FILE: the responses of its loops instead of --plant
  std::string response;  // with --scenario: plant|controller|loop|sensitivity|complementary
  std::string controller;
  std::vector<std::string> set;
  std::string run;  // with --scenario: one of its [[runs]]
};

std::string fmt17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string bode_csv(const Vector& f, const ComplexVector& g, const Vector& phase_deg) {
  std::ostringstream s;
  s << "f_hz,re,im,mag_db,phase_deg\n";
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    s << fmt17(f(i)) << ',' << fmt17(g(i).real()) << ',' << fmt17(g(i).imag()) << ','
      << fmt17(20.0 * std::log10(std::abs(g(i)))) << ',' << fmt17(phase_deg(i)) << '\n';
  }
  return s.str();
}

// The frequency grid: the given points (checked) or 200 log-spaced from 1 Hz to 50 kHz
// (continuous) or to Nyquist (discrete).
Vector frequency_grid(const BodeOptions& o, bool discrete, double nyquist_hz) {
  if (o.freq_hz.empty()) return logspace_hz(1.0, discrete ? nyquist_hz : 50e3, 200);
  Vector f(static_cast<Eigen::Index>(o.freq_hz.size()));
  for (size_t i = 0; i < o.freq_hz.size(); ++i) {
    const double v = o.freq_hz[i];
    if (!(std::isfinite(v) && v > 0.0 && (!discrete || v <= nyquist_hz))) {
      throw std::invalid_argument(
          "--freq-hz value " + fmt17(v) + ": must be finite and > 0 Hz" +
          (discrete ? " and <= the Nyquist frequency " + fmt17(nyquist_hz) + " Hz" : ""));
    }
    f(static_cast<Eigen::Index>(i)) = v;
  }
  return f;
}

// Writes the CSV of sys on f (stdout when out is empty) and, if plot is set, a PNG on a dense
// grid over the same range.
void emit(const StateSpace& sys, const Vector& f, const BodeOptions& o, const std::string& out,
          const std::string& plot, const std::string& title) {
  const bool discrete = sys.is_discrete();
  const double nyquist_hz = discrete ? 0.5 / sys.dt() : 0.0;
  const ComplexVector g = frequency_response(sys, f);
  const Vector ph = unwrapped_phase_deg(sys, f);
  const std::string csv = bode_csv(f, g, ph);
  if (out.empty()) {
    std::cout << csv;
  } else {
    io::write_file_atomic(out, csv);
  }
  if (plot.empty()) return;
  // The plot gets its own dense grid over the same range so that the lightly damped peaks
  // (half-power width 2 zeta f ~ 120 Hz at 6.1 kHz) are drawn at their height.
  const Vector fd = logspace_hz(f.minCoeff(), std::max(f.maxCoeff(), f.minCoeff() * 1.0001), 4000);
  const ComplexVector gd = frequency_response(sys, fd);
  const Vector phd = unwrapped_phase_deg(sys, fd);
  static std::atomic<int> counter{0};
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() /
      ("smlc-bode-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".csv");
  const std::filesystem::path pts = tmp.string() + ".points.csv";
  struct Cleanup {  // the temporary CSVs go whether the plot succeeds or throws
    std::filesystem::path a, b;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove(a, ec);
      std::filesystem::remove(b, ec);
    }
  } cleanup{tmp, pts};
  io::write_file_atomic(tmp, bode_csv(fd, gd, phd));
  std::vector<std::string> args = {"--csv", tmp.string(), "--title", title};
  if (discrete) {
    args.push_back("--nyquist-hz");
    args.push_back(fmt17(nyquist_hz));
  }
  if (!o.freq_hz.empty()) {
    io::write_file_atomic(pts, csv);
    args.push_back("--points");
    args.push_back(pts.string());
  }
  io::run_plot_script("plot_bode.py", args, plot);
}

void run_plant_bode(const BodeOptions& o) {
  PlantOptions po;
  po.delay = parse_delay_model(o.delay);
  po.pade_order = o.pade_order;
  po.ieej_case = o.ieej_case;
  po.method = parse_c2d_method(o.method);
  po.delay_convention = parse_delay_convention(o.delay_convention);
  const bool discrete = o.sample_rate_hz > 0.0;
  if (!discrete && po.delay == DelayModel::kExact) {
    throw std::invalid_argument(
        "--delay exact: an exact delay exists only in discrete time: give --sample-rate-hz");
  }
  const StateSpace sys = discrete ? builtin_plant_discrete(o.plant, o.sample_rate_hz, po)
                                  : builtin_plant_continuous(o.plant, po);
  const Vector f = frequency_grid(o, discrete, discrete ? 0.5 * o.sample_rate_hz : 0.0);
  std::string title = o.plant;
  if (o.plant == "ieej_v1") title += " case " + std::to_string(o.ieej_case);
  if (o.plant == "vcm") {
    title += ", delay " + o.delay;
    if (po.delay == DelayModel::kPade) title += " (order " + std::to_string(o.pade_order) + ")";
    title += ", Td " + o.delay_convention;
  }
  title += discrete ? ", discrete " + o.method + " at " + fmt17(o.sample_rate_hz) + " Hz"
                    : ", continuous";
  emit(sys, f, o, o.out, o.plot, title);
}

// "dir/loop.csv" + "smlc" -> "dir/loop_smlc.csv" (one file per controller).
std::string with_suffix(const std::string& path, const std::string& name) {
  if (path.empty()) return path;
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "_" + name + p.extension().string())).string();
}

// smlc bode --scenario FILE --response R [--controller NAME]: the response of each controller's
// linear loop (w~ = 0, Q = 0) on the scenario's plant at the controller rate, sensor delay
// included (scenario::scenario_response; a multirate lti chain's loop lifted exactly to Ts at
// the sensor sample, docs/lti.md "Multirate loops"). One controller (named, or the only one), or
// the plant: one CSV to stdout or --out; several: --out and --plot name one file per controller
// (FILE_<name>.csv), and stdout is refused (the CSV would mix them).
void run_scenario_bode(const BodeOptions& o, bool plant_flags_given) {
  if (plant_flags_given) {
    throw std::invalid_argument(
        "--scenario " + o.scenario +
        ": the plant, its rate and delay come from the scenario; leave out --plant, "
        "--sample-rate-hz, --delay, --pade-order, --method and --delay-convention (change the "
        "scenario with --set key=value)");
  }
  const std::string response = o.response.empty() ? "loop" : o.response;
  const analysis::Response which = analysis::parse_response(response);
  // The response of an unstable loop is what the user asks for: no closed-loop refusal.
  const scenario::Scenario s = load_or_exit("bode", o.scenario, o.set, false, o.run);
  const double nyquist_hz = 0.5 * s.sample_rate_hz;
  const Vector f = frequency_grid(o, true, nyquist_hz);
  const std::string rate = ", discrete at " + fmt17(s.sample_rate_hz) + " Hz";
  if (which == analysis::Response::kPlant) {
    emit(scenario::loop_plant(s), f, o, o.out, o.plot,
         s.name + ": plant (sensor delay included)" + rate);
    return;
  }
  std::vector<std::string> names;
  if (!o.controller.empty()) {
    names.push_back(o.controller);
  } else {
    for (const auto& c : s.controllers) names.push_back(c.name);
  }
  const bool several = names.size() > 1;
  if (several && o.out.empty()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument("--scenario " + o.scenario + " has " +
                                std::to_string(names.size()) + " controllers (" + list +
                                "): name one with --controller NAME, or give --out FILE.csv "
                                "for one file per controller (FILE_<name>.csv)");
  }
  for (const auto& name : names) {
    const StateSpace sys = scenario::scenario_response(s, name, which);
    emit(sys, f, o, several ? with_suffix(o.out, name) : o.out,
         several ? with_suffix(o.plot, name) : o.plot,
         s.name + ": " + response + " of " + name + rate);
    if (several) std::cerr << "smlc bode: wrote " << with_suffix(o.out, name) << "\n";
  }
}

}  // namespace

void add_bode_command(CLI::App& app) {
  auto opts = std::make_shared<BodeOptions>();
  auto* cmd = app.add_subcommand(
      "bode",
      "Frequency response of a built-in plant, or of a scenario's plant, controller or loop: CSV "
      "f_hz,re,im,mag_db,phase_deg (phase unwrapped, first point in (-360, 0]) to stdout or "
      "--out, optional PNG Bode plot.\n"
      "Examples: smlc bode --plant vcm --sample-rate-hz 100000 --out vcm.csv\n"
      "          smlc bode --scenario scenarios/examples/vcm_60hz_pd_vs_smlc.toml --response "
      "loop --controller pd --plot loop_pd.png");
  std::string plants;
  for (const auto& p : builtin_plants()) plants += "\n  " + p.name + ": " + p.summary;
  cmd->add_option("--plant", opts->plant, "Built-in plant:" + plants)->capture_default_str();
  cmd->add_option("--sample-rate-hz", opts->sample_rate_hz,
                  "Discretise at this sample rate (Hz); continuous when absent")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--freq-hz", opts->freq_hz,
                  "Frequencies (Hz), comma separated; default 200 log-spaced points from 1 Hz to "
                  "50 kHz (continuous) or to Nyquist (discrete)")
      ->delimiter(',');
  cmd->add_option("--out", opts->out, "Write the CSV to this file (atomically) instead of stdout");
  cmd->add_option("--plot", opts->plot, "Write a PNG Bode plot (magnitude and phase)");
  cmd->add_option("--delay", opts->delay, "Delay model of vcm: pade | exact | none")
      ->capture_default_str();
  cmd->add_option("--case", opts->ieej_case, "ieej_v1: the benchmark case 1..30")
      ->capture_default_str();
  cmd->add_option("--pade-order", opts->pade_order, "Pade order 1..10 (the paper: 3)")
      ->capture_default_str();
  cmd->add_option("--method", opts->method,
                  "Discretisation: zoh | tustin | matched (needs --sample-rate-hz)")
      ->capture_default_str();
  cmd->add_option("--delay-convention", opts->delay_convention,
                  "table1 (Td = 88 us as Table 1) | transport (Td minus the 11 kHz ZOH half "
                  "sample: 42.55 us)")
      ->capture_default_str();
  cmd->add_option("--scenario", opts->scenario,
                  "A scenario file: the responses of its loops on its plant at its sample rate "
                  "(instead of --plant)");
  cmd->add_option(
      "--response", opts->response,
      "With --scenario: plant | controller | loop | sensitivity | complementary "
      "| disturbance (default loop; L = C z^-D P, S = 1/(1+L), T = L/(1+L), disturbance "
      "= P/(1+L): input disturbance to error)");
  cmd->add_option("--controller", opts->controller,
                  "With --scenario: the controller whose loop (default: every controller)");
  cmd->add_option("--set", opts->set, "With --scenario: override a key: --set key=value");
  cmd->add_option("--run", opts->run, "With --scenario: one of its [[runs]] (by name)");
  cmd->callback([opts, cmd] {
    const BodeOptions& o = *opts;
    // A folder where a file is to be written: refused before any work (the rename into it
    // would fail after it, and its error then named no cause).
    for (const auto& [flag, path] :
         {std::pair<const char*, const std::string&>{"--out", o.out}, {"--plot", o.plot}}) {
      std::error_code ec;
      if (!path.empty() && std::filesystem::is_directory(path, ec)) {
        throw std::invalid_argument(std::string(flag) + " " + path +
                                    ": is a folder; give the name of the file to write in it");
      }
    }
    if (o.scenario.empty()) {
      for (const char* flag : {"--response", "--controller", "--set", "--run"}) {
        if (cmd->count(flag) > 0) {
          throw std::invalid_argument(std::string(flag) +
                                      ": applies to a scenario only (give --scenario FILE)");
        }
      }
      run_plant_bode(o);
      return;
    }
    bool plant_flags = false;
    for (const char* flag : {"--plant", "--sample-rate-hz", "--delay", "--pade-order", "--method",
                             "--delay-convention"}) {
      plant_flags = plant_flags || cmd->count(flag) > 0;
    }
    run_scenario_bode(o, plant_flags);
  });
}

}  // namespace smlc::cli
