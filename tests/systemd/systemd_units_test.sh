#!/usr/bin/env bash
# The systemd units of deploy/systemd (relay-host, relay-lower, relay-retention and its timer),
# installed by deploy/systemd/install into a staging root with the built binaries, checked
# offline:
#   1. the install script: users without a login shell, /etc/robot-relay modes and groups,
#      @BINDIR@ substituted, configs and env files kept on a second run, `both` still only host
#      and lower;
#   2. `systemd-analyze verify`: every section and key known, every value parses, ExecStart is an
#      executable, the units they order against load; any line it prints about our units fails
#      (broken copies of a service and of the timer prove first that it reports such lines on
#      this machine);
#   3. the hardening, twice: the settings as written (exact values, last one wins) and as systemd
#      reads them (`systemd-analyze security --offline=true`, which also rates the exposure);
#      the timer's schedule as written (OnCalendar=daily, Persistent=true, a randomized delay)
#      and as systemd reads the calendar;
#   4. the example configs through the real config loaders: each unit's own ExecStart command
#      (paths under /etc/robot-relay moved to the staging root) must get past loading the config,
#      the signing key files and the CAN URI and stop only for want of a database; an unknown
#      key must be refused (exit 2); relay-lower must take the DSN of relay-lower.env from
#      $RELAY_DB (README: "--db, then $RELAY_DB, then the embedded cluster");
#   5. relay-retention.env through relay-db: the unit's ExecStart with ${VAR} replaced by the
#      env file's values as systemd does (and its Environment= lines), against the env file's DSN
#      made unreachable, must get past option parsing and fail only at connecting (exit 1); a
#      RELAY_KEEP_DAYS of 0, an empty one and a RELAY_AHEAD_DAYS of 367 are usage errors (exit 2,
#      one line).
# Not checked here: starting the services under systemd (that needs systemd as PID 1 and the
# units installed in /), and so the sandbox at run time (seccomp filter, device ACL, read-only
# file system) and the TLS connection to a database.
#
# usage: systemd_units_test.sh SOURCE_DIR RELAY_LOWER RELAY_HOST RELAY_KEYS RELAY_DB
set -uo pipefail

