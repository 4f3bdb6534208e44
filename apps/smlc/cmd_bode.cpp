// smlc bode: the frequency response of a built-in plant as CSV (DESIGN.md section 6), and a PNG.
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
#include "smlc/io/files.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/builtin.hpp"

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
  std::string method = "zoh";
  std::string delay_convention = "table1";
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

void run_bode(const BodeOptions& o) {
  PlantOptions po;
  po.delay = parse_delay_model(o.delay);
  po.pade_order = o.pade_order;
  po.method = parse_c2d_method(o.method);
  po.delay_convention = parse_delay_convention(o.delay_convention);
  const bool discrete = o.sample_rate_hz > 0.0;
  if (!discrete && po.delay == DelayModel::kExact) {
    throw std::invalid_argument(
        "--delay exact: an exact delay exists only in discrete time: give --sample-rate-hz");
  }
  const StateSpace sys = discrete ? builtin_plant_discrete(o.plant, o.sample_rate_hz, po)
                                  : builtin_plant_continuous(o.plant, po);
  const double nyquist_hz = discrete ? 0.5 * o.sample_rate_hz : 0.0;
  Vector f;
  if (o.freq_hz.empty()) {
    f = logspace_hz(1.0, discrete ? nyquist_hz : 50e3, 200);
  } else {
    f = Vector(static_cast<Eigen::Index>(o.freq_hz.size()));
    for (size_t i = 0; i < o.freq_hz.size(); ++i) {
      const double v = o.freq_hz[i];
      if (!(std::isfinite(v) && v > 0.0 && (!discrete || v <= nyquist_hz))) {
        throw std::invalid_argument(
            "--freq-hz value " + fmt17(v) + ": must be finite and > 0 Hz" +
            (discrete ? " and <= the Nyquist frequency " + fmt17(nyquist_hz) + " Hz" : ""));
      }
      f(static_cast<Eigen::Index>(i)) = v;
    }
  }
  const ComplexVector g = frequency_response(sys, f);
  const Vector ph = unwrapped_phase_deg(sys, f);
  const std::string csv = bode_csv(f, g, ph);
  if (o.out.empty()) {
    std::cout << csv;
  } else {
    io::write_file_atomic(o.out, csv);
  }
  if (!o.plot.empty()) {
    // The plot gets its own dense grid over the same range so that the lightly damped peaks
    // (half-power width 2 zeta f ~ 120 Hz at 6.1 kHz) are drawn at their height.
    const Vector fd =
        logspace_hz(f.minCoeff(), std::max(f.maxCoeff(), f.minCoeff() * 1.0001), 4000);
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
    std::string title = o.plant;
    if (o.plant == "vcm") {
      title += ", delay " + o.delay;
      if (po.delay == DelayModel::kPade) title += " (order " + std::to_string(o.pade_order) + ")";
      title += ", Td " + o.delay_convention;
    }
    title += discrete ? ", discrete " + o.method + " at " + fmt17(o.sample_rate_hz) + " Hz"
                      : ", continuous";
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
    io::run_plot_script("plot_bode.py", args, o.plot);
  }
}

}  // namespace

void add_bode_command(CLI::App& app) {
  auto opts = std::make_shared<BodeOptions>();
  auto* cmd = app.add_subcommand(
      "bode",
      "Frequency response of a built-in plant: CSV f_hz,re,im,mag_db,phase_deg (phase unwrapped, "
      "first point in (-360, 0]) to stdout or --out, optional PNG Bode plot");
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
  cmd->add_option("--pade-order", opts->pade_order, "Pade order 1..10 (the paper: 3)")
      ->capture_default_str();
  cmd->add_option("--method", opts->method,
                  "Discretisation: zoh | tustin | matched (needs --sample-rate-hz)")
      ->capture_default_str();
  cmd->add_option("--delay-convention", opts->delay_convention,
                  "table1 (Td = 88 us as Table 1) | transport (Td minus the 11 kHz ZOH half "
                  "sample: 42.55 us)")
      ->capture_default_str();
  cmd->callback([opts] { run_bode(*opts); });
}

}  // namespace smlc::cli
