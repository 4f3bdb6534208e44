#pragma once
/// Reading numeric matrices from a MATLAB .mat file (libmatio: level 5 and, when libmatio was
/// built with HDF5, 7.3), for scenario inputs such as a controller's A, B, C, D or num, den.
/// Real-time: no.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "smlc/lti/lti.hpp"

namespace smlc::io {

/// The variables of a .mat file by name, in the file's order. Throws std::invalid_argument
/// naming the file when it cannot be opened as a .mat.
[[nodiscard]] std::vector<std::string> mat_variable_names(const std::filesystem::path& file);

/// The real double 2-D variable `name` (column-major in the file, returned as a Matrix).
/// nullopt when the file has no variable of that name; throws std::invalid_argument naming
/// the file and the variable when the file cannot be read or the variable is not a real
/// double matrix (complex, sparse, struct, cell, char, integer class, more than 2 dimensions).
[[nodiscard]] std::optional<Matrix> read_mat_matrix(const std::filesystem::path& file,
                                                    const std::string& name);

}  // namespace smlc::io
