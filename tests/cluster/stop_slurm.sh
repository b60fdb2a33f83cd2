#!/usr/bin/env bash
# Stop the test cluster that tests/cluster/start_slurm.sh started in DIR (default $CPG_SLURM_DIR or
# /tmp/cpg-slurm): cancel its jobs, then stop slurmd, slurmctld, slurmdbd, MariaDB and munged by the
# process ids in their pid files. Safe to run twice; only processes started there are touched.
set -uo pipefail

DIR="${1:-${CPG_SLURM_DIR:-/tmp/cpg-slurm}}"
[ -d "$DIR" ] || exit 0
export SLURM_CONF="$DIR/slurm.conf"

if [ -f "$DIR/slurmctld.pid" ] && command -v scancel >/dev/null; then
    timeout 10 scancel --full --quiet --user=root >/dev/null 2>&1 || true
    if [ -n "${SUDO_USER:-}" ] && [ "$SUDO_USER" != root ]; then
        timeout 10 scancel --full --quiet --user="$SUDO_USER" >/dev/null 2>&1 || true
    fi
fi

stop_pid_file() {  # stop_pid_file FILE: TERM the process named in FILE, KILL it after 20 s
    local file="$1" pid
    [ -f "$file" ] || return 0
    pid="$(tr -dc '0-9' <"$file")"
    [ -n "$pid" ] || return 0
    kill -TERM "$pid" 2>/dev/null || return 0
    for _ in $(seq 40); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.5
    done
    kill -KILL "$pid" 2>/dev/null || true
}

stop_pid_file "$DIR/slurmd.pid"
stop_pid_file "$DIR/slurmctld.pid"
stop_pid_file "$DIR/slurmdbd.pid"
stop_pid_file "$DIR/mariadb.pid"
stop_pid_file "$DIR/munge/munged.pid"
rm -f "$DIR/env"
# the /etc/slurm/slurm.conf link start_slurm.sh made, if it still points here
if [ -L /etc/slurm/slurm.conf ] && [ "$(readlink /etc/slurm/slurm.conf)" = "$DIR/slurm.conf" ]; then
    rm -f /etc/slurm/slurm.conf
fi
echo "stop_slurm: cluster in $DIR stopped"
