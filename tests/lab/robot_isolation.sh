#!/usr/bin/env bash
# shellcheck source-path=SCRIPTDIR disable=SC1091
# Robot 1's login, connected from the robot machine with its own valid certificate, cannot act
# for robot 2: it sees none of robot 2's commands or acks and cannot ack robot 2's commands
# (row-level security of schema/002, the writer path of schema/006).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh" "$@"

lab_up "$(random_name lr)" 1 2
echo "lab $LAB_NAME: subnet $LAB_SUBNET, dir $LAB_DIR"

# The host computer issues one stop for each robot the way relay-host does: seqs reserved by the
# database, then issue_command, in one transaction.
issue() {  # ROBOT -> seq
  ip netns exec "$LAB_NS_HOST" psql -X -q -t -A -v ON_ERROR_STOP=1 -d "$LAB_DSN_HOST connect_timeout=10" \
    -v robot="$1" <<'SQL'
BEGIN;
SELECT reserve_command_seq(:'robot'::integer, 1) AS seq \gset
SELECT issue_command(:'robot'::integer, :'seq'::bigint, now(), now() + interval '5 s', 'mode', 'stop',
                     0.0, NULL, NULL, NULL, 'lab.robot_isolation', NULL, NULL);
COMMIT;
SQL
}
seq1=$(issue 1) || fail "the host could not issue a command for robot 1"
seq2=$(issue 2) || fail "the host could not issue a command for robot 2"
[[ "$seq1" =~ ^[0-9]+$ && "$seq2" =~ ^[0-9]+$ ]] || fail "issue_command returned \"$seq1\" / \"$seq2\""
stored=$(owner -c "SELECT count(*) FROM commands WHERE (robot_id, seq) IN ((1, $seq1), (2, $seq2))")
[ "$stored" = 2 ] || fail "the owner sees $stored of the two issued commands"
ok "host issued robot 1 seq $seq1 and robot 2 seq $seq2 (reserve_command_seq + issue_command over TLS); the owner sees both"

r1=$LAB_DSN_ROBOT_1
user=$(on robot "$r1" "SELECT current_user || ' ' || (SELECT version FROM pg_stat_ssl WHERE pid = pg_backend_pid())")
[ "$user" = "relay_robot_1_login TLSv1.3" ] || fail "robot 1's session: $user"

# Reading: its own commands only, even when asking for robot 2's by key.
counts=$(on robot "$r1" "SELECT count(*) FILTER (WHERE robot_id = 1), count(*) FILTER (WHERE robot_id = 2) FROM commands" -F ' ')
[ "$counts" = "1 0" ] || fail "robot 1 sees (robot 1, robot 2) commands: $counts, not 1 0"
by_key=$(on robot "$r1" "SELECT count(*) FROM commands WHERE robot_id = 2 AND seq = $seq2")
[ "$by_key" = 0 ] || fail "robot 1 reads robot 2's command seq $seq2 by its key"
ok "robot 1 (relay_robot_1_login over TLS 1.3) sees its 1 command and 0 of robot 2's, also by key (2, $seq2)"
counts2=$(on robot "$LAB_DSN_ROBOT_2" "SELECT count(*) FILTER (WHERE robot_id = 2), count(*) FILTER (WHERE robot_id = 1) FROM commands" -F ' ')
[ "$counts2" = "1 0" ] || fail "robot 2 sees (robot 2, robot 1) commands: $counts2, not 1 0"
ok "control: robot 2's own login sees its command and none of robot 1's"

# Acking: robot 2's seq is refused, its own is stored.
ack="INSERT INTO command_acks (robot_id, seq, status, reason, received_at, executed_at)
     VALUES (:'robot'::integer, :'seq'::bigint, 'executed', 'lab test', now(), now())"
out=$(echo "$ack" | ip netns exec "$LAB_NS_ROBOT" psql -X -q -v ON_ERROR_STOP=1 \
  -d "$r1 connect_timeout=10" -v robot=2 -v seq="$seq2" 2>&1) \
  && fail "robot 1 stored an ack for robot 2's seq $seq2"
grep -q 'new row violates row-level security policy for table "command_acks"' <<<"$out" \
  || fail "robot 1's ack for robot 2 was refused, but not by row-level security: $out"
ok "robot 1 acking robot 2's seq $seq2: refused: $(echo "$out" | grep -m1 ERROR)"
[ "$(owner -c "SELECT count(*) FROM command_acks WHERE robot_id = 2")" = 0 ] \
  || fail "an ack for robot 2 is stored"
ok "the owner finds no ack for robot 2"

echo "$ack" | ip netns exec "$LAB_NS_ROBOT" psql -X -q -v ON_ERROR_STOP=1 \
  -d "$r1 connect_timeout=10" -v robot=1 -v seq="$seq1" >/dev/null \
  || fail "robot 1 could not ack its own seq $seq1"
ok "control: robot 1 acks its own seq $seq1"

echo "$ack" | ip netns exec "$LAB_NS_ROBOT" psql -X -q -v ON_ERROR_STOP=1 \
  -d "$LAB_DSN_ROBOT_2 connect_timeout=10" -v robot=2 -v seq="$seq2" >/dev/null \
  || fail "robot 2 could not ack its own seq $seq2"
acks=$(on robot "$r1" "SELECT count(*) FILTER (WHERE robot_id = 1), count(*) FILTER (WHERE robot_id = 2) FROM command_acks" -F ' ')
[ "$acks" = "1 0" ] || fail "robot 1 sees (robot 1, robot 2) acks: $acks, not 1 0"
ok "with robot 2's own ack stored, robot 1 sees 1 ack of its own and 0 of robot 2's"

# Nor can it write commands for robot 2 around the writer path.
out=$(on robot "$r1" "INSERT INTO commands (robot_id, seq, expires_at, kind, mode, speed_mps)
                      VALUES (2, $seq2 + 1, now() + interval '1 s', 'mode', 'forward', 0.2)" 2>&1) \
  && fail "robot 1 inserted a command for robot 2"
grep -q 'permission denied for table commands' <<<"$out" || fail "robot 1's INSERT INTO commands: $out"
ok "robot 1 inserting a robot 2 command: refused: $(echo "$out" | grep -m1 ERROR)"
out=$(on robot "$r1" "SELECT issue_command(2, NULL, now(), now() + interval '1 s', 'mode', 'forward',
                      0.2, NULL, NULL, NULL, 'x', NULL, NULL)" 2>&1) \
  && fail "robot 1 issued a command for robot 2"
grep -q 'permission denied for function issue_command' <<<"$out" || fail "robot 1's issue_command: $out"
ok "robot 1 calling issue_command for robot 2: refused: $(echo "$out" | grep -m1 ERROR)"
[ "$(owner -c "SELECT count(*) FROM commands WHERE robot_id = 2")" = 1 ] || fail "robot 2 has other commands now"
ok "the owner finds robot 2's one command only"
echo "PASS: lab robot isolation"