if [ $# -ne 5 ]; then
  echo "usage: $0 SOURCE_DIR RELAY_LOWER RELAY_HOST RELAY_KEYS RELAY_DB" >&2
  exit 2
fi
src="$1"
lower_bin="$2"
host_bin="$3"
keys_bin="$4"
db_bin="$5"

if ! command -v systemd-analyze >/dev/null; then
  echo "SKIP: systemd-analyze is not installed (Debian package systemd); the units are not checked"
  exit 77
fi
if ! command -v python3 >/dev/null; then
  echo "FAIL: python3 is needed to read the units, configs and systemd-analyze's JSON" >&2
  exit 1
fi

echo "systemd-analyze: $(systemd-analyze --version | head -n 1)"
pid1="$(cat /proc/1/comm 2>/dev/null || echo unknown)"
echo "PID 1 here is '$pid1': the checks are offline; no service is started"

failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
pass() { echo "ok: $*"; }

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
root="$tmp/root"
bin="$tmp/bin"
mkdir -p "$root" "$bin" "$tmp/no-cluster"
ln -s "$lower_bin" "$bin/relay-lower"
ln -s "$host_bin" "$bin/relay-host"
ln -s "$db_bin" "$bin/relay-db"
etc="$root/etc/robot-relay"
units="$root/etc/systemd/system"

sides=(host lower retention)

# How the checks below read a unit file: sections of keys, each key's assignments in order.
cat >"$tmp/unitfile.py" <<'PY'
def read(path):
    sections, section = {}, None
    for raw in open(path):
        line = raw.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("["):
            section = sections.setdefault(line.strip("[]"), {})
            continue
        key, _, value = line.partition("=")
        section.setdefault(key.strip(), []).append(value.strip())
    return sections


def last(sections, sec, key):
    values = sections.get(sec, {}).get(key)
    return None if values is None else values[-1]


def words(sections, sec, key):  # list settings: an empty assignment resets the list
    out = []
    for v in sections.get(sec, {}).get(key, []):
        out = [] if v == "" else out + v.split()
    return out


def seconds(span):  # a systemd time span of one unit ("5s", "15min", "1h"), None otherwise
    units = {"": 1, "s": 1, "sec": 1, "min": 60, "m": 60, "h": 3600, "hr": 3600}
    number = span.rstrip("abcdefghijklmnopqrstuvwxyz")
    suffix = span[len(number):]
    if not number.isdigit() or suffix not in units:
        return None
    return int(number) * units[suffix]
PY
export PYTHONPATH="$tmp${PYTHONPATH:+:$PYTHONPATH}"
units_of() {  # SIDE: the unit files it installs
  if [ "$1" = retention ]; then
    echo relay-retention.service relay-retention.timer
  else
    echo "relay-$1.service"
  fi
}

# --- 1. the install script --------------------------------------------------------------------
if ! out="$("$src/deploy/systemd/install" --root "$root" --bindir "$bin" all 2>&1)"; then
  echo "$out" >&2
  echo "FAIL: deploy/systemd/install --root $root --bindir $bin all" >&2
  exit 1
fi
pass "deploy/systemd/install all into a staging root"

if "$src/deploy/systemd/install" --root "$root" --bindir relative/bin lower >/dev/null 2>&1; then
  fail "install accepted a relative --bindir"
fi

# `both` is what it was before retention: host and lower, and nothing of retention.
mkdir -p "$tmp/root-both"
if out="$("$src/deploy/systemd/install" --root "$tmp/root-both" --bindir "$bin" both 2>&1)"; then
  b="$tmp/root-both/etc"
  if [ -f "$b/systemd/system/relay-host.service" ] && [ -f "$b/systemd/system/relay-lower.service" ] &&
    ! ls "$b/systemd/system/" "$b/robot-relay/" "$b/sysusers.d/" | grep -q retention; then
    pass "install both: relay-host and relay-lower, no retention"
  else
    ls -R "$b" >&2
    fail "install both did not install exactly relay-host and relay-lower"
  fi
else
  echo "$out" >&2
  fail "deploy/systemd/install --root $tmp/root-both --bindir $bin both"
fi

mode_of() { stat -c %a "$1" 2>/dev/null; }
as_root=false
[ "$(id -u)" -eq 0 ] && as_root=true
sysusers=false
command -v systemd-sysusers >/dev/null && sysusers=true

for side in "${sides[@]}"; do
  user="robot-relay-$side"
  for u in $(units_of "$side"); do
    unit="$units/$u"
    [ "$(mode_of "$unit")" = 644 ] || fail "$unit: mode $(mode_of "$unit"), expected 644"
    grep -q '@BINDIR@' "$unit" && fail "$unit: @BINDIR@ left in it"
  done
  configs=("$etc/relay-$side.env")
  [ "$side" = retention ] || configs+=("$etc/relay-$side.json")
  for f in "${configs[@]}"; do
    [ "$(mode_of "$f")" = 640 ] || fail "$f: mode $(mode_of "$f"), expected 640"
  done
  [ "$side" = retention ] && [ -e "$etc/relay-retention.json" ] && fail "install made a relay-retention.json"
  if $sysusers && $as_root; then
    entry="$(awk -F: -v n="$user" '$1 == n' "$root/etc/passwd")"
    if [ -z "$entry" ]; then
      fail "no $user in the staging root's /etc/passwd"
    else
      IFS=: read -r _ _ uid gid _ home shell <<<"$entry"
      [ "$shell" = /usr/sbin/nologin ] || fail "$user: login shell $shell"
      [ "$uid" -lt 1000 ] || fail "$user: uid $uid is not a system uid"
      [ "$home" = /nonexistent ] || fail "$user: home $home"
      if $as_root; then
        for f in "${configs[@]}"; do
          [ "$(stat -c %u:%g "$f")" = "0:$gid" ] || fail "$f: owner $(stat -c %u:%g "$f"), expected 0:$gid"
        done
      fi
      pass "$user: system user (uid $uid) without a login shell"
    fi
  else
    echo "note: not root or no systemd-sysusers here: the users are not made, not checked"
  fi
done
for d in "$etc" "$etc/keys" "$etc/tls"; do
  [ "$(mode_of "$d")" = 755 ] || fail "$d: mode $(mode_of "$d"), expected 755"
done

# A second run keeps edited configs and rewrites the units.
echo '{"robot_id": 5}' >"$etc/relay-lower.json.edited"
cp "$etc/relay-lower.json" "$tmp/relay-lower.json.orig"
cp "$etc/relay-lower.json.edited" "$etc/relay-lower.json"
if out="$("$src/deploy/systemd/install" --root "$root" --bindir "$bin" lower 2>&1)" &&
  cmp -s "$etc/relay-lower.json" "$etc/relay-lower.json.edited"; then
  pass "a second install keeps the edited relay-lower.json"
else
  echo "$out" >&2
  fail "a second install did not keep the edited relay-lower.json"
fi
cp "$tmp/relay-lower.json.orig" "$etc/relay-lower.json"
rm -f "$etc/relay-lower.json.edited"
cp "$etc/relay-retention.env" "$tmp/relay-retention.env.orig"
sed 's/^RELAY_KEEP_DAYS=.*/RELAY_KEEP_DAYS=400/' "$tmp/relay-retention.env.orig" >"$etc/relay-retention.env"
cp "$etc/relay-retention.env" "$tmp/relay-retention.env.edited"
if out="$("$src/deploy/systemd/install" --root "$root" --bindir "$bin" retention 2>&1)" &&
  cmp -s "$etc/relay-retention.env" "$tmp/relay-retention.env.edited"; then
  pass "a second install keeps the edited relay-retention.env"
else
  echo "$out" >&2
  fail "a second install did not keep the edited relay-retention.env"
fi
cp "$tmp/relay-retention.env.orig" "$etc/relay-retention.env"
cmp -s "$etc/relay-lower.json" "$src/deploy/systemd/relay-lower.json" ||
  fail "the installed relay-lower.json is not deploy/systemd/relay-lower.json"
cmp -s "$etc/relay-host.json" "$src/deploy/systemd/relay-host.json" ||
  fail "the installed relay-host.json is not deploy/systemd/relay-host.json"

# --- 2. systemd-analyze verify ----------------------------------------------------------------
verify() {  # UNIT...: prints what systemd-analyze verify says, returns its status
  systemd-analyze verify --man=no --recursive-errors=no "$@" 2>&1
}

# First prove it reports what we look for here: an unknown key and a missing executable.
mkdir -p "$tmp/canary"
sed -e "s|^ExecStart=[^ ]*|ExecStart=$tmp/no-such-binary|" -e 's|^\[Service\]$|[Service]\nNoSuchSetting=yes|' \
  "$units/relay-lower.service" >"$tmp/canary/relay-lower.service"
canary="$(verify "$tmp/canary/relay-lower.service")"
if grep -q "Unknown key 'NoSuchSetting'" <<<"$canary" && grep -q "not executable" <<<"$canary"; then
  pass "systemd-analyze verify reports an unknown key and a missing executable here"
else
  echo "$canary" >&2
  fail "systemd-analyze verify did not report a broken unit: its silence below would prove nothing"
fi
# And in a timer: an unknown key and a calendar that does not parse.
sed -e 's|^\[Timer\]$|[Timer]\nNoSuchSetting=yes|' -e 's|^OnCalendar=.*|OnCalendar=dayly|' \
  "$units/relay-retention.timer" >"$tmp/canary/relay-retention.timer"
cp "$units/relay-retention.service" "$tmp/canary/"
canary="$(verify "$tmp/canary/relay-retention.timer")"
if grep -q "Unknown key 'NoSuchSetting'" <<<"$canary" && grep -q "calendar specification" <<<"$canary"; then
  pass "systemd-analyze verify reports an unknown key and a bad calendar in a timer here"
else
  echo "$canary" >&2
  fail "systemd-analyze verify did not report a broken timer: its silence below would prove nothing"
fi

for side in "${sides[@]}"; do
  unit_files=()
  for u in $(units_of "$side"); do unit_files+=("$units/$u"); done
  said="$(verify "${unit_files[@]}")"
  status=$?
  about="$(grep -E "relay-$side|robot-relay|$units" <<<"$said")"
  other="$(grep -vE "relay-$side|robot-relay|$units" <<<"$said" | grep -v '^$')"
  [ -n "$other" ] && echo "note: systemd-analyze verify said, not about relay-$side.service:" && echo "$other"
  if [ $status -ne 0 ] || [ -n "$about" ]; then
    echo "$said" >&2
    fail "systemd-analyze verify $(units_of "$side") (exit $status)"
  else
    exe="relay-$side"
    [ "$side" = retention ] && exe=relay-db
    pass "systemd-analyze verify $(units_of "$side"): nothing to say, ExecStart $bin/$exe"
  fi
done

# --- 3. the hardening -------------------------------------------------------------------------
for side in "${sides[@]}"; do
  unit="$units/relay-$side.service"
  if python3 - "$unit" "$side" "$bin" <<'PY'; then
import sys

import unitfile

unit, side, bindir = sys.argv[1:4]
sections = unitfile.read(unit)
last = lambda sec, key: unitfile.last(sections, sec, key)
words = lambda sec, key: unitfile.words(sections, sec, key)

problems = []
def want(sec, key, value):
    got = last(sec, key)
    if got != value:
        problems.append(f"[{sec}] {key}={value!r} expected, found {got!r}")

def want_span(sec, key, low, high):  # seconds
    got = last(sec, key) or ""
    n = unitfile.seconds(got)
    if n is None or not low <= n <= high:
        problems.append(f"[{sec}] {key}={got!r}: expected {low} s to {high} s")

user = f"robot-relay-{side}"
want("Service", "User", user)
want("Service", "Group", user)
want("Service", "Restart", "on-failure")
want("Service", "RestartPreventExitStatus", "2")
want("Service", "EnvironmentFile", f"/etc/robot-relay/relay-{side}.env")
if side == "retention":
    # Daily, from the timer: a oneshot whose retries are minutes apart and whose run is bounded
    # (a oneshot has no start timeout by default), and whose arguments come from the env file.
    want("Service", "Type", "oneshot")
    want("Service", "ExecStart", f"{bindir}/relay-db retention --keep-days ${{RELAY_KEEP_DAYS}}"
                                 " --ahead-days ${RELAY_AHEAD_DAYS}")
    want_span("Service", "RestartSec", 60, 3600)
    want_span("Service", "TimeoutStartSec", 60, 6 * 3600)
else:
    command = f"{bindir}/relay-{side}" + (" run" if side == "host" else "")
    want("Service", "ExecStart", f"{command} --config /etc/robot-relay/relay-{side}.json")
    want_span("Service", "RestartSec", 1, 60)
for key, value in [("NoNewPrivileges", "yes"), ("ProtectSystem", "strict"),
                   ("ProtectHome", "yes"), ("PrivateTmp", "yes"),
                   ("ProtectKernelTunables", "yes"), ("ProtectKernelModules", "yes"),
                   ("ProtectKernelLogs", "yes"), ("ProtectControlGroups", "yes"),
                   ("ProtectClock", "yes"), ("ProtectHostname", "yes"),
                   ("RestrictNamespaces", "yes"), ("LockPersonality", "yes"),
                   ("MemoryDenyWriteExecute", "yes"), ("RestrictRealtime", "yes"),
                   ("RestrictSUIDSGID", "yes"), ("SystemCallArchitectures", "native"),
                   ("CapabilityBoundingSet", ""), ("AmbientCapabilities", ""),
                   ("DevicePolicy", "closed")]:
    want("Service", key, value)
families = {"AF_UNIX", "AF_INET", "AF_INET6"}
if side == "lower":
    families |= {"AF_CAN", "AF_NETLINK"}
    want("Service", "SupplementaryGroups", "dialout")
    allowed = sections.get("Service", {}).get("DeviceAllow", [])
    for device in ("char-ttyACM rw", "char-ttyUSB rw"):
        if device not in allowed:
            problems.append(f"DeviceAllow={device} missing")
elif side == "host":
    want("Service", "SupplementaryGroups", "video")
else:
    # relay-db opens no device and needs no group: no device nodes at all.
    want("Service", "PrivateDevices", "yes")
    want("Service", "ProcSubset", "pid")
    for key in ("SupplementaryGroups", "DeviceAllow"):
        if words("Service", key):
            problems.append(f"{key}={' '.join(words('Service', key))}: relay-db needs none")
got_families = set(words("Service", "RestrictAddressFamilies"))
if got_families != families:
    problems.append(f"RestrictAddressFamilies {sorted(got_families)}, expected {sorted(families)}")
for key in ("After", "Wants"):
    if "network-online.target" not in words("Unit", key):
        problems.append(f"[Unit] {key}= lacks network-online.target")
if side == "retention":
    # Started by relay-retention.timer only: enabling the service itself would mean nothing.
    if "Install" in sections:
        problems.append("an [Install] section: the timer is what gets enabled")
elif "multi-user.target" not in words("Install", "WantedBy"):
    problems.append("[Install] WantedBy=multi-user.target missing")
for p in problems:
    print(f"relay-{side}.service: {p}", file=sys.stderr)
sys.exit(1 if problems else 0)
PY
    if [ "$side" = retention ]; then
      pass "relay-retention.service: oneshot, user, retries, environment, sandbox without devices as required"
    else
      pass "relay-$side.service: user, restart, environment, sandbox and address families as required"
    fi
  else
    fail "relay-$side.service: settings as written (above)"
  fi

  # As systemd reads them. Every one of these must be rated "set" (no exposure).
  if ! json="$(systemd-analyze security --offline=true --json=short "$unit" 2>"$tmp/security.err")"; then
    cat "$tmp/security.err" >&2
    fail "systemd-analyze security --offline=true relay-$side.service"
    continue
  fi
  if python3 -c '
import json, sys
side = sys.argv[1]
rated = {e["json_field"]: e for e in json.loads(sys.stdin.read())}
need = ["NoNewPrivileges", "ProtectSystem", "ProtectHome", "PrivateTmp", "ProtectKernelTunables",
        "ProtectKernelModules", "ProtectKernelLogs", "ProtectControlGroups", "ProtectClock",
        "ProtectHostname", "ProtectProc", "LockPersonality", "MemoryDenyWriteExecute",
        "RestrictRealtime", "RestrictSUIDSGID", "SystemCallArchitectures", "UserOrDynamicUser",
        "AmbientCapabilities", "KeyringMode", "RemoveIPC", "UMask", "PrivateMounts",
        "RestrictAddressFamilies_AF_PACKET",
        "SystemCallFilter_privileged", "SystemCallFilter_mount", "SystemCallFilter_module",
        "SystemCallFilter_raw_io", "SystemCallFilter_debug", "SystemCallFilter_reboot"]
need += [f for f in rated if f.startswith("RestrictNamespaces_") or f.startswith("CapabilityBoundingSet_")]
if side != "lower":  # relay-lower needs AF_CAN, which systemd counts among the "exotic" families
    need += ["RestrictAddressFamilies_AF_NETLINK", "RestrictAddressFamilies_OTHER"]
if side == "retention":  # no device and no group for it
    need += ["PrivateDevices", "ProcSubset"]
missing = [f for f in need if f not in rated or rated[f]["set"] is not True]
for f in missing:
    label = rated[f]["name"] if f in rated else f + " (not rated at all)"
    print(f"relay-{side}.service: systemd rates {label} as not set", file=sys.stderr)
sys.exit(1 if missing else 0)' "$side" <<<"$json"; then
    pass "relay-$side.service: systemd-analyze security --offline rates every required setting as set"
  else
    fail "relay-$side.service: hardening as systemd reads it (above)"
  fi
  exposure="$(systemd-analyze security --offline=true "$unit" 2>/dev/null |
    sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p')"
  if systemd-analyze security --offline=true --threshold=25 "$unit" >/dev/null 2>&1; then
    pass "relay-$side.service: overall exposure $exposure (at most 2.5 of 10)"
  else
    fail "relay-$side.service: overall exposure $exposure, above 2.5 of 10"
  fi
done

# The timer: daily, a missed run made up at boot, spread by a random delay.
timer="$units/relay-retention.timer"
if python3 - "$timer" <<'PY'; then
import sys

import unitfile

sections = unitfile.read(sys.argv[1])
timer = sections.get("Timer", {})
problems = []
if timer.get("OnCalendar") != ["daily"]:
    problems.append(f"OnCalendar= {timer.get('OnCalendar')}, expected exactly one: daily")
if unitfile.last(sections, "Timer", "Persistent") != "true":
    problems.append(f"Persistent={unitfile.last(sections, 'Timer', 'Persistent')!r}, expected 'true'")
for key, low, high in (("RandomizedDelaySec", 60, 6 * 3600), ("AccuracySec", 1, 3600)):
    got = unitfile.last(sections, "Timer", key) or ""
    n = unitfile.seconds(got)
    if n is None or not low <= n <= high:
        problems.append(f"{key}={got!r}: expected {low} s to {high} s")
for key in ("OnBootSec", "OnStartupSec", "OnActiveSec", "OnUnitActiveSec", "OnUnitInactiveSec"):
    if key in timer:
        problems.append(f"{key}= as well: the schedule is OnCalendar= alone")
if unitfile.last(sections, "Timer", "Unit") not in (None, "relay-retention.service"):
    problems.append(f"Unit={unitfile.last(sections, 'Timer', 'Unit')}: expected relay-retention.service")
if "timers.target" not in unitfile.words(sections, "Install", "WantedBy"):
    problems.append("[Install] WantedBy=timers.target missing")
for p in problems:
    print(f"relay-retention.timer: {p}", file=sys.stderr)
sys.exit(1 if problems else 0)
PY
  pass "relay-retention.timer: OnCalendar=daily, Persistent=true, a randomized delay, WantedBy=timers.target"
else
  fail "relay-retention.timer: settings as written (above)"
fi
calendar="$(sed -n 's/^OnCalendar=//p' "$timer" | tail -n 1)"
normalized="$(systemd-analyze calendar "$calendar" 2>&1 | sed -n 's/^ *Normalized form: //p')"
if [ "$normalized" = "*-*-* 00:00:00" ]; then
  pass "relay-retention.timer: systemd reads OnCalendar=$calendar as $normalized"
else
  systemd-analyze calendar "$calendar" >&2
  fail "relay-retention.timer: OnCalendar=$calendar reads as '$normalized', expected '*-*-* 00:00:00'"
fi

# --- 4. the example configs through the real loaders ------------------------------------------
if ! "$keys_bin" generate --id host1 --out "$etc/keys" >/dev/null; then
  fail "relay-keys generate --id host1"
fi

# The unit's ExecStart as an argument list, /etc/robot-relay moved into the staging root.
exec_start() {  # SIDE
  python3 - "$units/relay-$1.service" "$etc" <<'PY'
import shlex, sys
unit, etc = sys.argv[1:3]
line = [l for l in open(unit) if l.startswith("ExecStart=")][-1]
for arg in shlex.split(line[len("ExecStart="):]):
    print(etc + arg[len("/etc/robot-relay"):] if arg.startswith("/etc/robot-relay/") else arg)
PY
}

run_daemon() {  # LOG CMD...: with no $RELAY_DB and no embedded cluster; prints the exit status
  local log="$1"
  shift
  env -u RELAY_DB RELAY_PG_DIR="$tmp/no-cluster" timeout 20 "$@" >"$log" 2>&1 </dev/null
  echo $?
}

for side in host lower; do
  mapfile -t cmd < <(exec_start "$side")
  status="$(run_daemon "$tmp/$side.log" "${cmd[@]}")"
  if [ "$status" = 1 ] && grep -q "no database given" "$tmp/$side.log"; then
    pass "relay-$side accepts relay-$side.json and its key file, and stops only for want of a database"
  else
    cat "$tmp/$side.log" >&2
    fail "relay-$side ${cmd[*]:1}: exit $status, expected 1 with \"no database given\""
  fi

  # The loader refuses an unknown key, so acceptance above means something.
  python3 -c 'import json, sys; c = json.load(open(sys.argv[1])); c["no_such_key"] = 1; json.dump(c, open(sys.argv[2], "w"))' \
    "$etc/relay-$side.json" "$etc/bad-$side.json"
  bad=("${cmd[@]}")
  for i in "${!bad[@]}"; do
    [ "${bad[i]}" = "$etc/relay-$side.json" ] && bad[i]="$etc/bad-$side.json"
  done
  status="$(run_daemon "$tmp/bad-$side.log" "${bad[@]}")"
  if [ "$status" = 2 ] && grep -q "no_such_key" "$tmp/bad-$side.log"; then
    pass "relay-$side refuses a config with an unknown key (exit 2)"
  else
    cat "$tmp/bad-$side.log" >&2
    fail "relay-$side with an unknown config key: exit $status, expected 2 naming it"
  fi
  rm -f "$etc/bad-$side.json"
done

# The env files: a TLS DSN whose certificate and key are the login's (RELAY_DB only, and for
# retention the days kept and made ahead).
for side in "${sides[@]}"; do
  if ! dsn="$(python3 - "$etc/relay-$side.env" "$side" <<'PY'
import shlex, sys
path, side = sys.argv[1:3]
env = {}
for line in open(path):
    line = line.strip()
    if not line or line.startswith("#"):
        continue
    key, _, value = line.partition("=")
    env[key] = " ".join(shlex.split(value))  # systemd's quoting: one double-quoted value
expected = ["RELAY_DB"]
if side == "retention":
    expected += ["RELAY_KEEP_DAYS", "RELAY_AHEAD_DAYS"]
if sorted(env) != sorted(expected):
    sys.exit(f"{path}: sets {sorted(env)}, expected {sorted(expected)}")
if side == "retention":
    for key, low, high in (("RELAY_KEEP_DAYS", 1, 100000), ("RELAY_AHEAD_DAYS", 0, 366)):
        if not env[key].isdigit() or not low <= int(env[key]) <= high:
            sys.exit(f"{path}: {key}={env[key]!r}, expected a whole number from {low} to {high}")
dsn = dict(item.split("=", 1) for item in env["RELAY_DB"].split())
login = dsn.get("user", "")
want = {"sslmode": "verify-full", "sslrootcert": "/etc/robot-relay/tls/ca.crt",
        "sslcert": f"/etc/robot-relay/tls/{login}.crt", "sslkey": f"/etc/robot-relay/tls/{login}.key"}
bad = [f"{k}={dsn.get(k)!r} (expected {v!r})" for k, v in want.items() if dsn.get(k) != v]
if not login or "password" in dsn or bad:
    sys.exit(f"{path}: " + ("; ".join(bad) or "no user, or a password"))
print(env["RELAY_DB"])
PY
)"; then
    fail "relay-$side.env (above)"
    continue
  fi
  if [ "$side" = retention ]; then
    pass "relay-retention.env: RELAY_DB as above, RELAY_KEEP_DAYS and RELAY_AHEAD_DAYS"
    retention_dsn="$dsn"
    continue
  fi
  pass "relay-$side.env: RELAY_DB with sslmode=verify-full and the login's certificate and key"
  if [ "$side" = lower ]; then
    # relay-lower takes the DSN from $RELAY_DB: it gets past resolving the database (which,
    # without it, stops it as above) and checking the DSN's TLS files to opening the CAN
    # adapter, here one that does not exist. The files are stand-ins in the staging root.
    login="$(sed -n 's/.*user=\([^ ]*\).*/\1/p' <<<"$dsn")"
    echo "stand-in" >"$etc/tls/ca.crt"
    echo "stand-in" >"$etc/tls/$login.crt"
    (umask 077 && echo "stand-in" >"$etc/tls/$login.key")
    mapfile -t cmd < <(exec_start lower)
    env RELAY_DB="${dsn//\/etc\/robot-relay\//$etc/}" RELAY_PG_DIR="$tmp/no-cluster" timeout 20 "${cmd[@]}" \
      --can "slcan:$tmp/no-adapter@500000" >"$tmp/lower-env.log" 2>&1 </dev/null
    status=$?
    if [ "$status" = 1 ] && grep -q "cannot open $tmp/no-adapter" "$tmp/lower-env.log" &&
      ! grep -q "no database given" "$tmp/lower-env.log"; then
      pass "relay-lower takes the DSN of relay-lower.env from \$RELAY_DB"
    else
      cat "$tmp/lower-env.log" >&2
      fail "relay-lower with RELAY_DB from relay-lower.env: exit $status, expected 1 at the CAN adapter"
    fi
  fi
