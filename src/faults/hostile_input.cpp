// Hostile input (issue 17): the cases, one per reproducer of the issue and its variants. Each
// runs the built smlc as a child and checks its exit code, that the message names the key, the
// value as written and the limit, and (for some) what it wrote.
#include "smlc/faults/hostile_input.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "smlc/control/problem.hpp"
#include "smlc/faults/bad_input.hpp"
#include "smlc/scenario/limits.hpp"
#include "smlc/scenario/sweep.hpp"

namespace smlc::faults {
namespace fs = std::filesystem;

namespace {

// Every case ends within seconds (they are refused before any work, or run 3 periods); 60 s is
// the verdict "hangs" with room for a loaded machine and the sanitizer build.
constexpr double kTimeoutS = 60.0;
// The address space of a memory bomb's run: far below what the bombs asked for (18 GB, 22 GB),
// far above what smlc needs to refuse them (its binary, libraries and a small scenario).
constexpr long long kBombAddressSpace = 1LL << 30;

const char* kBase =
    "name = \"hostile\"\nsample_rate_hz = 100000\nduration_periods = 3\n"
    "[controllers.pd]\nK = 3.383e-5\nLambda = 1466\n"
    "[controllers.smlc]\nK = 3.383e-5\nLambda = 1466\nKL = 0.1\nN = 25\nsp_over_h = 1.5\n";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string shell_word(const std::string& a) {
  bool plain = !a.empty();
  for (char c : a) {
    const auto u = static_cast<unsigned char>(c);
    plain = plain && (std::isalnum(u) || std::string_view("/._-=:,+").find(c) != std::string::npos);
  }
  if (plain) return a;
  std::string out = "$'";
  for (char c : a) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\'' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", u);
      out += b;
    } else {
      out += c;
    }
  }
  return out + "'";
}

// A dotted key of n parts: a.a.a...
std::string dotted(int n) {
  std::string k = "a";
  for (int i = 1; i < n; ++i) k += ".a";
  return k;
}

// The first summary.json under dir (the run's folder layout aside).
std::optional<nlohmann::json> find_summary(const fs::path& dir) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->path().filename() == "summary.json") {
      const std::string text = slurp(it->path());
      if (nlohmann::json::accept(text)) return nlohmann::json::parse(text);
    }
  }
  return std::nullopt;
}

struct Spec {
  std::string id, row;
  std::vector<std::string> args;
  std::vector<int> codes;
  std::vector<std::string> mention = {}, not_mention = {};
  long long address_space = 0;
  // An extra check after the run: "" when it holds, else what failed.
  std::function<std::string()> after = {};
};

}  // namespace

