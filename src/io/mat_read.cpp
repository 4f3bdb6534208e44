// Reading numeric matrices from a .mat file with libmatio.
#include "smlc/io/mat_read.hpp"

#include <matio.h>

#include <cstring>
#include <memory>
#include <stdexcept>

namespace smlc::io {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const noexcept { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

MatPtr open_mat(const std::filesystem::path& file) {
  MatPtr m(Mat_Open(file.c_str(), MAT_ACC_RDONLY));
  if (!m) {
    throw std::invalid_argument("\"" + file.string() +
                                "\": cannot be opened as a MATLAB .mat file (libmatio)");
  }
  return m;
}

}  // namespace

std::vector<std::string> mat_variable_names(const std::filesystem::path& file) {
  MatPtr m = open_mat(file);
  std::vector<std::string> names;
  while (VarPtr v{Mat_VarReadNextInfo(m.get())}) {
    if (v->name) names.emplace_back(v->name);
  }
  return names;
}

std::optional<Matrix> read_mat_matrix(const std::filesystem::path& file, const std::string& name) {
  MatPtr m = open_mat(file);
  VarPtr info{Mat_VarReadInfo(m.get(), name.c_str())};
  if (!info) return std::nullopt;
  const std::string what = "\"" + file.string() + "\": variable " + name;
  if (info->class_type != MAT_C_DOUBLE || info->isComplex || info->rank != 2) {
    throw std::invalid_argument(what +
                                ": must be a real double matrix (2-D, not complex, sparse, "
                                "struct, cell, char or an integer class)");
  }
  VarPtr v{Mat_VarRead(m.get(), name.c_str())};
  if (!v || !v->data || v->data_type != MAT_T_DOUBLE) {
    if (v && v->dims[0] * v->dims[1] == 0) {
      return Matrix(static_cast<Eigen::Index>(v->dims[0]), static_cast<Eigen::Index>(v->dims[1]));
    }
    throw std::invalid_argument(what + ": cannot be read as doubles");
  }
  const auto rows = static_cast<Eigen::Index>(v->dims[0]);
  const auto cols = static_cast<Eigen::Index>(v->dims[1]);
  Matrix out(rows, cols);
  std::memcpy(out.data(), v->data, sizeof(double) * static_cast<std::size_t>(rows * cols));
  return out;  // Eigen's default storage is column-major, as MATLAB's
}

}  // namespace smlc::io