done

# --- 5. relay-retention.env through relay-db -------------------------------------------------
# The unit's command as systemd runs it: its Environment= lines, then relay-retention.env over
# them (NAME=VALUE arguments over both), ${NAME} in ExecStart replaced by exactly one argument
# (empty when unset). Prints "env NAME=VALUE" and "arg WORD" lines.
retention_command() {  # NAME=VALUE...
  python3 - "$units/relay-retention.service" "$etc/relay-retention.env" "$@" <<'PY'
import re, shlex, sys

import unitfile

unit, env_file, overrides = sys.argv[1], sys.argv[2], sys.argv[3:]
sections = unitfile.read(unit)
env = {}
for value in sections["Service"].get("Environment", []):
    for assignment in shlex.split(value):
        key, _, v = assignment.partition("=")
        env[key] = v
for line in open(env_file):
    line = line.strip()
    if line and not line.startswith("#"):
        key, _, v = line.partition("=")
        env[key] = " ".join(shlex.split(v))
for assignment in overrides:
    key, _, v = assignment.partition("=")
    env[key] = v
args = []
for word in shlex.split(unitfile.last(sections, "Service", "ExecStart")):
    if re.search(r"\$[A-Za-z_]", re.sub(r"\$\{\w+\}", "", word)):
        sys.exit(f"ExecStart word {word!r}: $NAME unbraced (split at blanks): use ${{NAME}}")
    for name in re.findall(r"\$\{(\w+)\}", word):
        if name not in env:
            sys.exit(f"ExecStart uses ${{{name}}}, which neither relay-retention.env nor "
                     "Environment= sets: systemd would pass an empty argument")
    args.append(re.sub(r"\$\{(\w+)\}", lambda m: env[m.group(1)], word))
for key, v in env.items():
    print(f"env {key}={v}")
for a in args:
    print(f"arg {a}")
PY
}

