// The atomic writers of smlc/io/files.hpp: a result file is complete or absent. Written in
// pieces (AtomicFile, as timeseries.csv is) or through a named temporary file (as the .mat is,
// libmatio opening the file itself), the target appears only at commit; an exception on the way
// leaves the target as it was and no temporary file in the folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "smlc/io/files.hpp"

namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("smlc-atomic-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int entries(const fs::path& d) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
  return n;
}

TEST(AtomicFile, PiecesAppearTogetherAtCommit) {
  const fs::path d = fresh_dir("pieces");
  const fs::path target = d / "out.csv";
  {
    smlc::io::AtomicFile f(target);
    f.write("a,b\n");
    f.write("1,2\n");
    EXPECT_FALSE(fs::exists(target)) << "visible before commit";
    f.commit();
  }
  EXPECT_EQ(slurp(target), "a,b\n1,2\n");
  EXPECT_EQ(entries(d), 1) << "a temporary file was left";
  fs::remove_all(d);
}

TEST(AtomicFile, AnExceptionBeforeCommitLeavesTheOldFileAndNoTemporary) {
  const fs::path d = fresh_dir("abort");
  const fs::path target = d / "out.csv";
  smlc::io::write_file_atomic(target, "old\n");
  EXPECT_THROW(
      {
        smlc::io::AtomicFile f(target);
        f.write("new, half");
        throw std::runtime_error("the producer failed");
      },
      std::runtime_error);
  EXPECT_EQ(slurp(target), "old\n");
  EXPECT_EQ(entries(d), 1);
  fs::remove_all(d);
}

TEST(AtomicFile, ANamedTemporaryIsRenamedOrRemoved) {
  const fs::path d = fresh_dir("via");
  const fs::path target = d / "run.mat";
  std::string seen;
  smlc::io::write_file_atomic_via(target, [&](const std::string& tmp) {
    seen = tmp;
    std::ofstream(tmp, std::ios::binary) << "MATLAB bytes";
  });
  EXPECT_EQ(slurp(target), "MATLAB bytes");
  EXPECT_EQ(fs::path(seen).parent_path(), d) << "the temporary must be in the target's folder";
  EXPECT_FALSE(fs::exists(seen));
  EXPECT_THROW(smlc::io::write_file_atomic_via(target,
                                               [&](const std::string& tmp) {
                                                 std::ofstream(tmp) << "partial";
                                                 throw std::runtime_error("libmatio failed");
                                               }),
               std::runtime_error);
  EXPECT_EQ(slurp(target), "MATLAB bytes");
  EXPECT_EQ(entries(d), 1);
  fs::remove_all(d);
}

TEST(AtomicFile, AMissingFolderIsNamed) {
  const fs::path target = fs::temp_directory_path() / "smlc-no-such-folder-xyz" / "out.csv";
  try {
    smlc::io::AtomicFile f(target);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
}

}  // namespace
