#!/usr/bin/env bash
# Start a one-node SLURM cluster on this machine from Debian's packages (tools/system-packages.txt):
# munged, a private MariaDB, slurmdbd (accounting: the snakemake slurm plugin reads job states with
# sacct), slurmctld and slurmd, all as root, all state under one directory, none on a default port.
#
#   sudo tests/cluster/start_slurm.sh [DIR]      # DIR defaults to $CPG_SLURM_DIR or /tmp/cpg-slurm
#                                               # (through sudo, $SUDO_USER may submit jobs too)
#   source DIR/env                              # SLURM_CONF for sbatch, sacct, snakemake --profile profiles/slurm
#   tests/cluster/stop_slurm.sh [DIR]
#
# The node is this host (`hostname -s`) with every CPU and its memory (free -m, capped at what slurmd
# detects). The script exits 0 once a test job has run and sacct reports it COMPLETED.
set -euo pipefail

DIR="${1:-${CPG_SLURM_DIR:-/tmp/cpg-slurm}}"
HOST="$(hostname -s)"
CLUSTER="${CPG_SLURM_CLUSTER:-cpgtest}"
CTLD_PORT="${CPG_SLURM_CTLD_PORT:-16817}"
SLURMD_PORT="${CPG_SLURM_SLURMD_PORT:-16818}"
DBD_PORT="${CPG_SLURM_DBD_PORT:-16819}"
DB_PORT="${CPG_SLURM_DB_PORT:-16820}"
DB_PASS="cpg-test-only"
here="$(cd "$(dirname "$0")" && pwd)"