std::vector<HostileCase> run_hostile_cases(const std::string& cli, const std::string& scratch_dir,
                                           const std::string& row) {
  const fs::path dir(scratch_dir);
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  const auto file = [&](const std::string& name, const std::string& text) {
    const fs::path p = dir / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  };
  const std::string base = file("base.toml", kBase);
  // Item 3: nesting. The reproducer (a header of ~24 000 parts: SIGSEGV) and variants.
  const std::string header = file("header.toml", "[" + dotted(24000) + "]\nx = 1\n");
  const std::string key = file("key.toml", std::string(kBase) + dotted(24000) + " = 1\n");
  const std::string json_deep =
      file("deep.json", std::string(100000, '[') + std::string(100000, ']'));
  const std::string array_header = file("array_header.toml", "[[" + dotted(40) + "]]\nx = 1\n");
  std::string many_keys;
  for (int i = 0; i <= scenario::kMaxKeys; ++i) many_keys += "k" + std::to_string(i) + " = 1\n";
  const std::string keys = file("many_keys.toml", many_keys);
  // Item 4: memory bombs that validate.
  const std::string exact = file("exact_delay.toml", std::string(kBase) +
                                                         "[plant]\ndelay_model = \"exact\"\n"
                                                         "delay_s = 0.5\n");
  std::string harmonics = "name = \"h\"\nduration_periods = 3\n[disturbance]\nf0_hz = 1\n";
  std::string orders = "harmonic_orders = [", amps = "harmonic_amplitudes_a = [";
  for (int h = 1; h <= 2 * scenario::kMaxHarmonics; ++h) {
    orders += (h > 1 ? ", " : "") + std::to_string(h);
    amps += std::string(h > 1 ? ", " : "") + "1e-6";
  }
  harmonics += orders + "]\n" + amps + "]\n";
  harmonics += "[controllers.pd]\nK = 3.383e-5\nLambda = 1466\n";
  const std::string many_harmonics = file("harmonics.toml", harmonics);
  // Item 6: a dropout of INT64_MAX samples (and one longer than the run).
  const auto dropout = [&](const std::string& name, const std::string& samples) {
    return file(name, std::string(kBase) +
                          "[[events]]\nkind = \"sensor_dropout\"\ntime_periods = 2\nsamples = " +
                          samples + "\n");
  };
  const std::string drop_max = dropout("dropout_max.toml", "9223372036854775807");
  const std::string drop_long = dropout("dropout_long.toml", "1000000");
  const fs::path out = dir / "out";
  const fs::path a_folder = dir / "a_folder";
  fs::create_directories(a_folder);
  const std::string esc = "\x1b[31m";

  // The dropout's effect, read from summary.json: every remaining sample flagged.
  const auto dropped_to_end = [&](const std::string& leaf) {
    return [&, leaf]() -> std::string {
      const auto j = find_summary(out / leaf);
      if (!j) return "no summary.json written";
      // 3 periods at 100 kHz / 60 Hz: 5000 samples; period 2 starts at ceil(2 x 5000/3).
      const std::int64_t left = 5000 - 3334;
      for (const char* c : {"pd", "smlc"}) {
        const auto& ctl = (*j)["controllers"][c];
        if (!ctl.contains("nonfinite_measurements") ||
            ctl["nonfinite_measurements"].get<std::int64_t>() != left) {
          return std::string("controllers.") + c + ".nonfinite_measurements is " +
                 (ctl.contains("nonfinite_measurements") ? ctl["nonfinite_measurements"].dump()
                                                         : "absent") +
                 ", expected " + std::to_string(left);
        }
      }
      return "";
    };
  };
  const auto nothing_in = [&](const std::string& leaf) {
    return [&, leaf]() -> std::string {
      std::error_code e;
      return fs::exists(out / leaf, e) ? (out / leaf).string() + " was written" : "";
    };
  };
  const std::string c = cli;
  const std::string lim = std::to_string(scenario::kMaxNesting);
  std::vector<Spec> specs = {
      // --- nesting and sizes (item 3)
      {"nesting.header_24000",
       "nesting",
       {c, "validate", header},
       {2},
       {"header.toml:1:1", "nested more than " + lim, "limit is " + lim},
       {},
       kBombAddressSpace},
      {"nesting.run_header_24000",
       "nesting",
       {c, "run", header, "--out", (out / "deep").string(), "--no-plots"},
       {2},
       {"nested more than " + lim},
       {},
       kBombAddressSpace,
       nothing_in("deep")},
      {"nesting.key_24000",
       "nesting",
       {c, "validate", key},
       {2},
       {"key.toml:13:1", "nested more than " + lim},
       {},
       kBombAddressSpace},
      {"nesting.json_100000",
       "nesting",
       {c, "validate", json_deep},
       {2},
       {"nested more than " + lim},
       {},
       kBombAddressSpace},
      {"nesting.array_header_40",
       "nesting",
       {c, "validate", array_header},
       {2},
       {"nested more than " + lim},
       {}},
      {"nesting.set_key_24000",
       "nesting",
       {c, "validate", base, "--set", dotted(24000) + "=1"},
       {2},
       {"24000 parts", "limit is " + lim},
       {},
       kBombAddressSpace},
      {"nesting.keys",
       "nesting",
       {c, "validate", keys},
       {2},
       {"more than " + std::to_string(scenario::kMaxKeys) + " keys"},
       {}},
      // --- memory bombs (item 4)
      {"memory.exact_delay_0.5s",
       "memory",
       {c, "validate", exact},
       {2},
       {"plant.delay_s = 0.5", "50000 states", "at most 16", "delay_model = \"pade\""},
       {},
       kBombAddressSpace},
      {"memory.exact_delay_1e300",
       "memory",
       {c, "validate", exact, "--set", "plant.delay_s=1e300"},
       {2},
       {"plant.delay_s = 1e300", "at most 16"},
       {},
       kBombAddressSpace},
      {"memory.duration_1e12_periods",
       "memory",
       {c, "run", base, "--set", "duration_periods=1e12", "--out", (out / "long").string(),
        "--no-plots"},
       {2},
       {"duration_periods = 1e12", std::to_string(scenario::kMaxTicks) + " samples"},
       {"bad_alloc"},
       kBombAddressSpace,
       nothing_in("long")},
      {"memory.recorded_values",
       "memory",
       {c, "validate", base, "--set", "duration_periods=100000"},
       {2},
       {"record.decimation = 1", "limit is " + std::to_string(scenario::kMaxRecordedValues),
        "record.decimation >= "},
       {},
       kBombAddressSpace},
      {"memory.recorded_values_decimated",
       "memory",
       {c, "validate", base, "--set", "duration_periods=100000", "--set", "record.decimation=1000"},
       {0},
       {},
       {"error"}},
      {"memory.sweep_1e9_points",
       "memory",
       {c, "sweep", base, "--vary", "controllers.smlc.KL=0.01:0.1:1000000000", "--out",
        (out / "sweep_big").string(), "--no-plot"},
       {2},
       {"1000000000 points", "at most " + std::to_string(scenario::kMaxSweepPoints),
        "split the grid"},
       {},
       kBombAddressSpace,
       nothing_in("sweep_big")},
      {"memory.sweep_grid_product",
       "memory",
       {c, "sweep", base, "--vary", "controllers.smlc.KL=0.01:0.1:1000", "--vary",
        "controllers.smlc.K=1e-5:4e-5:1000", "--out", (out / "sweep_grid").string(), "--no-plot"},
       {2},
       {"1000 x 1000 = 1000000 points"},
       {},
       kBombAddressSpace,
       nothing_in("sweep_grid")},
      {"memory.harmonics_2000",
       "memory",
       {c, "validate", many_harmonics},
       {2},
       {"disturbance.harmonic_orders", "at most " + std::to_string(scenario::kMaxHarmonics)},
       {},
       kBombAddressSpace},
      {"memory.N_2e40_undersampled",
       "memory",
       {c, "validate", base, "--set", "controllers.smlc.N=1099511627776", "--set",
        "allow_undersampled_basis=true"},
       {2},
       {"controllers.smlc.N = 1099511627776", "must be <= 1048576"},
       {},
       kBombAddressSpace},
      // --- sweeps that lie (item 5)
      {"sweep.same_key_twice",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.KL=0.01:0.1:2", "--vary",
        "controllers.smlc.KL=0.2:0.3:2", "--out", (out / "s1").string(), "--no-plot"},
       {2},
       {"controllers.smlc.KL=0.2:0.3:2", "already on another axis"},
       {},
       0,
       nothing_in("s1")},
      {"sweep.vary_and_set",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.KL=0.01:0.1:2", "--set",
        "controllers.smlc.KL=0.5", "--out", (out / "s2").string(), "--no-plot"},
       {2},
       {"both varied and fixed"},
       {},
       0,
       nothing_in("s2")},
      {"sweep.integer_duplicates",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.N=10:11:3", "--out", (out / "s3").string(),
        "--no-plot"},
       {2},
       {"controllers.smlc.N=10:11:3", "10, 11, 11", "count <= 2"},
       {},
       0,
       nothing_in("s3")},
      {"sweep.float_duplicates",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.KL=0.1:0.1:3", "--out", (out / "s4").string(),
        "--no-plot"},
       {2},
       {"repeat a value"},
       {},
       0,
       nothing_in("s4")},
      {"sweep.jobs_0",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.N=10:20:2", "--jobs", "0", "--out",
        (out / "s5").string(), "--no-plot"},
       {2},
       {"--jobs"},
       {},
       0,
       nothing_in("s5")},
      {"sweep.jobs_negative",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.N=10:20:2", "--jobs", "-3", "--out",
        (out / "s6").string(), "--no-plot"},
       {2},
       {"--jobs"},
       {},
       0,
       nothing_in("s6")},
      {"sweep.unknown_metric",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.N=10:20:2", "--metric", "nope", "--out",
        (out / "s7").string()},
       {2},
       {"--metric \"nope\"", "smlc.steady_rms_um"},
       {},
       0,
       nothing_in("s7")},
      {"sweep.non_numeric_metric",
       "sweep",
       {c, "sweep", base, "--vary", "controllers.smlc.N=10:20:2", "--metric", "smlc.status",
        "--out", (out / "s8").string(), "--no-plot"},
       {2},
       {"--metric \"smlc.status\""},
       {},
       0,
       nothing_in("s8")},
      {"sweep.reproduce_jobs_0",
       "sweep",
       {c, "reproduce", "--only", "fig2to4", "--jobs", "0", "--no-plots", "--out",
        (out / "r1").string()},
       {2},
       {"--jobs"},
       {},
       0,
       nothing_in("r1")},
      // --- silent drops (item 6)
      {"drops.dropout_int64_max",
       "drops",
       {c, "run", drop_max, "--out", (out / "d1").string(), "--no-plots"},
       {0},
       {"events[1].samples = 9223372036854775807", "runs past the end of the run"},
       {},
       0,
       dropped_to_end("d1")},
      {"drops.dropout_longer_than_run",
       "drops",
       {c, "run", drop_long, "--out", (out / "d2").string(), "--no-plots"},
       {0},
       {"events[1].samples = 1000000", "runs past the end of the run"},
       {},
       0,
       dropped_to_end("d2")},
      {"drops.set_newline",
       "drops",
       {c, "validate", base, "--set", "seed=7\nseed=9"},
       {2},
       {"seed = 7\\nseed=9", "control character"},
       {}},
      {"drops.set_carriage_return",
       "drops",
       {c, "validate", base, "--set", "controllers.smlc.KL=0.1\r"},
       {2},
       {"control character (\\r)"},
       {}},
      {"drops.faults_only_empty",
       "drops",
       {c, "faults", "--only", "", "--no-cli"},
       {2},
       {"empty case id"},
       {}},
      {"drops.faults_only_empty_item",
       "drops",
       {c, "faults", "--only", "glitch,", "--no-cli"},
       {2},
       {"empty case id"},
       {}},
      {"drops.reproduce_only_empty",
       "drops",
       {c, "reproduce", "--only", "", "--no-plots", "--out", (out / "r2").string()},
       {2},
       {"empty scenario id"},
       {},
       0,
       nothing_in("r2")},
      {"drops.reproduce_only_empty_item",
       "drops",
       {c, "reproduce", "--only", "fig2to4,", "--no-plots", "--out", (out / "r3").string()},
       {2},
       {"empty scenario id"},
       {},
       0,
       nothing_in("r3")},
      // --- values in messages as written (item 10)
      {"messages.N_2e40",
       "messages",
       {c, "validate", base, "--set", "controllers.smlc.N=1099511627776"},
       {2},
       {"controllers.smlc.N = 1099511627776"},
       {"1073741824", "1048577"}},
      {"messages.N_negative",
       "messages",
       {c, "validate", base, "--set", "controllers.smlc.N=-3"},
       {2},
       {"controllers.smlc.N = -3: must be >= 2"},
       {"N = 0"}},
      {"messages.N_float",
       "messages",
       {c, "validate", base, "--set", "controllers.smlc.N=25.0"},
       {2},
       {"controllers.smlc.N = 25.0: must be an integer"},
       {}},
      {"messages.N_float_in_file",
       "messages",
       {c, "validate",
        file("n_float.toml", std::string(kBase) + "[controllers.smlc2]\nK = 3.383e-5\n"
                                                  "Lambda = 1466\nKL = 0.1\n"
                                                  "N = 25.0\n")},
       {2},
       {"n_float.toml:17:1: controllers.smlc2.N = 25.0: must be an integer"},
       {}},
      {"messages.K_1e308",
       "messages",
       {c, "validate", base, "--set", "controllers.smlc.K=1e308"},
       {2},
       {"controllers.smlc = K = 1e308"},
       {"plant = "}},
      {"messages.pd_Lambda_1e308",
       "messages",
       {c, "validate", base, "--set", "controllers.pd.Lambda=1e308"},
       {2},
       {"controllers.pd = K = 3.383e-5, Lambda = 1e308"},
       {"plant = "}},
      {"messages.bode_plot_folder",
       "messages",
       {c, "bode", "--plant", "vcm", "--plot", a_folder.string()},
       {2},
       {"--plot " + a_folder.string() + ": is a folder"},
       {"Success"}},
      {"messages.bode_out_folder",
       "messages",
       {c, "bode", "--plant", "vcm", "--out", a_folder.string()},
       {2},
       {"--out " + a_folder.string() + ": is a folder"},
       {"Success"}},
      {"messages.control_in_value",
       "messages",
       {c, "validate", base, "--set", "plant.type=" + esc + "vcm"},
       {2},
       {"[31mvcm", "control character"},
       {esc}},
      {"messages.control_in_file_name",
       "messages",
       {c, "validate", (dir / (esc + "no_such.toml")).string()},
       {2},
       {"\\x1b[31mno_such.toml"},
       {esc}},
      {"messages.control_in_toml_string",
       "messages",
       {c, "validate", file("esc.toml", std::string(kBase) + "[plant]\ntype = \"\\u001b[2Jss\"\n")},
       {2},
       {"[2Jss"},
       {"\x1b"}},
      {"messages.control_in_argument",
       "messages",
       {c, "analyze", "--N", "2" + esc},
       {2},
       {"\\x1b[31m"},
       {esc}},
  };
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer reserves terabytes of address space for its shadow: no --as limit there.
  for (Spec& s : specs) s.address_space = 0;
