#include "mpi_world.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef SMLC_WITH_MPI
#include <mpi.h>
#endif

namespace smlc::cli {
namespace {

const MpiWorld* g_world = nullptr;

// The process count an MPI launcher put in the environment (1: no launcher).
int launcher_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE", "SLURM_NTASKS"}) {
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n >= 1) return n;
    }
  }
  return 1;
}

bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"}) {
    if (std::getenv(name)) return true;
  }
  return false;
}

}  // namespace

MpiWorld::MpiWorld(int* argc, char*** argv) {
  g_world = this;
  launched_ = launched_by_mpi() ? launcher_size() : 1;
#ifdef SMLC_WITH_MPI
  if (launched_by_mpi()) {
    MPI_Init(argc, argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    started_ = true;
  }
#else
  (void)argc;
  (void)argv;
#endif
}

MpiWorld::~MpiWorld() {
#ifdef SMLC_WITH_MPI
  if (started_) MPI_Finalize();
#endif
  g_world = nullptr;
}

const MpiWorld* MpiWorld::current() noexcept { return g_world; }

std::vector<std::string> MpiWorld::gather(const std::string& mine) const {
  if (!started_ || size_ == 1) return {mine};
#ifdef SMLC_WITH_MPI
  if (mine.size() > static_cast<std::size_t>(2'000'000'000)) {
    throw std::runtime_error("a rank's rows exceed 2 GB: split the grid into several sweeps");
  }
  int len = static_cast<int>(mine.size());
  std::vector<int> lens(static_cast<std::size_t>(size_)), at(static_cast<std::size_t>(size_));
  MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank_ == 0) {
    long total = 0;
    for (int r = 0; r < size_; ++r) {
      at[static_cast<std::size_t>(r)] = static_cast<int>(total);
      total += lens[static_cast<std::size_t>(r)];
    }
    all.resize(static_cast<std::size_t>(total));
  }
  MPI_Gatherv(mine.data(), len, MPI_CHAR, all.data(), lens.data(), at.data(), MPI_CHAR, 0,
              MPI_COMM_WORLD);
  std::vector<std::string> out;
  if (rank_ != 0) return out;
  for (int r = 0; r < size_; ++r) {
    out.push_back(all.substr(static_cast<std::size_t>(at[static_cast<std::size_t>(r)]),
                             static_cast<std::size_t>(lens[static_cast<std::size_t>(r)])));
  }
  return out;
#else
  return {mine};
#endif
}

}  // namespace smlc::cli
