#!/usr/bin/env bash
# shellcheck source-path=SCRIPTDIR disable=SC1091
# Two labs brought up at the same moment get their own names and subnets and cannot reach each
# other; a cut is silent and heals; `deploy/lab down` leaves no namespace, process, directory or
# allocation behind, does not disturb the other lab, and is idempotent.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh" "$@"

# Default names, so that the names are the lab's own choice; both at once, so that they race for
# the allocation.
"$lab" up --relay-db "$relay_db" > "$scratch/a.out" 2> "$scratch/a.err" & up_a=$!
"$lab" up --relay-db "$relay_db" > "$scratch/b.out" 2> "$scratch/b.err" & up_b=$!
rc_a=0; rc_b=0
wait "$up_a" || rc_a=$?
wait "$up_b" || rc_b=$?
dir_a=$(tail -n 1 "$scratch/a.out"); dir_b=$(tail -n 1 "$scratch/b.out")
[ -z "$dir_a" ] || labs_to_take_down+=("$dir_a")
[ -z "$dir_b" ] || labs_to_take_down+=("$dir_b")
[ "$rc_a" -eq 0 ] || fail "first concurrent deploy/lab up exited $rc_a: $(tail -n 3 "$scratch/a.err")"
[ "$rc_b" -eq 0 ] || fail "second concurrent deploy/lab up exited $rc_b: $(tail -n 3 "$scratch/b.err")"

val() { (. "$1/lab.env" && echo "${!2}"); }  # DIR VAR
name_a=$(val "$dir_a" LAB_NAME); name_b=$(val "$dir_b" LAB_NAME)
net_a=$(val "$dir_a" LAB_SUBNET); net_b=$(val "$dir_b" LAB_SUBNET)
[[ "$name_a" =~ ^rl[0-9a-f]{6}$ && "$name_b" =~ ^rl[0-9a-f]{6}$ ]] || fail "default names $name_a, $name_b"
[ "$name_a" != "$name_b" ] || fail "both labs are named $name_a"
[[ "$net_a" =~ ^10\.213\.[0-9]+\.0/24$ && "$net_b" =~ ^10\.213\.[0-9]+\.0/24$ ]] || fail "subnets $net_a, $net_b"
[ "$net_a" != "$net_b" ] || fail "both labs have subnet $net_a"
[ "$dir_a" != "$dir_b" ] || fail "both labs are in $dir_a"
ok "two labs up at once: $name_a $net_a $dir_a; $name_b $net_b $dir_b"

# lab.json has exactly the documented shape, and agrees with lab.env.
for d in "$dir_a" "$dir_b"; do
  python3 - "$d" <<'PY' || fail "$d/lab.json is not as documented"
import json, sys
d = sys.argv[1]
j = json.load(open(d + "/lab.json"))
env = {}
for line in open(d + "/lab.env"):
    if "=" in line and not line.startswith("#"):
        k, v = line.rstrip("\n").split("=", 1)
        env[k] = v.strip("'")
assert set(j) == {"name", "dir", "subnet", "port", "netns", "addr", "links", "server_name", "dsn", "pki"}, sorted(j)
assert set(j["netns"]) == {"switch", "db", "host", "robot"}
assert set(j["addr"]) == {"db", "host", "robot"} and set(j["links"]) == {"db", "host", "robot"}
assert set(j["dsn"]) == {"owner", "host", "robot_1", "robot_2", "analyst", "operator"}, sorted(j["dsn"])
assert j["dir"] == d and j["port"] == 5432 and j["server_name"] == "db.relay-lab" and j["pki"] == d + "/pki"
net = j["subnet"][:-len(".0/24")]
assert [j["addr"][k] for k in ("db", "host", "robot")] == [net + ".1", net + ".2", net + ".3"]
assert env["LAB_NAME"] == j["name"] and env["LAB_DSN_ROBOT_2"] == j["dsn"]["robot_2"] and env["LAB_SUBNET"] == j["subnet"]
for k, v in j["dsn"].items():
    if k != "owner":
        assert "sslmode=verify-full" in v and "passfile=" + d + "/pgpass" in v, v
print("  " + d + "/lab.json: keys " + ", ".join(j) + "; dsn " + ", ".join(j["dsn"]))
PY
done
ok "lab.json of both labs: the documented keys, addresses .1/.2/.3, verify-full DSNs, same as lab.env"

# Both work; neither reaches the other's database.
for d in "$dir_a" "$dir_b"; do
  # shellcheck disable=SC1091
  . "$d/lab.env"
  [ "$(on host "$LAB_DSN_HOST" 'SELECT current_user')" = relay_host_login ] || fail "$LAB_NAME: host login"
done
ok "the host login connects in both labs"
. "$dir_a/lab.env"
out=$(on host "$(val "$dir_b" LAB_DSN_HOST) connect_timeout=3" 'SELECT 1' 2>&1) \
  && fail "lab $name_a's host machine reached lab $name_b's database"