#endif
  std::vector<HostileCase> cases;
  int n = 0;
  for (const Spec& s : specs) {
    if (!row.empty() && s.row != row) continue;
    HostileCase hc;
    hc.id = s.id;
    hc.row = s.row;
    hc.allowed_codes = s.codes;
    hc.must_mention = s.mention;
    hc.must_not_mention = s.not_mention;
    hc.address_space_bytes = s.address_space;
    std::vector<std::string> argv = s.args;
    if (s.address_space > 0) {
      argv.insert(argv.begin(),
                  {"/usr/bin/prlimit", "--as=" + std::to_string(s.address_space), "--"});
    }
    for (const auto& a : argv) {
      std::string shown = shell_word(a);
      if (shown.size() > 120)
        shown = shown.substr(0, 60) + "...(" + std::to_string(a.size()) + " bytes)";
      hc.command += (hc.command.empty() ? "" : " ") + shown;
    }
    const ChildResult r = run_child(
        argv, "/dev/null", (dir / ("stderr_" + std::to_string(n++) + ".txt")).string(), kTimeoutS);
    hc.exit_code = r.exit_code;
    hc.signal = r.signal;
    hc.timed_out = r.timed_out;
    hc.stderr_text = r.stderr_text;
    const bool code_ok = std::find(s.codes.begin(), s.codes.end(), r.exit_code) != s.codes.end();
    std::string missing, present;
    for (const auto& m : s.mention) {
      if (r.stderr_text.find(m) == std::string::npos) missing = m;
    }
    for (const auto& m : s.not_mention) {
      if (r.stderr_text.find(m) != std::string::npos) present = m;
    }
    const bool crash_text = r.stderr_text.find("Sanitizer") != std::string::npos ||
                            r.stderr_text.find("terminate called") != std::string::npos;
    const std::string after = s.after && !r.timed_out ? s.after() : "";
    if (r.timed_out) {
      hc.why = "timed out (" + std::to_string(static_cast<int>(kTimeoutS)) + " s)";
    } else if (r.signal) {
      hc.why = "killed by signal " + std::to_string(r.signal);
    } else if (!code_ok) {
      hc.why = "exit code " + std::to_string(r.exit_code);
    } else if (!missing.empty()) {
      hc.why = "message does not mention '" + escape_control(missing) + "'";
    } else if (!present.empty()) {
      hc.why = "message mentions '" + escape_control(present) + "'";
    } else if (crash_text) {
      hc.why = "sanitizer report or uncaught exception";
    } else if (!after.empty()) {
      hc.why = after;
    }
    hc.pass = hc.why.empty();
    cases.push_back(std::move(hc));
  }
  return cases;
}

