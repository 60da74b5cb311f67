#!/bin/bash
# A triaxial test on a Slurm cluster (docs/PARALLEL.md, "On a cluster"): 2 nodes of 4 MPI ranks
# with 8 OpenMP threads each, a checkpoint every 30 minutes and at the SIGTERM Slurm sends 5
# minutes before the time limit. Submitted again, the job resumes from the checkpoint, on any
# number of nodes. Edit the scenario, the output folder and the sizes for your machine.
# Memory (docs/PARALLEL.md, "Memory"): a rank holds about 3.6 kB per sphere of its part, and
# about 1 kB more per sphere held while it writes its slice of a checkpoint (each rank writes its
# own, into $out/checkpoint.satdem-ckpt.slices-*: $out must be on a file system every node sees);
# with the default generator rank 0 also builds the sample (0.5 kB per sphere of the run; none
# with sample.generator = "cells" or a sample.file, read by slices), so its node needs the most; `satdem run` and `satdem resume` check every node before
# they start and refuse with the figures (add `#SBATCH --mem=...` as needed).
#SBATCH --job-name=satdem-triaxial
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --signal=TERM@300
set -u
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1} OMP_PLACES=cores OMP_PROC_BIND=close
scenario=${SCENARIO:-scenarios/triaxial.toml}
out=${OUT:-${SCRATCH:-$PWD}/satdem_triaxial}
if [ -f "$out/checkpoint.satdem-ckpt" ] && ! grep -q '"status": "completed"' "$out/summary.json" 2>/dev/null; then
  srun --cpu-bind=cores satdem resume "$out" --threads "$OMP_NUM_THREADS"
else
  srun --cpu-bind=cores satdem run "$scenario" --out "$out" --threads "$OMP_NUM_THREADS" \
       --checkpoint-every 1800s
fi
