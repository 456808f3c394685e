# The whole relay across a lab made by deploy/lab (sourced by deploy/demo --lab and the lab's
# fault tests): the simulated robot (laser and drives in one world) and relay-host on the host
# machine, relay-lower on the robot machine, both daemons on their logins' TLS sessions. The
# laser is wired to the host computer and the USB-CAN adapter to the robot's, so cutting the
# robot's link cuts relay-lower off the database and nothing else.
#
# Before sourcing: LAB_DIR (a lab's directory), RELAY_BUILD (the build tree), RELAY_OUT (a
# directory for configs, keys, logs and the frame log). Every process started here is recorded
# in relay_pids; relay_stop_all stops them (the callers trap it).

# shellcheck disable=SC1091
. "$LAB_DIR/lab.env"
relay_robot=1
relay_pids=()
relay_lower_runs=0
relay_host_runs=0
relay_scenario=${RELAY_SCENARIO:-sim/world/scenarios/corridor.json}

now_us() { echo $(($(date +%s%N) / 1000)); }

relay_wait_for_line() {  # FILE TEXT SECONDS
  local i
  for ((i = 0; i < $3 * 10; i++)); do
    grep -q "$2" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  echo "lab-relay: gave up waiting for \"$2\" in $1:" >&2
  tail -n 20 "$1" >&2 || true
  return 1
}

# Keys and configs: the host signs, the robot trusts that key only.
relay_setup() {
  mkdir -p "$RELAY_OUT"
  "$RELAY_BUILD/shared/signing/relay-keys" generate --id lab-host --out "$RELAY_OUT/keys" >/dev/null
  cat >"$RELAY_OUT/relay-lower.json" <<JSON
{"robot_id": $relay_robot, "db_timeout_ms": 500,
 "signing": {"require_signatures": true, "trusted_keys": ["keys/lab-host.pub"]}}
JSON
  python3 - deploy/demo-host.json "$RELAY_OUT/relay-host.json" <<'PY'
import json, sys
config = json.load(open(sys.argv[1]))
config["signing"] = {"key_file": "keys/lab-host.secret"}
config.pop("camera", None)  # the laser is what this run is about
json.dump(config, open(sys.argv[2], "w"), indent=2)
PY
}

relay_start_sim() {
  ip netns exec "$LAB_NS_HOST" "$RELAY_BUILD/sim/robot/relay-sim-robot" --scenario "$relay_scenario" \
    --laser-port 0 --pty "$RELAY_OUT/slcan" --frame-log "$RELAY_OUT/frames.csv" \
    --summary-json "$RELAY_OUT/sim.json" --path-png "$RELAY_OUT/path.png" \
    >"$RELAY_OUT/sim-robot.log" 2>&1 &
  relay_sim_pid=$!
  relay_pids+=("$relay_sim_pid")
  relay_wait_for_line "$RELAY_OUT/sim-robot.log" "laser on 127.0.0.1:" 20
  relay_laser_port=$(grep -o "laser on 127.0.0.1:[0-9]*" "$RELAY_OUT/sim-robot.log" | head -n 1 | cut -d: -f2)
  local i
  for i in $(seq 100); do [ -e "$RELAY_OUT/slcan" ] && break; sleep 0.1; done
}

# relay-lower at debug level: its "seq N executed" lines are how executions are counted.
# WAIT_DB: also wait until it is connected (not when the database is meant to be unreachable).
relay_start_lower() {  # [WAIT_DB]
  relay_lower_runs=$((relay_lower_runs + 1))
  local log="$RELAY_OUT/relay-lower-$relay_lower_runs.log"
  ip netns exec "$LAB_NS_ROBOT" "$RELAY_BUILD/lower/relay-lower" --config "$RELAY_OUT/relay-lower.json" \
    --can "slcan:$RELAY_OUT/slcan" --db "$LAB_DSN_ROBOT_1" --log-level debug >"$log" 2>&1 &
  relay_lower_pid=$!
  relay_pids+=("$relay_lower_pid")
  relay_wait_for_line "$log" "drives enabled" 20
  if [ "${1:-}" = WAIT_DB ]; then relay_wait_for_line "$log" "connected to" 20; fi
}

relay_start_host() {
  relay_host_runs=$((relay_host_runs + 1))
  local log="$RELAY_OUT/relay-host-$relay_host_runs.log"
  ip netns exec "$LAB_NS_HOST" "$RELAY_BUILD/host/relay-host" run --config "$RELAY_OUT/relay-host.json" \
    --laser "127.0.0.1:$relay_laser_port" --robot-id "$relay_robot" --db "$LAB_DSN_HOST" \
    --summary-json "$RELAY_OUT/host-$relay_host_runs.json" >"$log" 2>&1 &
  relay_host_pid=$!
  relay_pids+=("$relay_host_pid")
}

relay_stop() {  # PID: SIGTERM, wait
  kill -TERM "$1" 2>/dev/null || true
  wait "$1" 2>/dev/null || true
}

# The host first, then (once the robot has acked what it issued last) the robot, then the world.
relay_stop_all() {
  [ -n "${relay_host_pid:-}" ] && relay_stop "$relay_host_pid"
  sleep 1
  [ -n "${relay_lower_pid:-}" ] && relay_stop "$relay_lower_pid"
  [ -n "${relay_sim_pid:-}" ] && relay_stop "$relay_sim_pid"
  local pid
  for pid in "${relay_pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  relay_pids=()
  relay_host_pid="" relay_lower_pid="" relay_sim_pid=""
}

# The figures of one fault (relay-db fault-report) as JSON in $RELAY_OUT/FAULT.json, appended to
# CSV when given.
relay_report() {  # FAULT SINCE_US CUT_US HEAL_US [CSV]
  local args=(--db "$LAB_DSN_OWNER" --robot "$relay_robot" --fault "$1" --since-us "$2"
              --frame-log "$RELAY_OUT/frames.csv" --sim-summary "$RELAY_OUT/sim.json"
              --json "$RELAY_OUT/$1.json")
  [ -n "$3" ] && args+=(--cut-us "$3")
  [ -n "$4" ] && args+=(--heal-us "$4")
  [ -n "${5:-}" ] && args+=(--csv "$5")
  local f
  for f in "$RELAY_OUT"/relay-lower-*.log; do args+=(--lower-log "$f"); done
  for f in "$RELAY_OUT"/host-*.json; do [ -f "$f" ] && args+=(--host-summary "$f"); done
  "$RELAY_BUILD/db/cli/relay-db" fault-report "${args[@]}" >/dev/null
}
