#!/usr/bin/env bash
# Runs a tethermc campaign on a Slurm cluster: a job array of SHARDS tasks, task I running
# `tethermc run CAMPAIGN --shard I/SHARDS --resume`, and a merge job that starts when the whole
# array has ended (afterany: a shard whose cases partly errored exits 1 and the merge itself
# checks that every shard is complete).
#
#   scripts/slurm-campaign.sh CAMPAIGN.toml SHARDS [OUT_DIR]
#
# OUT_DIR (default reports/<campaign name>/ under the current directory) must be on a file
# system that every node sees; so must CAMPAIGN.toml and the tethermc binary. The Slurm job
# scripts and logs go to OUT_DIR/slurm/. Running the same command again after a timeout,
# a cancel or a node failure resumes: every shard keeps the cases it finished and runs the rest.
#
# Environment (all optional):
#   TETHERMC               tethermc binary [tethermc on PATH, else target/release/tethermc]
#   TETHERMC_CPUS          CPUs per shard task, and its --threads [2]
#   TETHERMC_TIME          time limit of each shard task, sbatch --time format [partition default]
#   TETHERMC_MERGE_TIME    time limit of the merge job [partition default]
#   TETHERMC_PARTITION     partition of both jobs [cluster default]
#   TETHERMC_MAX_PARALLEL  at most this many shard tasks at once (--array=0-(N-1)%K) [no limit]
#   TETHERMC_GRACE_S       seconds before the time limit at which a shard is sent SIGINT, so that
#                          it stops cleanly and keeps its finished cases [120]
#   TETHERMC_SBATCH_ARGS   extra sbatch arguments for both jobs, split on spaces
#                          (e.g. "--account=proj --qos=normal")
#   TETHERMC_DRY_RUN=1     write the job scripts and print the sbatch commands, submit nothing
#   TETHERMC_FORCE=1       submit even if jobs of the same OUT_DIR are still queued or running
set -euo pipefail

usage() {
    cat >&2 <<'EOF'
usage: scripts/slurm-campaign.sh CAMPAIGN.toml SHARDS [OUT_DIR]

Submits a Slurm job array of SHARDS tasks (task I runs shard I/SHARDS of the campaign into
OUT_DIR/shards/I-of-SHARDS/) and a job that merges them into OUT_DIR when the array has ended.
OUT_DIR defaults to reports/<campaign name>/. Rerun the same command to resume.

Environment: TETHERMC (binary), TETHERMC_CPUS [2], TETHERMC_TIME, TETHERMC_MERGE_TIME,
TETHERMC_PARTITION, TETHERMC_MAX_PARALLEL, TETHERMC_GRACE_S [120], TETHERMC_SBATCH_ARGS,
TETHERMC_DRY_RUN=1, TETHERMC_FORCE=1 (see the top of this script).
EOF
    exit 2
}

die() { echo "slurm-campaign: $*" >&2; exit 2; }

