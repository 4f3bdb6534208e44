// The output folder of `smlc reproduce`: the same command twice gives the same bytes in every
// data file, a run equal to another is written once (its summary names the files), and a figure
// that fails leaves no PNG or temporary file behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "smlc/reproduce/reproduce.hpp"

namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool is_data(const fs::path& p) {
  const std::string e = p.extension().string();
  return e == ".csv" || e == ".json" || e == ".mat" || e == ".md";
}

// Every data file under dir, by path relative to dir.
std::map<std::string, std::string> data_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && is_data(e.path())) {
      out[fs::relative(e.path(), dir).string()] = read(e.path());
    }
  }
  return out;
}

int reproduce(const fs::path& out) {
  const std::string cmd =
      std::string(SMLC_CLI) + " reproduce --no-plots --out '" + out.string() + "' > /dev/null 2>&1";
  return std::system(cmd.c_str());
}

// DIR of `smlc reproduce --no-plots` run number `which` (1 or 2), run once per test process and
// removed at its end.
const fs::path& output(int which) {
  struct Outputs {
    std::map<int, fs::path> dirs;
    ~Outputs() {
      std::error_code ec;
      for (const auto& [k, d] : dirs) fs::remove_all(d, ec);
    }
  };
  static Outputs done;
  auto it = done.dirs.find(which);
  if (it == done.dirs.end()) {
    const fs::path dir =
        fs::temp_directory_path() /
        ("smlc_test_reproduce_" + std::to_string(::getpid()) + "_" + std::to_string(which));
    fs::remove_all(dir);
    EXPECT_EQ(reproduce(dir), 0) << dir;
    it = done.dirs.emplace(which, dir).first;
  }
  return it->second;
}

TEST(ReproduceOutput, SameCommandTwiceGivesTheSameBytes) {
  const auto a = data_files(output(1));
  const auto b = data_files(output(2));
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [rel, bytes] : a) {
    const auto it = b.find(rel);
    ASSERT_NE(it, b.end()) << rel;
    EXPECT_TRUE(bytes == it->second) << rel << " differs between two runs";
  }
  EXPECT_TRUE(a.count("claims.json") && a.count("report.md") && a.count("fig5/timeseries.csv"));
}

TEST(ReproduceOutput, NoDataFileIsWrittenTwice) {
  std::map<std::string, std::string> seen;  // bytes -> first path
  for (const auto& [rel, bytes] : data_files(output(1))) {
    if (fs::path(rel).extension() != ".csv") continue;
    const auto [it, fresh] = seen.emplace(bytes, rel);
    EXPECT_TRUE(fresh) << rel << " repeats " << it->second;
  }
}

TEST(ReproduceOutput, ReusedRunsNameTheirFiles) {
  const fs::path& dir = output(1);
  // fig6 is fig5's run: its summary names fig5's traces and spectra.
  const auto fig6 = nlohmann::json::parse(read(dir / "fig6" / "summary.json"));
  EXPECT_EQ(fig6.at("timeseries_csv"), "../fig5/timeseries.csv");
  EXPECT_EQ(fig6.at("psd_csv"), "../fig5/psd.csv");
  EXPECT_FALSE(fs::exists(dir / "fig6" / "psd.csv"));
  // fig13's 1 Hz runs are fig12's (same configuration apart from the name).
  const auto fig13 = nlohmann::json::parse(read(dir / "fig13" / "summary.json"));
  int reused = 0;
  for (const auto& run : fig13.at("runs")) {
    for (const char* key : {"timeseries_csv", "psd_csv"}) {
      if (!run.contains(key)) continue;
      EXPECT_TRUE(fs::exists(dir / "fig13" / run.at(key).get<std::string>()))
          << run.at("name") << " " << key;
    }
    if (run.contains("timeseries_csv")) {
      ++reused;
      EXPECT_FALSE(fs::exists(dir / "fig13" / run.at("name").get<std::string>()));
    }
  }
  EXPECT_EQ(reused, 2);
}

// Issue 17, item 14: each run folder with traces has its .mat (what MATLAB users load), named
// as `smlc run` names it (<scenario>.mat), with the summary inside.
TEST(ReproduceOutput, EveryRunFolderHasItsMat) {
  const fs::path& dir = output(1);
  int folders = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename() != "timeseries.csv") continue;
    ++folders;
    const fs::path folder = e.path().parent_path();
    const std::string scenario = fs::relative(folder, dir).begin()->string();  // fig5, fig8, ...
    const std::string mat = read(folder / (scenario + ".mat"));
    EXPECT_EQ(mat.rfind("MATLAB 5.0 MAT-file", 0), 0u) << folder;
    EXPECT_NE(mat.find("summary_json"), std::string::npos) << folder;
  }
  EXPECT_GE(folders, 5);
}

// The traces' numbers to 9 significant digits: the header, empty cells (after a divergence)
// and short numbers stay as written; long ones are within half a unit of the 9th digit.
TEST(RoundCsvNumbers, RoundsLongNumbersOnly) {
  const std::string in =
      "t_s,e_pd_um,e_smlc_um\n0,0.0006112228124411959,\n2e-04,-1234.5678901234567,1e-300\n";
  const std::string out = smlc::reproduce::round_csv_numbers(in, 9);
  EXPECT_EQ(out, "t_s,e_pd_um,e_smlc_um\n0,0.000611222812,\n2e-04,-1234.56789,1e-300\n");
  EXPECT_EQ(smlc::reproduce::round_csv_numbers("a,b\n", 9), "a,b\n");
  EXPECT_EQ(smlc::reproduce::round_csv_numbers("a,b\nx,1.00000000001", 9), "a,b\nx,1");
  // |rounded - v| <= 5e-9 |v|: half a unit in the 9th significant digit, relative to a leading 1.
  const double v = 0.0006112228124411959;
  EXPECT_LE(std::abs(0.000611222812 - v), 5e-9 * v);
}

// A figure whose data is missing fails with its name and the script's message, and leaves
// neither a PNG nor a temporary file.
TEST(PlotBatch, AFailedFigureLeavesNoFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("smlc_test_plot_fail_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "fig5");
  std::ofstream(dir / "fig5" / "summary.json") << "{\"controllers\": {}, \"config\": {}}";
  std::string message;
  try {
    smlc::reproduce::PlotBatch batch(dir, 1);
    batch.submit("fig5");
    batch.finish();
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("fig5"), std::string::npos) << message;
  EXPECT_NE(message.find("Error"), std::string::npos) << message;  // the Python exception
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);  // summary.json only
  fs::remove_all(dir);
}

}  // namespace
