#!/usr/bin/env bash
# Tries the Slurm scripts on this one Debian machine: installs Slurm and MUNGE from Debian's
# packages, runs a single-node cluster on localhost, submits a scene's weights, shards and
# their merge through submit.sh, runs the same scene as one `dropcast run`, and checks that the
# merge wrote the same outputs: every file byte-identical, summary.json equal once its
# timing fields (wall_time_s, droplets_per_s, threads) are left out. Exits 1 on a mismatch.
#
#   sudo scripts/slurm/try-on-one-node.sh [SCENE [DROPLETS [N]]]
#   defaults: scenes/flat-plate-500mm.toml, 400000 droplets, 4 shards
#
# Environment: DROPCAST (default: the release build, target/release/dropcast or under
# CARGO_TARGET_DIR; build it first with `cargo build --release`), DROPCAST_TRY_OUT (the
# output root, default /tmp/dropcast-slurm-try), DROPCAST_TRY_TIMEOUT (seconds to wait for
# the jobs, default 900).
#
# Safe to re-run: packages are installed once, the slurm.conf it wrote is rewritten only when
# it would change (a slurm.conf it did not write is refused, never replaced), daemons that
# already answer are kept, and the outputs are dropcast output folders, replaced whole.
# The daemons stay up afterwards; stop them with
#   kill "$(cat /run/slurmd.pid)" "$(cat /run/slurmctld.pid)"
#
# What a container lacks, and what this does about it (tried on Debian 12 in a VM whose
# PID 1 is no init system, as in a container):
# - no systemd: the packages install but do not start their services (invoke-rc.d finds no
#   runlevel, and policy-rc.d refuses), so munged, slurmctld and slurmd are started here
#   directly, each writing its pid file, and checked and stopped by those pids;
# - /run/munge, which systemd's tmpfiles would make, is missing: made here for munged;
# - cgroups, missing or read-only in many containers: ProctrackType=proctrack/linuxproc
#   tracks a job's processes by their parent pids and TaskPlugin=task/none binds nothing,
#   so slurmd needs no cgroup at all (that machine had cgroup v1 mounted; none was used);
# - no slurmdbd, so no sacct: job states are read with scontrol, which keeps finished
#   jobs for MinJobAge.
# The daemons log PMIx errors at start ("can not load PMIx library"): harmless, the jobs
# use no MPI (MpiDefault=none).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
scene=$(realpath -e "${1:-$repo/scenes/flat-plate-500mm.toml}")
droplets=${2:-400000}
shards=${3:-4}
out=${DROPCAST_TRY_OUT:-/tmp/dropcast-slurm-try}
timeout=${DROPCAST_TRY_TIMEOUT:-900}
dropcast=$(realpath -m "${DROPCAST:-${CARGO_TARGET_DIR:-$repo/target}/release/dropcast}")
conf=/etc/slurm/slurm.conf
mark="# Written by dropcast's scripts/slurm/try-on-one-node.sh: a one-node cluster on localhost."

