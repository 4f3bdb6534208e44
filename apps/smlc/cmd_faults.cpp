// smlc faults [--only ID,...] [--markdown FILE] [--long-run-samples N] : the fault cases and
// bad-input checks of issue 7, printed as a table, optionally written as docs/robustness.md.
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "smlc/faults/faults.hpp"
#include "smlc/io/files.hpp"

namespace smlc::cli {

void add_faults_command(CLI::App& app) {
  struct Options {
    std::vector<std::string> only;
    std::string markdown;
    double long_run_samples = 1e9;
    bool no_cli = false;
    bool all = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "faults",
      "Run the fault cases (sensor dropout, glitch, saturation, period mismatch and drift, "
      "disturbance change, plant variation, restored state, long run) and the bad-input checks "
      "(fuzz corpus replay, command-line cases), PD and SMLC side by side; exits 1 when a row "
      "fails.\n"
      "Example: smlc faults --only dropout_10,glitch\n"
      "         smlc faults --all --markdown docs/robustness.md   (every row, ~4 min)\n"
      "         smlc faults --only long_run                    (1e9 samples, a few minutes)");
  auto* only_opt =
      cmd->add_option("--only", opt->only, "comma-separated ids (prefixes) of the cases to run");
  cmd->add_option("--markdown", opt->markdown, "write the table as Markdown to this file");
  cmd->add_option("--long-run-samples", opt->long_run_samples,
                  "samples of the long run (default 1e9 = 1e4 s at 100 kHz)")
      ->check(CLI::Range(1e3, 1e12));
  cmd->add_flag("--no-cli", opt->no_cli, "skip the command-line robustness rows");
  cmd->add_flag("--all", opt->all, "every case, the long run included (docs/robustness.md)");
  cmd->callback([opt, only_opt] {
    faults::FaultOptions fo;
    fo.long_run_samples = static_cast<std::int64_t>(opt->long_run_samples);
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!opt->no_cli && !ec) fo.cli_path = self.string();
    fo.source_dir = SMLC_SOURCE_DIR;
    if (!opt->markdown.empty()) {
      // Fail before the runs, not after, when the folder of the table cannot take it.
      const auto parent = std::filesystem::absolute(opt->markdown).parent_path();
      if (!std::filesystem::is_directory(parent, ec)) {
        throw CliExit(2, "smlc faults: --markdown " + opt->markdown + ": folder " +
                             parent.string() + " does not exist");
      }
    }
    // Split here, not by CLI11 (which drops empty items): an empty --only, or an empty id in
    // it, selects nothing and is refused, never taken as "everything".
    std::vector<std::string> ids;
    for (const std::string& list : opt->only) {
      std::size_t start = 0;
      while (true) {
        const auto comma = list.find(',', start);
        ids.push_back(list.substr(start, comma == std::string::npos ? comma : comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    }
    if (only_opt->count() > 0 && std::find(ids.begin(), ids.end(), "") != ids.end()) {
      throw CliExit(2,
                    "smlc faults: --only: an empty case id (give ids separated by commas, "
                    "for example --only dropout_10,glitch; without --only every case runs)");
    }
    opt->only = ids;
    if (opt->all) {
      opt->only.clear();
      for (const faults::FaultCase& c : faults::fault_cases()) opt->only.push_back(c.id);
    }
    const std::vector<faults::FaultRow> rows = faults::run_faults(opt->only, fo);
    int failed = 0;
    for (const faults::FaultRow& r : rows) {
      failed += !r.pass;
      std::cout << (r.pass ? "pass  " : "FAIL  ") << r.id << ": " << r.title << "\n"
                << "      injected:  " << r.injected << "\n"
                << "      PD:        " << r.pd << "\n"
                << "      SMLC:      " << r.smlc << "\n"
                << "      criterion: " << r.criterion << "\n"
                << "      measured:  " << r.measured << "\n";
    }
    if (!opt->markdown.empty()) {
      std::string by = "smlc faults --markdown " + opt->markdown;
      if (opt->all) {
        by = "smlc faults --all --markdown " + opt->markdown;
      } else if (!opt->only.empty()) {
        by = "smlc faults --only ";
        for (std::size_t i = 0; i < opt->only.size(); ++i) by += (i ? "," : "") + opt->only[i];
        by += " --markdown " + opt->markdown;
      }
      io::write_file_atomic(opt->markdown, faults::robustness_markdown(rows, by));
      std::cout << "wrote " << opt->markdown << "\n";
    }
    std::cout << (rows.size() - failed) << " of " << rows.size() << " rows pass\n";
    if (failed > 0) throw CliExit(1, "smlc faults: " + std::to_string(failed) + " rows failed");
  });
}

}  // namespace smlc::cli
