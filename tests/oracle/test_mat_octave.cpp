// The .mat export read by Octave (octave-cli): variable values and sizes as smlc wrote them.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include "smlc/io/files.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/run.hpp"

namespace fs = std::filesystem;
namespace {

TEST(MatOctave, OctaveReadsTheTimeSeriesAndMetrics) {
  smlc::scenario::LoadOptions o;
  o.overrides = {"duration_periods=4", "sensor.noise_std_um=0.02"};
  const auto r = smlc::scenario::load_scenario(
      fs::path(SMLC_SOURCE_DIR) / "scenarios/examples/vcm_60hz_pd_vs_smlc.toml", o);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  smlc::scenario::RunOptions ro;  // by field: it also holds the learned-state hooks
  ro.analyze = false;
  ro.psd = false;
  const auto run = smlc::scenario::run_scenario(*r.scenario, ro);
  const fs::path dir =
      fs::temp_directory_path() / ("smlc_test_mat_octave_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  smlc::io::write_file_atomic(dir / "run.mat", smlc::io::mat_bytes(run));
  const std::string cmd =
      "cd '" + dir.string() +
      "' && octave-cli --no-gui --quiet --eval \"load('run.mat'); "
      "printf('%d %d\\n', numel(t_s), numel(e_smlc_um)); "
      "printf('%.17g\\n', t_s(101), e_pd_um(1234), e_smlc_um(end), w_smlc_a(2000), "
      "steady_rms_pd_um, period_rms_smlc_um(3)); "
      "s = jsondecode(summary_json); printf('%s\\n', s.scenario);\" 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  ASSERT_EQ(::pclose(p), 0) << out;
  std::istringstream in(out);
  long n_t = 0, n_e = 0;
  in >> n_t >> n_e;
  const auto& tr = run.sim.controllers;
  EXPECT_EQ(n_t, static_cast<long>(run.sim.time_s.size()));
  EXPECT_EQ(n_e, n_t);
  double v[6];
  for (double& x : v) in >> x;
  // Exact: the .mat holds the doubles themselves and %.17g round-trips them.
  EXPECT_EQ(v[0], run.sim.time_s[100]);
  EXPECT_EQ(v[1], tr[0].trace.e_um[1233]);
  EXPECT_EQ(v[2], tr[1].trace.e_um.back());
  EXPECT_EQ(v[3], tr[1].trace.w_a[1999]);
  EXPECT_EQ(v[4], *run.controllers[0].metrics.steady_rms_um);
  EXPECT_EQ(v[5], run.controllers[1].metrics.period_rms_um[2]);
  std::string name;
  in >> name;
  EXPECT_EQ(name, "vcm_60hz_pd_vs_smlc");
  fs::remove_all(dir);
}

}  // namespace
