// smlc validate FILE [--set k=v]... : every problem, or "ok" with the resolved configuration.
#include <iostream>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/scenario/keys.hpp"

namespace smlc::cli {

void add_validate_command(CLI::App& app) {
  struct Options {
    std::string file;
    std::vector<std::string> set;
    bool json = false;
    bool keys = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "validate",
      "Check a scenario (and each of its [[runs]]): prints every problem (file:line:column: key "
      "= value: rule) and exits 2, or prints \"ok\" and the resolved configuration (TOML, every "
      "key).\n"
      "Example: smlc validate scenarios/examples/vcm_60hz_pd_vs_smlc.toml --set "
      "controllers.smlc.N=4000");
  cmd->add_option("FILE", opt->file, "scenario file (TOML, or a summary.json)");
  cmd->add_option("--set", opt->set, "override a key: --set key=value (repeatable)");
  cmd->add_flag("--json", opt->json, "print the resolved configuration as JSON");
  cmd->add_flag("--keys", opt->keys,
                "print the key table (Markdown, as in docs/scenario.md) and exit");
  cmd->callback([opt] {
    if (opt->keys) {
      std::cout << scenario::key_table_markdown();
      return;
    }
    if (opt->file.empty()) throw CliExit(2, "smlc validate: FILE is required (or --keys)");
    const scenario::RunsLoadResult r = load_runs_or_exit("validate", opt->file, opt->set);
    // The file's own resolved configuration (its [[runs]] included, so it reruns as it is),
    // from the one reading of the file (a FIFO works).
    const scenario::Scenario& s = *r.file_scenario;
    if (!r.runs.empty()) {
      std::cout << "ok: " << r.runs.size() << " runs (";
      for (std::size_t i = 0; i < r.runs.size(); ++i) {
        std::cout << (i ? ", " : "") << r.runs[i].name;
      }
      std::cout << "), each valid\n";
    } else {
      std::cout << "ok\n";
    }
    std::cout << (opt->json ? scenario::to_json(s) + "\n" : scenario::to_toml(s));
  });
}

}  // namespace smlc::cli
