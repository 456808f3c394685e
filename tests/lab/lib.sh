# shellcheck shell=bash
# Shared by the lab tests: `. lib.sh DEPLOY_DIR RELAY_DB`. Each test brings up its own lab
# (deploy/lab up) and takes it down on exit, pass or fail.
set -euo pipefail

deploy=${1:?usage: TEST.sh DEPLOY_DIR RELAY_DB}
relay_db=${2:?usage: TEST.sh DEPLOY_DIR RELAY_DB}
lab="$deploy/lab"

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; }

[ "$(id -u)" -eq 0 ] || skip "the lab needs root (network namespaces)"
probe="rlprobe$$"
ip netns add "$probe" 2>/dev/null || skip "ip netns add does not work here"
ip netns del "$probe"
[ -x "$relay_db" ] || fail "relay-db not built: $relay_db"

# Only what a test passes decides where psql connects and with what: no ambient settings, no
# ~/.postgresql certificates, no ~/.pgpass.
unset PGHOST PGHOSTADDR PGPORT PGUSER PGDATABASE PGPASSWORD PGPASSFILE PGSSLMODE PGSSLCERT \
  PGSSLKEY PGSSLROOTCERT PGSERVICE PGSERVICEFILE PGCONNECT_TIMEOUT RELAY_DB
scratch=$(mktemp -d /tmp/relay-lab-test.XXXXXX)
export HOME="$scratch/home"
mkdir -p "$HOME"

labs_to_take_down=()
finish() {
  local rc=$? l
  for l in "${labs_to_take_down[@]}"; do "$lab" down "$l" >/dev/null 2>&1 || echo "cleanup: deploy/lab down $l failed" >&2; done
  rm -rf "$scratch"
  exit "$rc"
}
trap finish EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Brings up a lab named NAME (registered for teardown before it exists) and loads its lab.env.
lab_up() {  # NAME [ROBOT_ID...]
  local name=$1; shift
  labs_to_take_down+=("$name")
  local dir
  dir=$("$lab" up --name "$name" --relay-db "$relay_db" "$@" | tail -n 1) || fail "deploy/lab up $name failed"
  [ -f "$dir/lab.env" ] || fail "deploy/lab up printed \"$dir\", which has no lab.env"
  # shellcheck disable=SC1091
  . "$dir/lab.env"
}

random_name() { echo "$1$(od -An -N3 -tx1 /dev/urandom | tr -d ' \n')"; }

# psql from machine ROLE of the current lab (LAB_NS_*), a DSN, SQL: prints rows, or fails.
on() {  # ROLE DSN SQL [psql args...]
  local role=$1 dsn=$2 sql=$3; shift 3
  local nsvar="LAB_NS_${role^^}"
  [[ "$dsn" == *connect_timeout=* ]] || dsn+=" connect_timeout=10"
  ip netns exec "${!nsvar}" psql -X -q -t -A -v ON_ERROR_STOP=1 -d "$dsn" "$@" -c "$sql"
}

# Owner SQL over the Unix socket, from the root namespace.
owner() { psql -X -q -t -A -v ON_ERROR_STOP=1 -d "$LAB_DSN_OWNER" "$@"; }

# Server log lines written since MARK (a line count from log_mark) that match PATTERN; the
# backend may log just after the client has seen the connection end, so wait a little.
log_mark() { wc -l < "$LAB_DIR/pg/server.log"; }
log_since() {  # MARK PATTERN
  local line
  for _ in $(seq 30); do
    line=$(tail -n +"$(($1 + 1))" "$LAB_DIR/pg/server.log" | grep -E -m1 "$2" || true)
    if [ -n "$line" ]; then echo "$line"; return 0; fi
    sleep 0.1
  done
  return 1
}

# A connection attempt that must fail, with the client's message matching PATTERN.
expect_refused() {  # WHAT ROLE DSN PATTERN
  local what=$1 role=$2 dsn=$3 pattern=$4 out rc=0
  local nsvar="LAB_NS_${role^^}"
  out=$(ip netns exec "${!nsvar}" psql -X -q -t -A -d "$dsn connect_timeout=10" -c 'SELECT current_user' 2>&1) || rc=$?
  [ "$rc" -ne 0 ] || fail "$what: connected (as \"$out\") instead of being refused"
  grep -Eq "$pattern" <<<"$out" || fail "$what: refused, but not with /$pattern/: $out"
  ok "$what: refused: $(echo "$out" | grep -E -m1 "$pattern" | sed 's/^psql: error: //')"
}
