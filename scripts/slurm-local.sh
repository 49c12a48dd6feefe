#!/usr/bin/env bash
# A single-node Slurm on this machine, and a tiny sweep through it (docs/sweeps.md, "Slurm").
#
# Installs Debian's Slurm and MUNGE (`apt-get install slurm-wlm munge`, Debian 12: Slurm 22.05)
# if `sbatch` is missing, writes a minimal slurm.conf for this one host (no cgroups:
# proctrack/linuxproc, task/none, no accounting), starts munged, slurmctld and slurmd, runs a
# three-point unbounded-shear sweep (p = 4, t_end = 0.5: well under a second per point) with
# `sweep --emit slurm` and `sbatch --wait`, merges it with `collect` and checks that the CSV has
# one finished row per point; then a 2 x 2 lookup table (duct holds at p = 4) the same way with
# `lut --emit slurm`, `sbatch --wait` and `lut --table-only`, checking the table and its dclab
# export. Stops the daemons it started unless KEEP_SLURM=1.
#
# Needs root (package install, daemons). Usage:
#   scripts/slurm-local.sh                 # builds the driver with `cargo build --profile ci`
#   CAPSULE_BIN=/path/to/capsule-constriction scripts/slurm-local.sh
# Environment: WORK (scratch directory, default a new one under /tmp), KEEP_SLURM=1.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)

say() { printf '== %s\n' "$*"; }
die() { printf 'slurm-local: %s\n' "$*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || die "needs root (apt-get, munged, slurmd)"

# ---- packages
if ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends slurm-wlm munge
fi
say "$(dpkg-query -W -f '${Package} ${Version}' slurm-wlm), $(dpkg-query -W -f '${Package} ${Version}' munge)"

# ---- driver binary
BIN=${CAPSULE_BIN:-}
if [ -z "$BIN" ]; then
    say "building capsule-constriction (profile ci)"
    cargo build -q --profile ci -p capsule-constriction
    BIN="$REPO/target/ci/capsule-constriction"
fi
[ -x "$BIN" ] || die "no executable at $BIN"

WORK=${WORK:-$(mktemp -d /tmp/slurm-local.XXXXXX)}
mkdir -p "$WORK"
STATE="$WORK/slurm"
mkdir -p "$STATE/ctld" "$STATE/d" "$STATE/log"

# ---- MUNGE (authentication between the Slurm daemons and the commands)
STARTED_MUNGE=0
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    if [ ! -s /etc/munge/munge.key ]; then
        say "creating the MUNGE key"
        mungekey --create --keyfile=/etc/munge/munge.key
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    say "starting munged"
    runuser -u munge -- /usr/sbin/munged
    STARTED_MUNGE=1
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
        sleep 0.1
    done
fi
munge -n | unmunge >/dev/null || die "munged does not answer"

# ---- slurm.conf for this host
HOST=$(hostname -s)
CPUS=$(nproc)
CONF=/etc/slurm/slurm.conf
if [ -e "$CONF" ] && ! grep -q '^# written by scripts/slurm-local.sh' "$CONF"; then
    die "$CONF exists and was not written by this script: not touching it"
fi
say "writing $CONF for node $HOST ($CPUS CPUs)"
cat > "$CONF" <<EOF
# written by scripts/slurm-local.sh: one node, no cgroups, no accounting
ClusterName=local
SlurmctldHost=$HOST
SlurmUser=root
AuthType=auth/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SchedulerType=sched/backfill
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/d
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
NodeName=$HOST CPUs=$CPUS State=UNKNOWN
PartitionName=local Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF

cleanup() {
    if [ "${KEEP_SLURM:-0}" = 1 ]; then
        say "leaving the daemons running (KEEP_SLURM=1)"
        return
    fi
    local pids=()
    for f in "$STATE/slurmd.pid" "$STATE/slurmctld.pid"; do
        [ -s "$f" ] && pids+=("$(cat "$f")")
    done
    if [ "$STARTED_MUNGE" = 1 ] && [ -s /run/munge/munged.pid ]; then
        pids+=("$(cat /run/munge/munged.pid)")
    fi
    [ ${#pids[@]} -gt 0 ] || return 0
    say "stopping the daemons this script started (pids ${pids[*]})"
    kill "${pids[@]}" 2>/dev/null || true
    # Wait (up to 10 s) until they are gone, so a following run starts from a clean state.
    for _ in $(seq 100); do
        alive=0
        for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        [ "$alive" = 0 ] && break
        sleep 0.1
    done
}
trap cleanup EXIT

say "starting slurmctld and slurmd"
slurmctld -i
slurmd
for _ in $(seq 100); do
    state=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
    case "$state" in idle*|mixed*|allocated*) break ;; esac
    sleep 0.2
done
sinfo
case "$(sinfo -h -n "$HOST" -o %T)" in
    idle*|mixed*|allocated*) ;;
    *) tail -n 20 "$STATE/log/slurmctld.log" "$STATE/log/slurmd.log" >&2; die "node $HOST is not up" ;;
