#!/bin/bash
# Sweep `rtdc-20um`: 150 points, one array task each (docs/sweeps.md).
# Submit with: sbatch /tmp/slurm-full/runs/sweep.sbatch
#SBATCH --job-name=rtdc-20um
#SBATCH --array=0-149
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --output=/tmp/slurm-full/runs/logs/task-%A_%a.out
#SBATCH --error=/tmp/slurm-full/runs/logs/task-%A_%a.out
set -euo pipefail
export RAYON_NUM_THREADS="${RAYON_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}"
exec /work/main/target/release/capsule-constriction sweep-task /tmp/slurm-full/runs/sweep.json "$SLURM_ARRAY_TASK_ID"
