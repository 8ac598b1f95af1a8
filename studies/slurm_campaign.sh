#!/bin/bash
# A bipedmc campaign on a Slurm cluster: MPI ranks across nodes, OpenMP threads inside each.
# Submit from the project root after building (README), e.g.
#   sbatch studies/slurm_campaign.sh studies/paper.toml 1000000 paper_1e6.h5
# Rank 0 writes the one campaign file (serial HDF5) on a shared file system and hands out
# blocks of samples on request; the file equals a single-process run bit for bit.  If the job
# dies or hits its time limit, resubmit with RESUME=1: the finished samples are kept and the
# gaps are filled, with any number of ranks.
#SBATCH --job-name=bipedmc
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1        # one rank per node ...
#SBATCH --cpus-per-task=32         # ... with one OpenMP thread per core
#SBATCH --time=02:00:00
#SBATCH --output=bipedmc-%j.log
set -euo pipefail
study=${1:?study file}
samples=${2:?number of samples}
out=${3:?campaign file on a shared file system}
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close OMP_PLACES=cores
mode=--force
if [ "${RESUME:-0}" = 1 ]; then mode=--resume; fi
# srun starts the ranks (Open MPI built with Slurm/PMIx support); mpirun works as well.
srun --cpu-bind=cores build/bipedmc campaign "$study" --samples "$samples" \
  --threads "$OMP_NUM_THREADS" --out "$out" "$mode"
build/bipedmc report "$out" --threads "$OMP_NUM_THREADS"