esac

# ---- a tiny sweep through sbatch
SWEEP="$WORK/tiny-slurm.toml"
cat > "$SWEEP" <<'EOF'
# Three points of unbounded shear, p = 4, to t = 0.5: a fraction of a second each.
name = "tiny-slurm"
scene = "shear"

[set]
resolution.sh_degree = 4
protocol.t_end = 0.5
output.dt = 0.1
output.plots = false

[vary]
flow.ca = [0.05, 0.1, 0.2]
EOF
OUT="$WORK/sweep"
say "capsule-constriction sweep $SWEEP --out $OUT --emit slurm --cpus-per-task 1 --time 5"
"$BIN" sweep "$SWEEP" --out "$OUT" --emit slurm --cpus-per-task 1 --time 5
say "sbatch --wait $OUT/sweep.sbatch"
sbatch --wait "$OUT/sweep.sbatch"
say "task logs"
for f in "$OUT"/logs/*.out; do echo "--- $f"; cat "$f"; done
say "capsule-constriction collect $OUT -o $OUT/summaries.csv"
"$BIN" collect "$OUT" -o "$OUT/summaries.csv"
cut -d, -f1-4 "$OUT/summaries.csv"

# ---- checks: a header and three rows, each with status `done` and a finished summary
rows=$(($(wc -l < "$OUT/summaries.csv") - 1))
[ "$rows" = 3 ] || die "expected 3 rows in summaries.csv, got $rows"
done_rows=$(awk -F, 'NR > 1 && $3 == "done"' "$OUT/summaries.csv" | wc -l)
[ "$done_rows" = 3 ] || die "expected 3 rows with status done, got $done_rows"
grep -c '"status": "done"' "$OUT/sweep.json" | grep -qx 3 || die "sweep.json does not record 3 done points"
say "OK: 3 points ran as Slurm array tasks; summaries.csv has 3 finished rows ($OUT)"

# ---- a tiny lookup table through sbatch (docs/lut.md): 2 x 2 duct holds, p = 4, cut at t = 0.3
LUT="$WORK/tiny-lut.toml"
cat > "$LUT" <<'EOF'
# Four duct steady states, p = 4, holds cut at t = 0.3: a few seconds each.
name = "tiny-lut-slurm"
scene = "duct"
fidelity = "draft"

[axes]
a_over_w = [0.25, 0.3]
ca = [0.1, 0.3]

[set]
resolution.sh_degree = 4
protocol.hold_max_time = 0.3
output.plots = false
output.vtk_every = 0

[dclab]
channel_width_um = 20
flow_rate_uls = 0.04
viscosity_mpas = 15
thickness_um = 1
EOF
LOUT="$WORK/lut"
say "capsule-constriction lut $LUT --out $LOUT --emit slurm --cpus-per-task 1 --time 10"
"$BIN" lut "$LUT" --out "$LOUT" --emit slurm --cpus-per-task 1 --time 10
[ -s "$LOUT/runs/sweep.sbatch" ] || die "no job script at $LOUT/runs/sweep.sbatch"
say "sbatch --wait $LOUT/runs/sweep.sbatch"
sbatch --wait "$LOUT/runs/sweep.sbatch"
say "capsule-constriction lut $LUT --out $LOUT --table-only"
"$BIN" lut "$LUT" --out "$LOUT" --table-only
rows=$(($(wc -l < "$LOUT/table.csv") - 1))
[ "$rows" = 4 ] || die "expected 4 rows in table.csv, got $rows"
[ -s "$LOUT/dclab_lut.txt" ] || die "no dclab export"
grep -c '"status": "done"' "$LOUT/runs/sweep.json" | grep -qx 4 || die "the table's sweep.json does not record 4 done points"
say "OK: the table's 4 runs ran as Slurm array tasks; table.csv has 4 rows, dclab_lut.txt written ($LOUT)"