std::vector<FaultRow> hostile_rows(const std::string& cli, const std::string& scratch_dir) {
  const std::vector<HostileCase> cases = run_hostile_cases(cli, scratch_dir);
  struct Group {
    std::string row, id, title, injected, criterion;
  };
  const std::string as = std::to_string(kBombAddressSpace >> 20) + " MiB";
  const Group groups[] = {
      {"nesting", "hostile_nesting", "Hostile input: nesting and sizes",
       "a table header and a key of 24 000 dotted parts (the issue's SIGSEGV; 1 GB at 21 000), "
       "100 000 nested JSON arrays, an array-of-tables header of 40 parts, a --set key of "
       "24 000 parts, more than " +
           std::to_string(scenario::kMaxKeys) + " keys",
       "exit 2 before parsing, the line and the limit named (nesting <= " +
           std::to_string(scenario::kMaxNesting) +
           ", key path <= " + std::to_string(scenario::kMaxKeyPathBytes) +
           " bytes, keys <= " + std::to_string(scenario::kMaxKeys) +
           ", text <= " + std::to_string(scenario::kMaxTextBytes >> 20) +
           " MiB), nothing written, inside " + as + " of address space"},
      {"memory", "hostile_memory", "Hostile input: memory bombs that validate",
       "delay_model = exact with delay_s = 0.5 (and 1e300) on the VCM at 100 kHz; "
       "duration_periods = 1e12; 1e5 periods recorded undecimated; a sweep of 1e9 points and "
       "one of 1000 x 1000; 2000 harmonics; N = 2^40 with allow_undersampled_basis",
       "exit 2 from validate (or run, sweep) before the allocation, inside " + as +
           " of address space, the limit and the way around it in the message; within the "
           "limits (decimation 1000) the same run validates"},
      {"sweep", "hostile_sweep", "Hostile input: sweeps that lie",
       "the same key on two --vary axes (and in --vary and --set); N=10:11:3 (10, 11, 11) and "
       "KL=0.1:0.1:3; --jobs 0 and -3 (sweep, reproduce); --metric nope and a non-numeric "
       "--metric",
       "exit 2 before any run, the axis or option named as given, nothing written"},
      {"drops", "hostile_drops", "Hostile input: silent drops",
       "a sensor_dropout of 9223372036854775807 samples (and 1e6, longer than the run); --set "
       "with a newline or a carriage return; --only '' and a trailing comma (faults, "
       "reproduce)",
       "the dropout lasts to the end of the run with a warning (every later measurement "
       "flagged in summary.json); the rest exit 2 naming the problem, never running "
       "everything or a part silently"},
      {"messages", "hostile_messages", "Hostile input: values in messages",
       "N = 1099511627776, -3, 25.0 (--set and file); K = 1e308 and Lambda = 1e308; bode "
       "--plot and --out naming a folder; ESC sequences in a value, a file name, a TOML "
       "string and an argument",
       "the value quoted as written, a gain's problem blamed on its controller, a folder named "
       "as such (not \"Success\"), control characters escaped (\\x1b), never raw"},
  };
  std::vector<FaultRow> rows;
  for (const Group& g : groups) {
    FaultRow row;
    row.id = g.id;
    row.title = g.title;
    row.injected = g.injected;
    row.criterion = g.criterion;
    row.pd = "-";
    row.command = "ctest -R HostileInput (tests/faults/test_hostile_input.cpp)";
    int total = 0, ok = 0;
    std::string detail, failures;
    for (const HostileCase& hc : cases) {
      if (hc.row != g.row) continue;
      ++total;
      ok += hc.pass;
      // The message quoted: its first line naming a problem, shortened.
      std::string msg = hc.stderr_text;
      const std::size_t at = msg.find('\n');
      if (at != std::string::npos && msg.rfind("smlc ", 0) == 0 &&
          msg.find(", nothing written:") < at) {
        msg = msg.substr(at + 1);
      }
      msg = msg.substr(0, msg.find('\n'));
      if (msg.size() > 160) msg = msg.substr(0, 160) + "...";
      detail += (detail.empty() ? "" : "; ") + hc.id + " -> " +
                (hc.exit_code >= 0 ? "exit " + std::to_string(hc.exit_code) : hc.why) +
                (msg.empty() ? "" : " \"" + escape_control(msg) + "\"");
      if (!hc.pass) failures += (failures.empty() ? "" : "; ") + hc.id + ": " + hc.why;
    }
    if (total == 0) continue;
    row.pass = ok == total;
    row.smlc = std::to_string(ok) + " of " + std::to_string(total) + " cases as required" +
               (failures.empty() ? "" : " (failed: " + failures + ")");
    row.measured = detail;
    row.values = {{"cases", double(total)}, {"passed", double(ok)}};
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace smlc::faults