ok "lab $name_a's host cannot reach lab $name_b's database: $(echo "$out" | head -n 1 | sed 's/^psql: error: //')"

# A silent cut: the connection attempt times out, nothing is refused or unreachable.
cut_check() {  # MACHINE FROM DSN
  "$lab" cut "$LAB_NAME" "$1" 2>/dev/null
  grep -q " $1=cut " <<<"$("$lab" status "$LAB_NAME")" || fail "status does not show $1 cut: $("$lab" status "$LAB_NAME")"
  local out rc=0 t0 t1
  t0=$(date +%s%N)
  out=$(on "$2" "$3 connect_timeout=3" 'SELECT 1' 2>&1) || rc=$?
  t1=$(date +%s%N)
  [ "$rc" -ne 0 ] || fail "connected from $2 with $1 cut off"
  grep -q 'timeout expired' <<<"$out" || fail "with $1 cut off, $2 got \"$out\", not a timeout"
  [ $(((t1 - t0) / 1000000)) -ge 2500 ] || fail "with $1 cut off, the attempt failed after $(((t1 - t0) / 1000000)) ms, not silently"
  ok "cut $1: from $2, silence until the 3 s connect_timeout ($(((t1 - t0) / 1000000)) ms, \"timeout expired\")"
  "$lab" heal "$LAB_NAME" "$1" 2>/dev/null
  [ "$(on "$2" "$3" 'SELECT 1')" = 1 ] || fail "heal $1: $2 still cannot connect"
  ok "heal $1: $2 connects again"
}
cut_check host host "$LAB_DSN_HOST"
cut_check db robot "$LAB_DSN_ROBOT_1"
cut_check robot robot "$LAB_DSN_ROBOT_2"

# Down, with a stray process on two of the machines.
ip netns exec "$LAB_NS_ROBOT" sleep 300 & stray_robot=$!
ip netns exec "$LAB_NS_HOST" sleep 300 & stray_host=$!
sleep 0.3
pids=""
for n in "$LAB_NS_SWITCH" "$LAB_NS_DB" "$LAB_NS_HOST" "$LAB_NS_ROBOT"; do pids+=" $(ip netns pids "$n" | tr '\n' ' ')"; done
postmaster=$(head -n 1 "$dir_a/pg/data/postmaster.pid")
for p in "$stray_robot" "$stray_host" "$postmaster"; do
  [[ " $pids " == *" $p "* ]] || fail "pid $p is not in the lab's namespaces ($pids)"
done
ok "before down: processes in lab $name_a's namespaces:$pids (postmaster $postmaster, strays $stray_robot $stray_host)"

gone() {  # PID: no process, or a zombie of ours (reaped here)

  for _ in $(seq 50); do
    if [ ! -e "/proc/$1" ] || [ "$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null)" = Z ]; then
      wait "$1" 2>/dev/null || true
      return 0
    fi
    sleep 0.1
  done
  return 1
}
check_gone() {  # NAME DIR PIDS...
  local name=$1 dir=$2 n p; shift 2
  for n in sw db host robot; do
    ! grep -qw "$name-$n" <<<"$(ip netns list)" || fail "namespace $name-$n is left"
  done
  for p in "$@"; do gone "$p" || fail "process $p of lab $name is left: $(tr '\0' ' ' < "/proc/$p/cmdline")"; done
  [ ! -e "$dir" ] || fail "directory $dir is left"
  [ ! -e "/run/relay-lab/$name" ] || fail "allocation /run/relay-lab/$name is left"
  local rc=0; "$lab" status "$name" >/dev/null 2>&1 || rc=$?
  [ "$rc" -eq 3 ] || fail "status $name exits $rc after down, not 3"
  ok "after down $name: no namespace $name-*, none of its $# processes, no $dir, no allocation, status exits 3"
}

"$lab" down "$name_a" 2>/dev/null || fail "deploy/lab down $name_a failed"
# shellcheck disable=SC2086
check_gone "$name_a" "$dir_a" $pids
. "$dir_b/lab.env"
[ "$(on host "$LAB_DSN_HOST" 'SELECT 1')" = 1 ] || fail "lab $name_b stopped working when $name_a went down"
ok "lab $name_b still works"
"$lab" down "$name_a" 2>/dev/null || fail "a second down $name_a failed"
"$lab" down "$dir_a" 2>/dev/null || fail "down of the removed directory $dir_a failed"
ok "down again (by name, by directory): exit 0"

pids=""
for n in "$LAB_NS_SWITCH" "$LAB_NS_DB" "$LAB_NS_HOST" "$LAB_NS_ROBOT"; do pids+=" $(ip netns pids "$n" | tr '\n' ' ')"; done
"$lab" down "$dir_b" 2>/dev/null || fail "deploy/lab down $dir_b failed"
# shellcheck disable=SC2086
check_gone "$name_b" "$dir_b" $pids
echo "PASS: lab lifecycle"
