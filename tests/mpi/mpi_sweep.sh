#!/bin/sh
# smlc sweep under mpirun on loopback (issue 15): the table of `mpirun -np NP smlc sweep` has the
# bytes of the single process's; with NP = fail, rank 1 fails (SMLC_FAULT_RANK) and the table
# keeps rank 0's rows, marked partial, the failing rank named with its runs.
# Usage: mpi_sweep.sh SMLC MPIEXEC SCENARIO NP|fail
set -eu
smlc=$1
mpiexec=$2
scenario=$3
np=$4
dir=$(mktemp -d "${TMPDIR:-/tmp}/smlc_mpi_$$_XXXXXX")
trap 'rm -rf "$dir"' EXIT
cd "$dir"
# Loopback only, in a container: shared memory and self transports, no resource manager, more
# ranks than cores allowed; as root, Open MPI wants to be told.
export OMPI_MCA_btl=self,vader
export OMPI_MCA_btl_vader_single_copy_mechanism=none
export OMPI_MCA_rmaps_base_oversubscribe=1
root=""
if [ "$(id -u)" = 0 ]; then root=--allow-run-as-root; fi
# 6 seeds x 2 controllers, 3 periods each (the fewest with steady-state metrics): a short grid that still gives every rank a block.
args="sweep $scenario --vary seed=1:6 --set duration_periods=3 --set sensor.noise_std_um=0.05 --no-plot --jobs 1"
"$smlc" $args --out single > single.log 2>&1 || { cat single.log; exit 1; }
if [ "$np" = fail ]; then
  status=0
  SMLC_FAULT_RANK=1 "$mpiexec" $root --oversubscribe -x SMLC_FAULT_RANK -np 2 "$smlc" $args \
    --out mpi > mpi.log 2>&1 || status=$?
  cat mpi.log
  [ "$status" -ne 0 ] || { echo "FAIL: a failing rank must fail the run"; exit 1; }
  grep -q "rank 1 (runs 3 to 5): a failure injected by SMLC_FAULT_RANK=1" mpi.log ||
    { echo "FAIL: the failing rank and its runs are not reported"; exit 1; }
  # Rank 0's rows (runs 0 to 2) are the single process's first rows, then the partial line.
  head -n 4 single/sweep.csv > expected.csv
  echo "# partial: 3 of 6 runs finished (rank 1 (runs 3 to 5): a failure injected by SMLC_FAULT_RANK=1)" >> expected.csv
  cmp expected.csv mpi/sweep.csv || { echo "FAIL: rank 0's rows not kept as they are"; cat mpi/sweep.csv; exit 1; }
  echo "ok: rank 1's failure reported with its runs, rank 0's rows kept"
  exit 0
fi
"$mpiexec" $root --oversubscribe -np "$np" "$smlc" $args --out mpi > mpi.log 2>&1 ||
  { cat mpi.log; echo "FAIL: mpirun -np $np"; exit 1; }
cat mpi.log
cmp single/sweep.csv mpi/sweep.csv || { echo "FAIL: -np $np differs from one process"; exit 1; }
[ "$(ls mpi)" = "sweep.csv" ] || { echo "FAIL: unexpected files: $(ls mpi)"; exit 1; }
echo "ok: mpirun -np $np gives the single process's sweep.csv byte for byte"