[[ $# -ge 2 && $# -le 3 ]] || usage
case "$1" in -h|--help) usage ;; esac

campaign_arg=$1
shards=$2
[[ -f $campaign_arg ]] || die "campaign file '$campaign_arg' not found"
[[ $shards =~ ^[1-9][0-9]*$ ]] || die "SHARDS must be a positive integer, not '$shards'"
campaign=$(realpath "$campaign_arg")

# The campaign's top-level `name = "..."` (before the first [table]), for the default OUT_DIR.
campaign_name() {
    awk '/^[[:space:]]*\[/ { exit }
         /^[[:space:]]*name[[:space:]]*=/ {
             if (match($0, /"[^"]*"/)) { print substr($0, RSTART + 1, RLENGTH - 2); exit }
         }' "$1"
}
if [[ $# -eq 3 ]]; then
    out=$3
else
    name=$(campaign_name "$campaign")
    [[ -n $name ]] || die "no name = \"...\" in $campaign_arg: give OUT_DIR"
    out=reports/$name
fi
out=$(realpath -m "$out")

# The binary, as an absolute path (the jobs may start in another directory).
script_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [[ -n ${TETHERMC:-} ]]; then
    bin=$TETHERMC
elif command -v tethermc >/dev/null; then
    bin=tethermc
else
    bin=$script_dir/../target/release/tethermc
fi
if [[ $bin != */* ]]; then
    bin=$(command -v "$bin") || die "'$bin' is not on PATH (set TETHERMC to the binary)"
fi
[[ -x $bin ]] || die "tethermc binary '$bin' not found or not executable (set TETHERMC, or cargo build --release)"
bin=$(realpath "$bin")

cpus=${TETHERMC_CPUS:-2}
grace=${TETHERMC_GRACE_S:-120}
[[ $cpus =~ ^[1-9][0-9]*$ ]] || die "TETHERMC_CPUS must be a positive integer, not '$cpus'"
[[ $grace =~ ^[0-9]+$ ]] || die "TETHERMC_GRACE_S must be a whole number of seconds, not '$grace'"
array="0-$((shards - 1))"
if [[ -n ${TETHERMC_MAX_PARALLEL:-} ]]; then
    [[ $TETHERMC_MAX_PARALLEL =~ ^[1-9][0-9]*$ ]] || die "TETHERMC_MAX_PARALLEL must be a positive integer"
    array+="%$TETHERMC_MAX_PARALLEL"
fi

common=()
[[ -n ${TETHERMC_PARTITION:-} ]] && common+=("--partition=$TETHERMC_PARTITION")
if [[ -n ${TETHERMC_SBATCH_ARGS:-} ]]; then
    read -r -a extra <<<"$TETHERMC_SBATCH_ARGS"
    common+=("${extra[@]}")
fi
shard_opts=(--cpus-per-task="$cpus")
[[ -n ${TETHERMC_TIME:-} ]] && shard_opts+=("--time=$TETHERMC_TIME")
[[ $grace -gt 0 ]] && shard_opts+=("--signal=B:INT@$grace")
merge_opts=(--cpus-per-task="$cpus")
[[ -n ${TETHERMC_MERGE_TIME:-} ]] && merge_opts+=("--time=$TETHERMC_MERGE_TIME")

dry=${TETHERMC_DRY_RUN:-0}
if [[ $dry != 1 ]]; then
    command -v sbatch >/dev/null || die "sbatch not found: is this a Slurm login node?"
fi

slurm_dir=$out/slurm
mkdir -p "$slurm_dir"
job=tethermc-$(basename "$out")

# The shard task. Exit 1 (some cases errored or timed out: they are rows of the table, the shard
# is complete) counts as success; 130 means it was interrupted (finished cases kept) and 2 bad
# input. tethermc stops cleanly on its first SIGINT or SIGTERM and at once on a second. The
# SIGINT that --signal=B:INT@GRACE sends to this shell alone before the time limit is passed on;
# SIGTERM (scancel, the time limit itself) already reaches every process of the job, so it is
# not passed on, only kept from ending this shell before tethermc has stopped.
shard_script=$slurm_dir/shard.sbatch
cat >"$shard_script" <<EOF
#!/usr/bin/env bash
# Written by scripts/slurm-campaign.sh: one shard of $campaign_arg.
set -uo pipefail
tethermc=$(printf %q "$bin")
campaign=$(printf %q "$campaign")
out=$(printf %q "$out")
shards=$shards
EOF
cat >>"$shard_script" <<'EOF'
shard="${SLURM_ARRAY_TASK_ID:?not a Slurm array task}/$shards"
threads="${SLURM_CPUS_PER_TASK:-1}"
echo "tethermc shard $shard on $(hostname) with $threads threads, started $(date -Is)"
# Job control on, so that the background tethermc does not start with SIGINT ignored.
set -m
"$tethermc" run "$campaign" --out "$out" --shard "$shard" --resume --quiet --threads "$threads" &
child=$!
caught=0
trap 'caught=1; kill -INT "$child" 2>/dev/null || true' INT
trap 'caught=1' TERM
rc=0
wait "$child" || rc=$?
# A wait cut short by a trapped signal returns 128+signal: wait again for the real status
# (127 or -1: an earlier wait had already collected it).
while [[ $caught -eq 1 ]]; do
    caught=0
    again=0
    wait "$child" 2>/dev/null || again=$?
    case $again in 127|-1) ;; *) rc=$again ;; esac
done
echo "tethermc shard $shard exited $rc at $(date -Is)"
case $rc in
    0) ;;
    1) echo "some cases did not run to their end (error, timeout or rejected: rows of the table); the shard is complete"; rc=0 ;;
    2) echo "bad input (campaign file, or a resume that does not match): see the message above" ;;
    3) echo "could not finish (disk full, directory not writable): finished cases are kept; rerun to resume" ;;
    4) echo "another process writes this shard's directory (see above): rerun when it has ended" ;;
    130) echo "interrupted: finished cases are kept; rerun scripts/slurm-campaign.sh to resume" ;;
esac
exit "$rc"
EOF

merge_script=$slurm_dir/merge.sbatch
cat >"$merge_script" <<EOF
#!/usr/bin/env bash
# Written by scripts/slurm-campaign.sh: merges the $shards shards of $campaign_arg.
set -uo pipefail
tethermc=$(printf %q "$bin")
out=$(printf %q "$out")
EOF
cat >>"$merge_script" <<'EOF'
threads="${SLURM_CPUS_PER_TASK:-1}"
echo "tethermc merge $out on $(hostname), started $(date -Is)"
rc=0
"$tethermc" merge "$out" --threads "$threads" || rc=$?
echo "tethermc merge exited $rc at $(date -Is)"
case $rc in
    0) ;;
    1) echo "merged; some cases did not run to their end (error, timeout or rejected: rows of the table)"; rc=0 ;;
    2) echo "shards missing or inconsistent (see above): rerun scripts/slurm-campaign.sh to resume them" ;;
    3) echo "could not finish writing the merged tables (disk full, directory not writable)" ;;
    4) echo "a shard or the directory is being written by another process (see above): merge when it has ended" ;;
esac
exit "$rc"
EOF
chmod +x "$shard_script" "$merge_script"

# The comment marks the jobs of this output directory (see the check below).
tag="tethermc:$out"
shard_cmd=(sbatch --parsable --job-name="$job" --comment="$tag" --array="$array" "${shard_opts[@]}"
    ${common[@]+"${common[@]}"} --output="$slurm_dir/shard-%A_%a.out" "$shard_script")
merge_cmd=(sbatch --parsable --job-name="$job-merge" --comment="$tag" "${merge_opts[@]}"
    ${common[@]+"${common[@]}"} --output="$slurm_dir/merge-%j.out")

if [[ $dry == 1 ]]; then
    echo "dry run; would submit:"
    printf ' %q' "${shard_cmd[@]}"; echo
    printf ' %q' "${merge_cmd[@]}" "--dependency=afterany:<array job id>" "$merge_script"; echo
    exit 0
fi

# Two submissions for one directory would run the same shards twice at once.
if [[ ${TETHERMC_FORCE:-0} != 1 ]]; then
    queued=$(squeue -h -u "$(id -un)" -o '%i|%k' 2>/dev/null | awk -F'|' -v t="$tag" '$2 == t { print $1 }' | sort -u | paste -sd, -) || true
    [[ -z $queued ]] || die "jobs $queued of $out are still queued or running: wait for them or scancel them (TETHERMC_FORCE=1 submits anyway)"
fi

array_id=$("${shard_cmd[@]}")
array_id=${array_id%%;*} # --parsable prints "id" or "id;cluster"
merge_id=$("${merge_cmd[@]}" --dependency="afterany:$array_id" "$merge_script")
merge_id=${merge_id%%;*}

cat <<EOF
campaign   $campaign
output     $out
shards     job $array_id: array $array, $cpus CPUs each -> $out/shards/I-of-$shards/
merge      job $merge_id: after all of $array_id -> $out/cases.parquet, summary.parquet, ...
logs       $slurm_dir/shard-${array_id}_I.out, $slurm_dir/merge-$merge_id.out

follow     squeue -j $array_id,$merge_id
           tail -f $slurm_dir/shard-${array_id}_*.out
when done  scontrol show job $merge_id | grep -E 'JobState|ExitCode'   (or sacct -j $array_id,$merge_id)
           $bin failures $out   (works on the shards too, before the merge)
cancel     scancel $array_id $merge_id
resume     rerun this command: finished cases are kept, only the missing ones run
EOF
