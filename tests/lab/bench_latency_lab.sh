#!/usr/bin/env bash
# shellcheck source-path=SCRIPTDIR disable=SC1091
# relay-db bench latency --lab, as deploy/bench-latency --lab runs it: the modes on the embedded
# cluster's Unix socket, then across a lab of its own (writer on the host machine, relay-lower on
# the robot, TLS). Checks that both runs are in the CSVs with sane figures and that the robot's
# session is TLS 1.3 from the robot's address. Never the timing targets: this machine is shared.
#
#   bench_latency_lab.sh DEPLOY_DIR RELAY_DB RELAY_LOWER RELAY_SIM_DRIVE
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
lower_bin=${3:?usage: bench_latency_lab.sh DEPLOY_DIR RELAY_DB RELAY_LOWER RELAY_SIM_DRIVE}
sim_bin=${4:?usage: bench_latency_lab.sh DEPLOY_DIR RELAY_DB RELAY_LOWER RELAY_SIM_DRIVE}
. "$here/lib.sh" "$@"
[ -x "$lower_bin" ] || fail "relay-lower not built: $lower_bin"
[ -x "$sim_bin" ] || fail "relay-sim-drive not built: $sim_bin"

# Robot ids of this test alone: the logins are cluster-wide, and the end-to-end benchmark test
# provisions (and drops) those of 9000-9002 in the same embedded cluster.
robot=9310
count=30

# The Unix-socket side: the embedded cluster, migrated, with the benchmark's logins.
"$deploy/pg-local" start >/dev/null || fail "deploy/pg-local start failed"
"$relay_db" migrate --log-level warn >/dev/null || fail "relay-db migrate of the embedded cluster failed"
"$deploy/pg-local" logins "$robot" $((robot + 1)) $((robot + 2)) >/dev/null \
  || fail "deploy/pg-local logins failed"

lab_up "$(random_name bl)" "$robot" $((robot + 1)) $((robot + 2))
echo "lab $LAB_NAME: subnet $LAB_SUBNET, robot $LAB_ADDR_ROBOT, dir $LAB_DIR"

out="$scratch/out"
rc=0
"$relay_db" bench latency --lab "$LAB_DIR" --count "$count" --robot-id "$robot" --out "$out" \
  --lower-bin "$lower_bin" --sim-drive-bin "$sim_bin" --log-level warn >"$scratch/stdout" 2>&1 || rc=$?
cat "$scratch/stdout"
[ "$rc" -eq 0 ] || fail "relay-db bench latency --lab exited $rc"

# --- the TLS of both ends, and the robot where it should be
grep -Eq "^tls-lab robot session: TLSv1\.3, cipher [A-Z0-9_]+.* of relay_robot_${robot}_login from ${LAB_ADDR_ROBOT//./\\.}\)" "$scratch/stdout" \
  || fail "no 'tls-lab robot session: TLSv1.3 ... from $LAB_ADDR_ROBOT' line"
grep -Eq "^tls-lab writer session: TLSv1\.3, cipher [A-Z0-9_]+ \(relay_host_login from ${LAB_ADDR_HOST//./\\.}" "$scratch/stdout" \
  || fail "no 'tls-lab writer session: TLSv1.3' line"
ok "robot and writer sessions on TLSv1.3, relay-lower from the robot's $LAB_ADDR_ROBOT"
[ "$(grep -c '^target tls-lab notify ' "$scratch/stdout")" -eq 3 ] \
  || fail "not three 'target tls-lab notify' lines"
grep -Eq '^  notify, frame sent: p50 [0-9.]+ ms vs [0-9.]+ ms, [0-9.]+x' "$scratch/stdout" \
  || fail "no tls-lab against unix ratio line for notify"
ok "targets and ratios reported (not judged here)"

# --- summary.csv: both networks, every figure, plausible
summary="$out/summary.csv"
[ "$(head -n 1 "$summary")" = "network,mode,to,n,p50_ms,p90_ms,p99_ms,max_ms,p50_vs_unix" ] \
  || fail "summary.csv header: $(head -n 1 "$summary")"
