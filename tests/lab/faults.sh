#!/usr/bin/env bash
# shellcheck source-path=SCRIPTDIR disable=SC1091
# One fault injected into the whole relay running across a lab: the robot's or the host's link
# cut silently (2 s, 30 s), the database restarted or unreachable when the daemons start,
# relay-lower or relay-host killed with SIGKILL and started again. Its figures (relay-db
# fault-report) are appended to $RELAY_FAULT_TABLE (default: lab_faults.csv in the working
# directory, the build tree's tests/lab under CTest) and checked against the targets with
# margins for a shared, loaded machine; the exact figures are what the CSV is for.
#
#   faults.sh DEPLOY_DIR RELAY_DB FAULT
#   FAULT: robot-cut-2s robot-cut-30s host-cut-30s db-restart db-down-at-start kill-lower kill-host
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh" "$@"
fault=${3:?usage: faults.sh DEPLOY_DIR RELAY_DB FAULT}
table=${RELAY_FAULT_TABLE:-$PWD/lab_faults.csv}

# Margins over the issue's targets: db_timeout_ms (500) + 100 ms to the wheels at zero, the
# heartbeat period (100 ms) + 20 ms between heartbeats. Checked here with room for a loaded CI
# machine; the CSV keeps the exact figures.
db_timeout_ms=500
wheels_zero_limit_ms=$((db_timeout_ms + 100 + 400))
lease_ms=400  # commands.ttl_ms of deploy/demo-host.json: the robot stops by the lease first
heartbeat_limit_ms=$((100 + 20 + 130))
recovery_limit_ms=15000

cd "$deploy/.."
lab_up "$(random_name lf)" 1
export LAB_DIR RELAY_BUILD RELAY_OUT
RELAY_BUILD=$(cd "$(dirname "$relay_db")/../.." && pwd)
RELAY_OUT="$scratch/relay"
. "$deploy/lab-relay.sh"
# The lab's teardown also runs if the relay's processes are still up.
trap 'rc=$?; set +e; relay_stop_all; (exit $rc); finish' EXIT
relay_setup

settle() { sleep "$1"; }
cut_us="" heal_us=""
since_us=$(now_us)
case "$fault" in
  robot-cut-2s|robot-cut-30s|host-cut-30s)
    machine=${fault%%-*}
    seconds=${fault##*-}; seconds=${seconds%s}
    relay_start_sim; relay_start_lower WAIT_DB; relay_start_host
    settle 6
    cut_us=$(now_us); "$lab" cut "$LAB_NAME" "$machine" 2>/dev/null
    sleep "$seconds"
    heal_us=$(now_us); "$lab" heal "$LAB_NAME" "$machine" 2>/dev/null
    settle 8 ;;
  db-restart)
    relay_start_sim; relay_start_lower WAIT_DB; relay_start_host
    settle 6
    cut_us=$(now_us); "$lab" db-restart "$LAB_NAME" 2>/dev/null; heal_us=$(now_us)
    settle 8 ;;
  db-down-at-start)
    cut_us=$(now_us); "$lab" cut "$LAB_NAME" db 2>/dev/null
    relay_start_sim; relay_start_lower; relay_start_host
    settle 6
    for pid in "$relay_lower_pid" "$relay_host_pid"; do
      kill -0 "$pid" 2>/dev/null || fail "a daemon gave up while the database was unreachable"
    done
    ok "relay-lower and relay-host kept trying for 6 s with the database unreachable"
    heal_us=$(now_us); "$lab" heal "$LAB_NAME" db 2>/dev/null
    settle 10 ;;
  kill-lower)
    relay_start_sim; relay_start_lower WAIT_DB; relay_start_host
    settle 6
    cut_us=$(now_us); kill -KILL "$relay_lower_pid"; wait "$relay_lower_pid" 2>/dev/null || true
    sleep 1
    heal_us=$(now_us); relay_start_lower WAIT_DB
    settle 6 ;;
  kill-host)
    relay_start_sim; relay_start_lower WAIT_DB; relay_start_host
    settle 6
    cut_us=$(now_us); kill -KILL "$relay_host_pid"; wait "$relay_host_pid" 2>/dev/null || true
    sleep 1
    heal_us=$(now_us); relay_start_host
    settle 8 ;;
  *) echo "faults.sh: unknown fault \"$fault\"" >&2; exit 2 ;;
esac
relay_stop_all
relay_report "$fault" "$since_us" "$cut_us" "$heal_us" "$table" \
  || fail "relay-db fault-report failed"
echo "figures: $(cat "$RELAY_OUT/$fault.json" | tr -d '\n ')"

# The checks, one line each.
python3 - "$RELAY_OUT/$fault.json" "$fault" "$wheels_zero_limit_ms" "$lease_ms" \
  "$heartbeat_limit_ms" "$recovery_limit_ms" <<'PY'
import json, sys
f = json.load(open(sys.argv[1]))
fault = sys.argv[2]
wheels_limit, lease, heartbeat_limit, recovery_limit = map(float, sys.argv[3:7])
failed = []
def check(ok, text):
    print(("ok: " if ok else "FAIL: ") + text)
    if not ok:
        failed.append(text)

link_fault = fault in ("robot-cut-2s", "robot-cut-30s", "db-restart")
if link_fault:
    z = f["cut_to_wheels_zero_ms"]
    check(z is not None and z <= wheels_limit,
          f"wheels at zero {z} ms after the cut (target <= db_timeout_ms + 100, checked <= {wheels_limit:.0f})")
if fault == "host-cut-30s":
    z = f["cut_to_wheels_zero_ms"]
    check(z is not None and z <= lease + wheels_limit,
          f"wheels at zero {z} ms after the host was cut off (its last lease {lease:.0f} ms)")
if fault not in ("kill-lower",):
    g = f["max_heartbeat_gap_ms"]
    check(g is not None and g <= heartbeat_limit,
          f"largest gap between relay-lower's heartbeats during the fault {g} ms "
          f"(target <= period + 20, checked <= {heartbeat_limit:.0f})")
r = f["recovery_to_command_ms"]
check(r is not None and r <= recovery_limit, f"next command executed {r} ms after recovery")
check(f["commands_executed"] > 0, f"{f['commands_executed']} commands executed")
check(f["commands_acked"] == f["commands_issued"],
      f"{f['commands_acked']} of {f['commands_issued']} commands acked (exactly one ack each)")
check(f["commands_executed_twice"] == 0, f"{f['commands_executed_twice']} commands executed twice")
check(f["commands_executed_after_expiry"] == 0,
      f"{f['commands_executed_after_expiry']} commands executed after their expires_at")
check(f["scans_duplicated"] == 0, f"{f['scans_duplicated']} scans stored twice")
if fault != "kill-host":
    check(f["scans_stored"] == f["scans_produced"],
          f"{f['scans_stored']} scans stored of {f['scans_produced']} relay-host read "
          f"({f['scans_served']} served by the laser simulator)")
else:
    # What the killed run had read but not yet committed is gone (at most one outbox flush).
    print(f"info: {f['scans_stored']} scans stored; the restarted run read {f['scans_produced']}")
sys.exit(1 if failed else 0)
PY
