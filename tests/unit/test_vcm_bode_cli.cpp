// `smlc bode --plant vcm` as DESIGN.md section 6 specifies it: flags, default grid, CSV columns,
// unwrapped phase with its first point in (-360, 0], the resonance peaks, the PNG, exit codes.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cli_run.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace {

struct CliRun {
  int rc;
  std::string out;
};

CliRun run(const std::string& args) {
  const smlc_test::CliResult r = smlc_test::run_shell("'" + std::string(SMLC_CLI) + "' " + args);
  return CliRun{r.code, r.out};
}

struct Csv {
  std::string header;
  std::vector<std::array<double, 5>> rows;
};

Csv parse(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::getline(in, c.header);
  std::string line;
  while (std::getline(in, line)) {
    std::array<double, 5> r{};
    std::istringstream ls(line);
    std::string cell;
    for (double& v : r) {
      std::getline(ls, cell, ',');
      v = std::stod(cell);
    }
    c.rows.push_back(r);
  }
  return c;
}

std::filesystem::path temp_dir() {
  auto d =
      std::filesystem::temp_directory_path() / ("smlc-bode-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST(BodeCli, ContinuousDefaultGridColumnsAndPeaks) {
  const CliRun r = run("bode --plant vcm");
  ASSERT_EQ(r.rc, 0) << r.out;
  const Csv c = parse(r.out);
  EXPECT_EQ(c.header, "f_hz,re,im,mag_db,phase_deg");
  ASSERT_EQ(c.rows.size(), 200u);
  EXPECT_EQ(c.rows.front()[0], 1.0);
  EXPECT_EQ(c.rows.back()[0], 50e3);
  EXPECT_GT(c.rows.front()[4], -360.0);
  EXPECT_LE(c.rows.front()[4], 0.0);
  // Columns agree with each other and with the library: |re + j im| in dB, and the library's
  // response of the same model (printed with 17 digits: 1e-15 relative).
  smlc::Vector f(200);
  for (size_t i = 0; i < 200; ++i) f(static_cast<Eigen::Index>(i)) = c.rows[i][0];
  const smlc::ComplexVector g = smlc::frequency_response(smlc::vcm_continuous(), f);
  for (size_t i = 0; i < 200; ++i) {
    const auto& row = c.rows[i];
    const std::complex<double> gi = g(static_cast<Eigen::Index>(i));
    EXPECT_NEAR(row[1], gi.real(), 1e-15 * std::abs(gi));
    EXPECT_NEAR(row[2], gi.imag(), 1e-15 * std::abs(gi));
    EXPECT_NEAR(row[3], 20 * std::log10(std::abs(gi)), 1e-12);
    const double wrapped = std::remainder(row[4] - std::arg(gi) * 180 / M_PI, 360.0);
    EXPECT_NEAR(wrapped, 0.0, 1e-9);  // unwrapped phase: same angle modulo 360
    if (i > 0) {
      EXPECT_LT(std::abs(row[4] - c.rows[i - 1][4]), 180.0);  // no jumps
    }
  }
  // Resonance peaks: local maxima of mag_db within one grid step (5.6 %) of 5.2 and 6.1 kHz.
  std::vector<double> peaks;
  for (size_t i = 1; i + 1 < c.rows.size(); ++i) {
    if (c.rows[i][3] > c.rows[i - 1][3] && c.rows[i][3] > c.rows[i + 1][3]) {
      peaks.push_back(c.rows[i][0]);
    }
  }
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_NEAR(peaks[0], 5200.0, 0.056 * 5200.0);
  EXPECT_NEAR(peaks[1], 6100.0, 0.056 * 6100.0);
}

TEST(BodeCli, DiscreteGridEndsAtNyquistAndListedFrequencies) {
  const CliRun r = run("bode --plant vcm --sample-rate-hz 100000 --delay exact");
  ASSERT_EQ(r.rc, 0) << r.out;
  const Csv c = parse(r.out);
  ASSERT_EQ(c.rows.size(), 200u);
  EXPECT_EQ(c.rows.back()[0], 50e3);
  const CliRun r2 = run("bode --plant vcm --sample-rate-hz 1000 --freq-hz 10,100,499.5");
  ASSERT_EQ(r2.rc, 0) << r2.out;
  const Csv c2 = parse(r2.out);
  ASSERT_EQ(c2.rows.size(), 3u);
  EXPECT_EQ(c2.rows[2][0], 499.5);
  const smlc::ComplexVector g =
      smlc::frequency_response(smlc::vcm_discrete(1000.0), (smlc::Vector(1) << 100.0).finished());
  EXPECT_NEAR(c2.rows[1][1], g(0).real(), 1e-15 * std::abs(g(0)));
  // Tustin and matched are accepted for the Pade model.
  EXPECT_EQ(run("bode --sample-rate-hz 20000 --method tustin --freq-hz 100").rc, 0);
  EXPECT_EQ(run("bode --sample-rate-hz 20000 --method matched --freq-hz 100").rc, 0);
}

TEST(BodeCli, OutFileAndPlot) {
  const auto dir = temp_dir();
  const auto csv = dir / "vcm.csv";
  const auto png = dir / "vcm.png";
  const CliRun r = run("bode --plant vcm --out " + csv.string() + " --plot " + png.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_TRUE(r.out.empty()) << r.out;  // CSV went to the file
  std::ifstream in(csv);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(parse(ss.str()).rows.size(), 200u);
  std::ifstream p(png, std::ios::binary);
  std::array<char, 8> sig{};
  p.read(sig.data(), 8);
  EXPECT_EQ(std::string(sig.data() + 1, 3), "PNG");
  EXPECT_GT(std::filesystem::file_size(png), 10000u);
  // Nothing else left in the folder (temporary files are renamed or removed).
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2);
  std::filesystem::remove_all(dir);
}

TEST(BodeCli, BadInputExitsWithUsageError) {
  CliRun r = run("bode --plant vcm --delay exact");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--delay exact: an exact delay exists only in discrete time"),
            std::string::npos)
      << r.out;
  r = run("bode --plant vcm --pade-order 11");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("pade: order = 11: must be in 1..10"), std::string::npos) << r.out;
  r = run("bode --plant vcmx");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("plant = \"vcmx\": unknown built-in plant"), std::string::npos) << r.out;
  r = run("bode --sample-rate-hz 1000 --freq-hz 600");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--freq-hz value 600: must be finite and > 0 Hz and <= the Nyquist "
                       "frequency 500 Hz"),
            std::string::npos)
      << r.out;
  r = run("bode --sample-rate-hz 100000 --delay exact --method tustin");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("method must be zoh"), std::string::npos) << r.out;
  r = run("bode --method fancy --sample-rate-hz 1000");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("method = \"fancy\""), std::string::npos) << r.out;
}