expected="notify,frame sent
notify,frame at adapter
poll,frame sent
poll,frame at adapter
bare,row fetched"
for net in unix tls-lab; do
  got=$(awk -F, -v n="$net" '$1 == n { print $2 "," $3 }' "$summary")
  [ "$got" = "$expected" ] || fail "summary.csv rows of $net: $got"
done
awk -F, -v count="$count" 'NR > 1 {
    for (i = 5; i <= 9; i++) if ($i !~ /^[0-9]+(\.[0-9]+)?$/) { print "not a number: " $0; exit 1 }
    if ($4 != count) { print "n is not " count ": " $0; exit 1 }
    # Ordered percentiles; latencies above zero and below the 2 s probe lifetime.
    if (!($5 > 0 && $5 <= $6 && $6 <= $7 && $7 <= $8 && $8 < 2000)) { print "implausible: " $0; exit 1 }
    if ($9 <= 0) { print "ratio: " $0; exit 1 }
    # NOTIFY wakes relay-lower well before the next 100 ms poll would; polling waits for one.
    if ($2 == "notify" && $5 >= 50) { print "notify p50 not below the poll period: " $0; exit 1 }
    if ($2 == "poll" && ($5 < 1 || $5 > 150)) { print "poll p50 outside one poll period: " $0; exit 1 }
  }' "$summary" || fail "summary.csv: $(cat "$summary")"
ok "summary.csv: unix and tls-lab rows, $count commands each, plausible figures"

# --- samples.csv: every command of both runs
samples="$out/samples.csv"
[ "$(head -n 1 "$samples")" = "network,mode,seq,commit_us,sent_us,sent_ms,arrived_us,arrived_ms" ] \
  || fail "samples.csv header: $(head -n 1 "$samples")"
for net in unix tls-lab; do
  for mode in notify poll bare; do
    # A latency each (a bare round's may come out a little below zero: the listener can hold
    # the row before the writer has its COMMIT's reply); robot modes: both stamps of the frame.
    n=$(awk -F, -v n="$net" -v m="$mode" '$1 == n && $2 == m && NF == 8 && $8 ~ /^-?[0-9]+\.[0-9]+$/ &&
                                          (m == "bare" || ($5 != "" && $7 != ""))' "$samples" | wc -l)
    [ "$n" -eq "$count" ] || fail "samples.csv: $n $net $mode samples, not $count"
  done
done
ok "samples.csv: $count samples per mode and network"

for png in latency.png latency-notify.png latency-poll.png latency-bare.png \
           latency-notify-tls-lab.png latency-poll-tls-lab.png latency-bare-tls-lab.png; do
  [ "$(stat -c %s "$out/$png" 2>/dev/null || echo 0)" -gt 1000 ] || fail "$png missing or empty"
done
ok "charts written"

# Every session of the robot logins (relay-lower's, and the bare rounds' listeners) came from the
# robot's machine, every one of the host login from the host's (the server logs %r of each), and
# none is left.
log="$LAB_DIR/pg/server.log"
for id in "$robot" $((robot + 1)) $((robot + 2)); do
  login="relay_robot_${id}_login"
  n=$(grep -c "$login@relay .*connection authorized" "$log" || true)
  [ "$n" -gt 0 ] || fail "the lab's server never saw $login"
  if grep "$login@relay .*connection authorized" "$log" | grep -vq " $LAB_ADDR_ROBOT("; then
    fail "$login connected from elsewhere than the robot's $LAB_ADDR_ROBOT"
  fi
done
if grep "relay_host_login@relay .*connection authorized" "$log" | grep -vq " $LAB_ADDR_HOST("; then
  fail "relay_host_login connected from elsewhere than the host's $LAB_ADDR_HOST"
fi
for _ in $(seq 30); do
  left=$(owner -c "SELECT count(*) FROM pg_stat_activity WHERE usename LIKE 'relay_%_login'")
  [ "$left" -eq 0 ] && break
  sleep 0.1
done
[ "$left" -eq 0 ] || fail "$left relay sessions still connected after the run"
ok "robot sessions from $LAB_ADDR_ROBOT, the writer's from $LAB_ADDR_HOST, none left"
echo "PASS: bench latency --lab"
