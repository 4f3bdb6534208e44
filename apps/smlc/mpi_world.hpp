#pragma once
// The MPI world of `mpirun -np K smlc ...` (issue 15): started by main when the process was
// launched by an MPI launcher (Open MPI's mpirun, Slurm's srun) and the tool was built with
// SMLC_WITH_MPI; otherwise one process of rank 0. Only `smlc sweep` uses it.
#include <string>
#include <vector>

namespace smlc::cli {

class MpiWorld {
 public:
  /// Starts MPI when launched by an MPI launcher (and built with it). A launcher with more
  /// than one process and no MPI in the build: size() reports it, started() is false.
  MpiWorld(int* argc, char*** argv);
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  [[nodiscard]] bool started() const noexcept { return started_; }
  [[nodiscard]] int rank() const noexcept { return rank_; }
  [[nodiscard]] int size() const noexcept { return size_; }
  /// Processes the launcher says it started (1 when not launched by one).
  [[nodiscard]] int launched() const noexcept { return launched_; }

  /// Every rank's text, at rank 0 in rank order (empty elsewhere). Collective.
  [[nodiscard]] std::vector<std::string> gather(const std::string& mine) const;

  /// The world of this process (null before main made one).
  static const MpiWorld* current() noexcept;

 private:
  bool started_ = false;
  int rank_ = 0, size_ = 1, launched_ = 1;
};

}  // namespace smlc::cli