// smlc bode --scenario FILE --response R: the loop of a scenario's controller, checked against
// L(z) = C(z) z^-D P(z) evaluated here from its parts: the plant's frequency response (the
// library's, on the scenario's discrete plant) times C(e^{jw dt}) written out from the pinned
// discrete PD law u = -K((1 - z^-1)/dt + Lambda) e (DESIGN.md section 2), times the sensor
// delay z^-D.
TEST(BodeCli, ScenarioLoopEqualsPlantTimesController) {
  const auto dir = temp_dir();
  const auto file = dir / "loop.toml";
  {
    std::ofstream o(file);
    o << "sample_rate_hz = 20000\n[sensor]\ndelay_samples = 2\n"
         "[controllers.pd]\nK = 1.0e-5\nLambda = 700.0\n"
         "[controllers.smlc]\nK = 2.0e-5\nLambda = 500.0\nKL = 0.02\nN = 20\n";
  }
  const double fs = 20000.0, dt = 1.0 / fs;
  const std::vector<double> freqs = {30.0, 250.0, 1800.0, 7000.0};
  const smlc::scenario::LoadResult lr = smlc::scenario::load_scenario(file);
  ASSERT_TRUE(lr.ok()) << lr.problems_text();
  smlc::scenario::Scenario no_delay = *lr.scenario;
  no_delay.sensor.delay_samples = 0;
  const smlc::StateSpace p = smlc::scenario::loop_plant(no_delay);
  smlc::Vector f(4);
  for (int i = 0; i < 4; ++i) f(i) = freqs[static_cast<size_t>(i)];
  const smlc::ComplexVector pz = smlc::frequency_response(p, f);
  const std::complex<double> j(0.0, 1.0);
  for (const auto& [name, K, Lambda] :
       {std::tuple{"pd", 1.0e-5, 700.0}, std::tuple{"smlc", 2.0e-5, 500.0}}) {
    const CliRun r = run("bode --scenario " + file.string() + " --response loop --controller " +
                         name + " --freq-hz 30,250,1800,7000");
    ASSERT_EQ(r.rc, 0) << r.out;
    const Csv c = parse(r.out);
    EXPECT_EQ(c.header, "f_hz,re,im,mag_db,phase_deg");
    ASSERT_EQ(c.rows.size(), 4u);
    for (int i = 0; i < 4; ++i) {
      const std::complex<double> zi = std::exp(-j * 2.0 * M_PI * freqs[size_t(i)] * dt);  // z^-1
      const std::complex<double> cz = K * ((1.0 - zi) / dt + Lambda);
      const std::complex<double> l = cz * zi * zi * pz(i);
      const auto& row = c.rows[size_t(i)];
      // Two evaluation paths of the same rational function (a series state space against a
      // product of responses): agreement to round-off of a ~10-state model, 1e-9 relative.
      EXPECT_NEAR(row[1], l.real(), 1e-9 * std::abs(l)) << name << " at " << freqs[size_t(i)];
      EXPECT_NEAR(row[2], l.imag(), 1e-9 * std::abs(l)) << name << " at " << freqs[size_t(i)];
    }
    // Sensitivity and complementary sensitivity from the same L: S = 1/(1+L), T = L/(1+L).
    const Csv s =
        parse(run("bode --scenario " + file.string() + " --response sensitivity --controller " +
                  name + " --freq-hz 30,250,1800,7000")
                  .out);
    const Csv t =
        parse(run("bode --scenario " + file.string() + " --response complementary --controller " +
                  name + " --freq-hz 30,250,1800,7000")
                  .out);
    ASSERT_EQ(s.rows.size(), 4u);
    ASSERT_EQ(t.rows.size(), 4u);
    for (size_t i = 0; i < 4; ++i) {
      const std::complex<double> l(c.rows[i][1], c.rows[i][2]);
      const std::complex<double> sv = 1.0 / (1.0 + l), tv = l / (1.0 + l);
      EXPECT_NEAR(s.rows[i][1], sv.real(), 1e-9 * std::abs(sv));  // as above
      EXPECT_NEAR(s.rows[i][2], sv.imag(), 1e-9 * std::abs(sv));
      EXPECT_NEAR(t.rows[i][1], tv.real(), 1e-9 * std::abs(tv));
      EXPECT_NEAR(t.rows[i][2], tv.imag(), 1e-9 * std::abs(tv));
    }
  }
  // The controller alone, and the plant with the sensor delay.
  const Csv cc = parse(run("bode --scenario " + file.string() +
                           " --response controller --controller pd --freq-hz 250")
                           .out);
  ASSERT_EQ(cc.rows.size(), 1u);
  const std::complex<double> z1 = std::exp(-j * 2.0 * M_PI * 250.0 * dt);
  const std::complex<double> c250 = 1.0e-5 * ((1.0 - z1) / dt + 700.0);
  EXPECT_NEAR(cc.rows[0][1], c250.real(), 1e-12 * std::abs(c250));  // 2-state model: round-off
  EXPECT_NEAR(cc.rows[0][2], c250.imag(), 1e-12 * std::abs(c250));
  const Csv pp =
      parse(run("bode --scenario " + file.string() + " --response plant --freq-hz 250").out);
  ASSERT_EQ(pp.rows.size(), 1u);
  const std::complex<double> pd = z1 * z1 * pz(1);
  EXPECT_NEAR(pp.rows[0][1], pd.real(), 1e-9 * std::abs(pd));  // as the loop above
  EXPECT_NEAR(pp.rows[0][2], pd.imag(), 1e-9 * std::abs(pd));
  // Every controller: one file per controller with --out; PNGs likewise.
  const CliRun all = run("bode --scenario " + file.string() + " --out " + (dir / "l.csv").string() +
                         " --plot " + (dir / "l.png").string());
  ASSERT_EQ(all.rc, 0) << all.out;
  for (const char* n : {"l_pd.csv", "l_smlc.csv", "l_pd.png", "l_smlc.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / n)) << n;
  }
  EXPECT_EQ(parse(run("bode --scenario " + file.string() + " --controller pd").out).rows.size(),
            200u);  // the default grid
  std::filesystem::remove_all(dir);
}

TEST(BodeCli, ScenarioErrorsNameTheFlag) {
  const std::string ex =
      std::string(SMLC_SOURCE_DIR) + "/scenarios/examples/vcm_60hz_pd_vs_smlc.toml";
  CliRun r = run("bode --scenario " + ex + " --response lop --controller pd");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--response = \"lop\": must be one of plant, controller, loop"),
            std::string::npos)
      << r.out;
  r = run("bode --scenario " + ex + " --controller pdd");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--controller \"pdd\": no such controller (the scenario has pd, smlc)"),
            std::string::npos)
      << r.out;
  r = run("bode --scenario " + ex);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("has 2 controllers (pd, smlc): name one with --controller NAME"),
            std::string::npos)
      << r.out;
  r = run("bode --scenario " + ex + " --controller pd --sample-rate-hz 1000");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("leave out --plant, --sample-rate-hz"), std::string::npos) << r.out;
  r = run("bode --scenario " + ex + " --controller pd --freq-hz 60000");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--freq-hz value 60000: must be finite and > 0 Hz and <= the Nyquist "
                       "frequency 50000 Hz"),
            std::string::npos)
      << r.out;
  r = run("bode --plant vcm --response loop");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--response: applies to a scenario only"), std::string::npos) << r.out;
  r = run("bode --scenario /nonexistent.toml --controller pd");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("/nonexistent.toml: no such file"), std::string::npos) << r.out;
  r = run("bode --scenario " + ex + " --controller pd --set controllers.pd.K=-1");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("controllers.pd.K = -1"), std::string::npos) << r.out;
}
