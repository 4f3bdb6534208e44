#include "smlc/io/table_file.hpp"

#include <matio.h>
#include <toml++/toml.h>

#include <charconv>
#include <memory>
#include <stdexcept>

#include "smlc/io/files.hpp"

namespace smlc::io {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& f, const std::string& why) {
  throw std::invalid_argument(f.string() + ": " + why);
}

std::vector<double> read_csv(const fs::path& file) {
  const std::string text = read_text_file(file);
  std::vector<double> out;
  std::size_t line = 1;
  std::size_t i = 0;
  while (i < text.size()) {
    const char ch = text[i];
    if (ch == '\n') {
      ++line;
      ++i;
      continue;
    }
    if (ch == ',' || ch == ' ' || ch == '\t' || ch == '\r') {
      ++i;
      continue;
    }
    if (ch == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    std::size_t end = i;
    while (end < text.size() && text[end] != ',' && text[end] != ' ' && text[end] != '\t' &&
           text[end] != '\r' && text[end] != '\n') {
      ++end;
    }
    const char* first = text.data() + i;
    const char* last = text.data() + end;
    if (*first == '+') ++first;  // from_chars takes no leading '+'
    double v = 0;
    const auto r = std::from_chars(first, last, v);
    if (r.ec != std::errc() || r.ptr != last) {
      fail(file, "line " + std::to_string(line) + ": \"" + text.substr(i, end - i) +
                     "\" is not a number (a CSV table holds numbers separated by commas or "
                     "line breaks)");
    }
    out.push_back(v);
    i = end;
  }
  return out;
}

std::vector<double> read_toml(const fs::path& file, const std::string& variable) {
  const std::string text = read_text_file(file);
  toml::table t;
  try {
    t = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    fail(file, std::string("not valid TOML: ") + std::string(e.description()));
  }
  const toml::node* n = t.get(variable);
  if (!n) fail(file, "has no key \"" + variable + "\" (runout.table_variable)");
  const toml::array* a = n->as_array();
  if (!a) fail(file, "\"" + variable + "\" must be an array of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node* x = a->get(i);
    if (const auto* f = x->as_floating_point()) {
      out.push_back(f->get());
    } else if (const auto* k = x->as_integer()) {
      out.push_back(static_cast<double>(k->get()));
    } else {
      fail(file, "\"" + variable + "\"[" + std::to_string(i) + "] is not a number");
    }
  }
  return out;
}

struct MatCloser {
  void operator()(mat_t* m) const noexcept { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};

std::vector<double> read_mat(const fs::path& file, const std::string& variable) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) fail(file, "no such file");
  std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(file.string().c_str(), MAT_ACC_RDONLY));
  if (!mat) fail(file, "is not a MATLAB .mat file libmatio can read");
  std::unique_ptr<matvar_t, VarFreer> var(Mat_VarRead(mat.get(), variable.c_str()));
  if (!var) {
    Mat_Rewind(mat.get());
    std::string names;
    while (matvar_t* info = Mat_VarReadNextInfo(mat.get())) {
      if (info->name) names += (names.empty() ? "" : ", ") + std::string(info->name);
      Mat_VarFree(info);
    }
    fail(file, "has no variable \"" + variable + "\" (runout.table_variable; it holds " +
                   (names.empty() ? std::string("no variables") : names) + ")");
  }
  if (var->class_type != MAT_C_DOUBLE || var->isComplex || var->rank != 2 || !var->data) {
    fail(file, "variable \"" + variable + "\" must be a real double vector");
  }
  const std::size_t rows = var->dims[0], cols = var->dims[1];
  if (rows != 1 && cols != 1) {
    fail(file, "variable \"" + variable + "\" is " + std::to_string(rows) + " x " +
                   std::to_string(cols) + ": must be a vector (1 x n or n x 1)");
  }
  const auto* d = static_cast<const double*>(var->data);
  return std::vector<double>(d, d + rows * cols);
}

}  // namespace

std::vector<double> read_number_table(const fs::path& file, const std::string& variable) {
  const std::string ext = file.extension().string();
  if (ext == ".csv") return read_csv(file);
  if (ext == ".toml") return read_toml(file, variable);
  if (ext == ".mat") return read_mat(file, variable);
  fail(file, "unknown table format \"" + ext + "\": must be .csv, .toml or .mat");
}

}  // namespace smlc::io
