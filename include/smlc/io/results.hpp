#pragma once
/// The results contract of DESIGN.md section 6: summary.json (schema_version 1),
/// timeseries.csv, psd.csv, a MATLAB .mat, and the plots, all written through
/// write_file_atomic (a failed run leaves no half-written file and never replaces a complete
/// one). A scenario::RunOutput converts to the analysis::RunResults they take (io depends on
/// no scenario header). Every output is a pure function of the run: the same scenario and seed give
/// the same bytes (no dates, no wall times, no paths but the configured ones). Real-time: no.
#include <filesystem>
#include <string>
#include <vector>

#include "smlc/analysis/run_results.hpp"

namespace smlc::io {

inline constexpr int kSchemaVersion = 1;

/// summary.json text (2-space indent, keys in contract order, numbers in shortest round-trip
/// form, NaN/inf as null).
[[nodiscard]] std::string summary_json(const analysis::RunResults& run);
/// One column of timeseries.csv (and of the .mat): its name and the recorded trace (shorter
/// than t_s when the controller diverged).
struct TimeseriesColumn {
  std::string name;  ///< e_<name>_um, u_<name>_a, w_<name>_a, s_<name>_um_per_s, y_<name>_um
  const std::vector<double>* data;
};
/// The columns after t_s, in file order (per controller, the recorded signals in
/// record.signals order; w for learning controllers only). Pointers into `run`.
[[nodiscard]] std::vector<TimeseriesColumn> timeseries_columns(const analysis::RunResults& run);
/// The summary.json of a scenario with [[runs]]: scenario, smlc_version, schema_version and
/// seed of the first run, then `runs`, each {name, overrides, folder, and the run's own
/// summary.json without its scenario, smlc_version and schema_version}. `run_summaries` are
/// the runs' summary_json() texts, in the order of `runs`.
[[nodiscard]] std::string runs_summary_json(const std::vector<analysis::RunSpec>& runs,
                                            const std::vector<std::string>& run_summaries);
/// timeseries.csv: t_s, then per controller e_<name>_um, u_<name>_a, w_<name>_a (learning), and
/// s_<name>_um_per_s, y_<name>_um when recorded; cells after a divergence are empty.
[[nodiscard]] std::string timeseries_csv(const analysis::RunResults& run);
/// psd.csv: f_hz, then psd_<name>_um2_per_hz per controller that has a spectrum.
[[nodiscard]] std::string psd_csv(const analysis::RunResults& run);
/// The .mat (MATLAB level 5, uncompressed, fixed header text) as bytes: the time series (NaN
/// after a divergence: a matrix has no empty cells), per controller its per-period RMS and
/// headline metrics as scalars, and summary_json as a string.
[[nodiscard]] std::string mat_bytes(const analysis::RunResults& run);
/// The same .mat written to `path` atomically, without holding its bytes in memory.
void write_mat_file(const analysis::RunResults& run, const std::filesystem::path& path);
/// The header text of every .mat smlc writes.
[[nodiscard]] std::string mat_header_text();

struct WriteOptions {
  bool plots = true;  ///< run scripts/plot_run.py (matplotlib) for the PNGs
};

/// Writes DIR/summary.json, timeseries.csv, psd.csv, <scenario>.mat and (plots) error.png,
/// period_rms.png, spectrum.png. Creates DIR. Throws std::runtime_error naming the file and why.
void write_results(const analysis::RunResults& run, const std::filesystem::path& dir,
                   const WriteOptions& options = {});

/// Shortest round-trip decimal text of a double ("nan"/"inf" never occur in CSV: callers skip).
[[nodiscard]] std::string shortest(double v);

}  // namespace smlc::io
