#pragma once
/// A vector of numbers from a file (a runout table, one value per sector): CSV, TOML or MATLAB
/// .mat, chosen by the extension. The three give the same doubles for the same decimal text
/// (CSV and TOML are parsed with correctly rounded conversions; a .mat holds the doubles).
/// Real-time: no.
#include <filesystem>
#include <string>
#include <vector>

namespace smlc::io {

/// .csv: numbers separated by commas, spaces or line breaks; lines starting with # are comments.
/// .toml: the array of numbers under the top-level key `variable`.
/// .mat: the real double vector (1 x n or n x 1) named `variable` (libmatio).
/// Throws std::invalid_argument with the file, the rule broken and, for a .mat without the
/// variable, the variables it holds.
[[nodiscard]] std::vector<double> read_number_table(const std::filesystem::path& file,
                                                    const std::string& variable);

}  // namespace smlc::io