die() { echo "start_slurm: $*" >&2; [ -d "$DIR/log" ] && tail -n 20 "$DIR"/log/*.log >&2 2>/dev/null; exit 1; }
wait_for() {  # wait_for SECONDS DESCRIPTION COMMAND...: poll COMMAND until it succeeds
    local deadline=$((SECONDS + $1)) what="$2"; shift 2
    until "$@" >/dev/null 2>&1; do
        [ "$SECONDS" -lt "$deadline" ] || die "timed out waiting for $what"
        sleep 0.5
    done
}

[ "$(id -u)" -eq 0 ] || die "must run as root (the daemons and their jobs run as root)"
for tool in munged mungekey mariadb-install-db mariadbd mariadb slurmdbd slurmctld slurmd sacctmgr sbatch sacct sinfo; do
    command -v "$tool" >/dev/null || die "$tool not found: install the packages in tools/system-packages.txt"
done
if [ -f "$DIR/env" ]; then  # a previous cluster in this directory: stop it first
    "$here/stop_slurm.sh" "$DIR" || true
fi
rm -rf "$DIR"
mkdir -p "$DIR"/{log,db,state,spool,munge}
chmod 700 "$DIR/munge"

# --- munge: the default socket (the slurm clients talking to slurmdbd use it); a running munged is
# reused and left running, otherwise one is started with a fresh key and stopped by stop_slurm.sh
MUNGE_SOCKET=/run/munge/munge.socket.2
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    echo "start_slurm: using the munged already running on $MUNGE_SOCKET"
else
    mkdir -p /run/munge
    mungekey --create --keyfile="$DIR/munge/munge.key" --force
    chmod 600 "$DIR/munge/munge.key"
    munged --force --key-file="$DIR/munge/munge.key" --socket="$MUNGE_SOCKET" --pid-file="$DIR/munge/munged.pid" \
        --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed" --num-threads=10
    wait_for 10 munged bash -c "munge -n | unmunge"
fi

# --- MariaDB for slurmdbd: private data directory, TCP on 127.0.0.1 only ---------------------------
mariadb-install-db --no-defaults --datadir="$DIR/db" --user=root --auth-root-authentication-method=normal \
    --skip-test-db >"$DIR/log/mariadb-install.log" 2>&1 || die "mariadb-install-db failed (see $DIR/log/mariadb-install.log)"
DB_SOCKET="$DIR/mariadb.sock"
mariadbd --no-defaults --datadir="$DIR/db" --user=root --socket="$DB_SOCKET" --port="$DB_PORT" \
    --bind-address=127.0.0.1 --skip-name-resolve --pid-file="$DIR/mariadb.pid" \
    --log-error="$DIR/log/mariadb.log" --innodb-buffer-pool-size=64M >/dev/null 2>&1 &
wait_for 60 mariadb mariadb --no-defaults --socket="$DB_SOCKET" -uroot -e "SELECT 1"
mariadb --no-defaults --socket="$DB_SOCKET" -uroot -e \
    "CREATE USER 'slurm'@'127.0.0.1' IDENTIFIED BY '$DB_PASS';
     GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1'; FLUSH PRIVILEGES;"

# --- configuration --------------------------------------------------------------------------------
free_mb="$(free -m | awk '/^Mem:/ {print $2}')"
detected_mb="$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -1)"
MEM_MB=$(( free_mb < detected_mb ? free_mb : detected_mb ))
CPUS="$(nproc)"
cat >"$DIR/slurm.conf" <<EOF
# one-node test cluster written by tests/cluster/start_slurm.sh
ClusterName=$CLUSTER
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=127.0.0.1
AccountingStoragePort=$DBD_PORT
JobCompType=jobcomp/none
MinJobAge=300
SlurmdTimeout=60
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=main Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
cat >"$DIR/slurmdbd.conf" <<EOF
AuthType=auth/munge
DbdHost=$HOST
DbdAddr=127.0.0.1
DbdPort=$DBD_PORT
SlurmUser=root
LogFile=$DIR/log/slurmdbd.log
PidFile=$DIR/slurmdbd.pid
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$DB_PORT
StorageUser=slurm
StoragePass=$DB_PASS
StorageLoc=slurm_acct_db
EOF
chmod 600 "$DIR/slurmdbd.conf"
export SLURM_CONF="$DIR/slurm.conf"
echo "export SLURM_CONF=$SLURM_CONF" >"$DIR/env"
# Inside a job the slurm-jobstep plugin drops SLURM_* variables before its srun, which then reads
# the default /etc/slurm/slurm.conf: link it to this cluster's file (a real file there is kept).
SYSTEM_CONF=/etc/slurm/slurm.conf
if [ -e "$SYSTEM_CONF" ] && [ ! -L "$SYSTEM_CONF" ]; then
    die "$SYSTEM_CONF exists and is not a test-cluster link: refusing to replace a real SLURM configuration"
fi
mkdir -p /etc/slurm
ln -sfn "$SLURM_CONF" "$SYSTEM_CONF"

# --- daemons: accounting first, then register the cluster, then controller and node ---------------
slurmdbd
wait_for 60 slurmdbd sacctmgr -n list cluster
sacctmgr -i add cluster "$CLUSTER" >/dev/null
sacctmgr -i add account cpg Description="cpg test jobs" Organization=cpg >/dev/null
sacctmgr -i add user root account=cpg DefaultAccount=cpg >/dev/null
if [ -n "${SUDO_USER:-}" ] && [ "$SUDO_USER" != root ]; then  # started through sudo: its user submits the jobs
    sacctmgr -i add user "$SUDO_USER" account=cpg DefaultAccount=cpg >/dev/null
fi
slurmctld -c
wait_for 60 slurmctld scontrol ping
slurmd -N "$HOST"
wait_for 60 "node $HOST idle" bash -c "sinfo -h -N -o '%t' | grep -qx idle"

# --- smoke test: a job runs and the accounting database knows it finished -------------------------
job="$(sbatch --parsable -J cpg-smoke -o /dev/null --wrap true)"
wait_for 60 "smoke job $job in sacct as COMPLETED" bash -c "sacct -X -n -P -j '$job' -o State | grep -qx COMPLETED"
echo "start_slurm: cluster $CLUSTER up on $HOST ($CPUS CPUs, $MEM_MB MB); source $DIR/env"
