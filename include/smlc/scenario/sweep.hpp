#pragma once
/// A grid of runs of one scenario (`smlc sweep`): each varied key takes `count` values from
/// start to stop (linear or log), the grid is their Cartesian product (the first --vary varies
/// slowest), and run i gets the seed derive_seed(scenario seed, i), so the table does not depend
/// on the number of threads. Real-time: no.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "smlc/scenario/scenario.hpp"

namespace smlc::scenario {

struct SweepAxis {
  std::string text;  ///< as the user wrote it (for messages); "" when built in code
  std::string key;
  double start = 0, stop = 0;
  int count = 1;
  bool log = false;
  [[nodiscard]] std::vector<double> values() const;
};

/// Parses "key=start:stop:count[:log]"; throws std::invalid_argument naming the text and rule.
[[nodiscard]] SweepAxis parse_axis(const std::string& text);

/// The most grid points a sweep takes (each is validated and held in memory before any run).
inline constexpr int kMaxSweepPoints = 100'000;

/// The rules of a grid, checked before anything is allocated or run: every key on one axis
/// only and not also in `sets` (--set), the points of each axis distinct (an integer key
/// rounds its values), at most kMaxSweepPoints points. Throws std::invalid_argument naming the
/// axis, the rule and the way around it.
void check_axes(const std::vector<SweepAxis>& axes, const std::vector<std::string>& sets);

/// The metric columns of the table for the scenario's controllers ("<controller>.<metric>");
/// with numeric_only, without the status column (what `--metric` can plot).
[[nodiscard]] std::vector<std::string> metric_columns(const Scenario& s, bool numeric_only);

/// The table's header: index, seed, the axes' keys (a seed axis is the seed column itself, not a
/// second one), then `metrics` (metric_columns(s, false)).
[[nodiscard]] std::vector<std::string> sweep_header(const std::vector<SweepAxis>& axes,
                                                    const std::vector<std::string>& metrics);

struct SweepRow {
  std::int64_t index = 0;
  std::vector<double> values;  ///< one per axis but a seed axis (its value is `seed`)
  std::uint64_t seed = 0;
  std::vector<std::string> cells;  ///< headline metrics, CSV-ready ("" for null)
  std::string error;               ///< a run that could not be set up (invalid point)
};

struct SweepResult {
  std::vector<std::string> header;   ///< sweep_header()
  std::vector<SweepRow> rows;        ///< completed rows, in index order
  std::int64_t total = 0;            ///< points of the whole grid
  std::int64_t first = 0, last = 0;  ///< the block this rank ran: points first .. last - 1
  bool partial = false;              ///< stopped (SIGINT) before every run of the block finished
  double wall_s = 0;
  std::int64_t batched = 0;   ///< rows run on the batched engine
  std::int64_t single = 0;    ///< rows run on the single simulator
  std::string single_reason;  ///< why (the first such row's reason)
  int lane_groups = 0;        ///< lane groups the batched engine ran
};

/// Runs the grid on `jobs` threads (0 = all cores; negative: std::invalid_argument; never more
/// threads than points). check_axes() runs first. `stop` is polled between runs (SIGINT);
/// `progress(done, total)` is called after each run from the worker threads (serialised).
/// Every grid point is validated with the scenario's rules first: throws std::invalid_argument
/// listing the problems of the first point that has any. `text`: the file's text when already
/// read (the file is then not opened again: a FIFO is read once); else it is read once here.
/// The points the batched engine takes run in lane groups (scenario::run_scenarios), the
/// others, or all with batched = false, on the single simulator: the same rows either way.
/// rank / ranks (MPI, `mpirun -np ranks smlc sweep`): every point is loaded and validated, and
/// the static block total*rank/ranks .. total*(rank+1)/ranks - 1 of the grid is run; the
/// blocks' rows, concatenated in rank order, are the single process's rows.
[[nodiscard]] SweepResult run_sweep(
    const std::string& file, const std::vector<std::string>& sets,
    const std::vector<SweepAxis>& axes, int jobs, const std::atomic<bool>* stop = nullptr,
    const std::function<void(std::int64_t, std::int64_t)>& progress = {},
    std::shared_ptr<const std::string> text = nullptr, bool batched = true, int rank = 0,
    int ranks = 1);

/// The table as CSV; a partial table ends with a "# partial: N of M runs finished" line.
[[nodiscard]] std::string sweep_csv(const SweepResult& r);
/// The parts of sweep_csv(): the header line; the rows' lines; the partial line (why: what
/// stopped it, in parentheses).
[[nodiscard]] std::string sweep_header_csv(const SweepResult& r);
[[nodiscard]] std::string sweep_rows_csv(const SweepResult& r);
[[nodiscard]] std::string sweep_partial_line(std::int64_t finished, std::int64_t total,
                                             const std::string& why);

}  // namespace smlc::scenario