say() { echo "== $*"; }
die() {
    echo "try-on-one-node.sh: $*" >&2
    exit 2
}
# Whether the process of a pid file is alive.
alive() { [[ -s $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }
# Waits up to $1 seconds for the command after it to succeed.
wait_for() {
    local seconds=$1
    shift
    for ((t = 0; t < seconds * 2; t++)); do
        "$@" >/dev/null 2>&1 && return 0
        sleep 0.5
    done
    return 1
}

((EUID == 0)) || die "run as root: it installs packages and starts daemons"
[[ -x $dropcast ]] || die "no dropcast binary at $dropcast: run cargo build --release, or set DROPCAST"

# -- Packages --------------------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
    ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge
fi

# -- MUNGE: Slurm's daemons and commands authenticate each other with it ---------------------
if [[ ! -s /etc/munge/munge.key ]]; then
    # The package makes the key; this is for an install that did not.
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
fi
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "starting munged"
    install -d -o munge -g munge -m 0755 /run/munge
    runuser -u munge -- /usr/sbin/munged
    wait_for 10 sh -c 'munge -n | unmunge' || die "munged did not start: see /var/log/munge/munged.log"
fi

# -- slurm.conf for this node ----------------------------------------------------------
# slurmd -C reads the node's real CPUs, sockets, cores and memory; its first line is the
# node's definition as slurm.conf wants it.
node=$(slurmd -C | head -1)
name=$(sed -n 's/^NodeName=\([^ ]*\).*/\1/p' <<<"$node")
[[ -n $name ]] || die "slurmd -C printed no node: $node"
new=$(
    cat <<EOF
$mark
# Slurm's daemons listen on 127.0.0.1 only.
ClusterName=dropcast-try
SlurmctldHost=$name(127.0.0.1)
SlurmUser=slurm
AuthType=auth/munge
MpiDefault=none
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
# No cgroups in a container: track processes by parent pid, bind no CPUs.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
# No mail from here (the default MailProg is not installed).
MailProg=/bin/true
# CPUs as the consumable: two one-CPU shards run at once on two CPUs.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
# A node that was down (a daemon killed, the machine restarted) comes back by itself.
ReturnToService=2
# Finished jobs stay visible to scontrol for an hour: there is no accounting for sacct.
MinJobAge=3600
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=try Nodes=$name Default=YES MaxTime=INFINITE State=UP
EOF
)
changed=false
if [[ -e $conf ]] && ! grep -qxF "$mark" "$conf"; then
    die "$conf exists and was not written by this script: this machine has a Slurm of its own"
fi
if [[ ! -e $conf ]] || [[ $(cat "$conf") != "$new" ]]; then
    say "writing $conf for node $name"
    mkdir -p /etc/slurm
    printf '%s\n' "$new" >"$conf"
    changed=true
fi
install -d -o slurm -g slurm /var/spool/slurmctld /var/log/slurm
install -d /var/spool/slurmd

# -- Daemons ---------------------------------------------------------------------------
# Started directly (no systemd); a running one is kept, or restarted to read a new config.
for daemon in slurmctld slurmd; do
    pidfile=/run/$daemon.pid
    if $changed && alive "$pidfile"; then
        say "restarting $daemon for the new slurm.conf"
        pid=$(cat "$pidfile")
        kill "$pid"
        wait_for 30 sh -c "! kill -0 $pid" || die "$daemon (pid $pid) did not stop"
    fi
    if ! alive "$pidfile"; then
        say "starting $daemon"
        "/usr/sbin/$daemon"
    fi
done
wait_for 30 scontrol ping || die "slurmctld does not answer: see /var/log/slurm/slurmctld.log"
# A node left down or drained by an earlier try is resumed; then it must be idle.
state() { sinfo -h -n "$name" -o %t 2>/dev/null; }
if [[ $(state) =~ ^(down|drain|drng|fail) ]]; then
    scontrol update NodeName="$name" State=RESUME
fi
wait_for 60 sh -c "sinfo -h -n '$name' -o %t | grep -qE '^(idle|mix|alloc)'" ||
    die "node $name is $(state): see /var/log/slurm/slurmd.log"
say "slurm is up: $(sinfo -h -o '%P %D node %c CPUs %m MB %t')"

# -- The weights, the shards and their merge, through submit.sh ----------------------------
mkdir -p "$out"
submitted=$(DROPCAST=$dropcast "$repo/scripts/slurm/submit.sh" "$scene" "$out" "$shards" \
    --droplets "$droplets")
echo "$submitted"
weights=$(awk '$1 == "weights:" { print $3 }' <<<"$submitted")
array=$(awk '$1 == "shards:" { print $3 }' <<<"$submitted")
merge=$(awk '$1 == "merge:" { print $3 }' <<<"$submitted")
[[ -n $weights && -n $array && -n $merge ]] || die "submit.sh printed no job ids"

say "waiting for jobs $weights, $array and $merge"
for ((t = 0; ; t++)); do
    # squeue lists pending and running jobs (every array task); finished ones drop out.
    [[ -z $(squeue -h -j "$weights,$array,$merge" -o %i 2>/dev/null) ]] && break
    ((t < timeout)) || die "the jobs did not finish in $timeout s: squeue -j $weights,$array,$merge"
    sleep 1
done
# The jobs' end states, one line per array task; a merge cancelled by a failed shard shows.
states=$(scontrol -o show job "$array" | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)
merge_state=$(scontrol -o show job "$merge" | grep -oE '(JobState|ExitCode)=[^ ]*' | xargs)
echo "weights: $(scontrol -o show job "$weights" | grep -oE '(JobState|ExitCode)=[^ ]*' | xargs)"
echo "shards: $(xargs <<<"$states")"
echo "merge:  $merge_state"
if [[ $merge_state != "JobState=COMPLETED ExitCode=0:0" ]]; then
    tail -n 20 "$out"/logs/*.out >&2 || true
    echo "FAIL: the merge job did not complete" >&2
    exit 1
fi

# -- The same run in one piece --------------------------------------------------------------
say "single run: dropcast run $(basename "$scene") --droplets $droplets on $(nproc) threads"
start=$(date +%s.%N)
RAYON_NUM_THREADS=$(nproc) "$dropcast" run "$scene" --out "$out/single" --droplets "$droplets"
end=$(date +%s.%N)

# -- Times and the check ----------------------------------------------------------------
python3 - "$out" "$shards" "$start" "$end" <<'EOF'
import json, pathlib, re, sys

out, shards = pathlib.Path(sys.argv[1]), int(sys.argv[2])
single_process_s = float(sys.argv[4]) - float(sys.argv[3])
timing = ("wall_time_s", "droplets_per_s", "threads")

print("times:")
w = json.loads((out / "weights" / "weights.json").read_text())
print(f"  weights: {w['wall_time_s']:.3f} s on {w['threads']} thread(s) (weights.json wall_time_s)")
for i in range(shards):
    m = json.loads((out / "shards" / f"shard-{i}" / "shard.json").read_text())
    print(f"  shard {i}: {m['droplets_flown']} droplets in {m['wall_time_s']:.3f} s "
          f"on {m['threads']} thread(s) (shard.json wall_time_s), weights read: {m['weights_read']}")
log = (out / "logs" / "merge.out").read_text()
found = re.search(r"dropcast merge: ([0-9.]+) s wall", log)
print(f"  merge:   {found.group(1) if found else '?'} s (the whole merge process)")
single = json.loads((out / "single" / "summary.json").read_text())
print(f"  single:  {single['wall_time_s']:.3f} s on {single['threads']} threads "
      f"(summary.json wall_time_s), {single_process_s:.3f} s the whole process")

def files(d):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.is_file())

merged_dir, single_dir = out / "merged", out / "single"
names = files(merged_dir)
problems = [f"shard {i} drew the droplets itself instead of reading the weights"
            for i in range(shards)
            if not json.loads((out / "shards" / f"shard-{i}" / "shard.json").read_text())["weights_read"]]
for d, only in ((merged_dir, set(names) - set(files(single_dir))),
                (single_dir, set(files(single_dir)) - set(names))):
    if only:
        problems.append(f"only in {d}: {', '.join(sorted(only))}")
for name in names:
    a, b = merged_dir / name, single_dir / name
    if not b.is_file():
        continue
    if name == "summary.json":
        ja, jb = json.loads(a.read_text()), json.loads(b.read_text())
        for j in (ja, jb):
            for key in timing:
                j.pop(key)
        if ja != jb:
            keys = sorted(k for k in ja.keys() | jb.keys() if ja.get(k) != jb.get(k))
            problems.append(f"summary.json differs beyond its timing fields: {keys}")
    elif a.read_bytes() != b.read_bytes():
        problems.append(f"{name} differs")

print(f"check: {len(names)} files in {merged_dir} against {single_dir}")
if problems:
    for p in problems:
        print(f"  MISMATCH: {p}")
    print("FAIL: the merged shards differ from the single run")
    sys.exit(1)
print(f"PASS: {len(names) - 1} files byte-identical; summary.json equal apart from "
      f"{', '.join(timing)}")
EOF