# LOG NAME=VALUE...: runs it in an environment of only that (and PATH), as systemd would; sets
# $status (255: the command could not be made, said above).
run_retention() {
  local log="$1" kind value
  shift
  local envs=() args=()
  if ! retention_command "$@" >"$tmp/retention-command"; then
    status=255
    return
  fi
  while IFS=' ' read -r kind value; do
    case "$kind" in
      env) envs+=("$value") ;;
      arg) args+=("$value") ;;
    esac
  done <"$tmp/retention-command"
  env -i PATH="$PATH" "${envs[@]}" timeout 40 "${args[@]}" >"$log" 2>&1 </dev/null
  status=$?
}

if [ -n "${retention_dsn:-}" ]; then
  login="$(sed -n 's/.*user=\([^ ]*\).*/\1/p' <<<"$retention_dsn")"
  # The env file's DSN, unreachable: the connection goes to a closed port here (hostaddr= wins
  # over resolving host=, and the later port= over the earlier); everything else as written.
  port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  unreachable="$retention_dsn hostaddr=127.0.0.1 port=$port"
  run_retention "$tmp/retention.log" "RELAY_DB=$unreachable"
  if [ "$status" = 1 ] && grep -q "cannot connect to .*user=$login" "$tmp/retention.log" &&
    grep -q "port=$port" "$tmp/retention.log" && ! grep -q "no database given" "$tmp/retention.log"; then
    pass "relay-retention's command with relay-retention.env gets past its options, fails at connecting (exit 1)"
  else
    cat "$tmp/retention-command" "$tmp/retention.log" >&2
    fail "relay-retention's command with relay-retention.env: exit $status, expected 1 connecting as $login"
  fi

  # A usage error is exit 2 and one line: the unit's RestartPreventExitStatus=2 stops retrying.
  for case in "RELAY_KEEP_DAYS=0:keep-days.*got 0" "RELAY_KEEP_DAYS=:keep-days" \
    "RELAY_AHEAD_DAYS=367:ahead-days.*got 367"; do
    assignment="${case%%:*}"
    said="${case#*:}"
    run_retention "$tmp/retention-bad.log" "RELAY_DB=$unreachable" "$assignment"
    if [ "$status" = 2 ] && [ "$(wc -l <"$tmp/retention-bad.log")" -eq 1 ] &&
      grep -q -- "$said" "$tmp/retention-bad.log"; then
      pass "relay-retention's command with $assignment: exit 2, one line: $(cat "$tmp/retention-bad.log")"
    else
      cat "$tmp/retention-bad.log" >&2
      fail "relay-retention's command with $assignment: exit $status, expected 2, one line matching '$said'"
    fi
  done
else
  echo "note: relay-retention.env failed its check above: relay-retention.service's command is not run"
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all checks passed (offline: no service was started)"
