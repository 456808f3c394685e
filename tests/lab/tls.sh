#!/usr/bin/env bash
# shellcheck source-path=SCRIPTDIR disable=SC1091
# TLS into the lab's database: each login gets in from its machine over TLS 1.3 with verify-full,
# its own certificate and its password; every way in without all three is refused.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh" "$@"

lab_up "$(random_name lt)"
echo "lab $LAB_NAME: subnet $LAB_SUBNET, db $LAB_ADDR_DB, dir $LAB_DIR"

# --- accepted: the DSNs of lab.json as they are
check_session() {  # ROLE DSN LOGIN FROM_ADDR
  local row
  row=$(on "$1" "$2" "SELECT current_user, s.ssl, s.version, s.cipher, s.client_dn, host(inet_client_addr())
                       FROM pg_stat_ssl s WHERE s.pid = pg_backend_pid()" -F ' ') \
    || fail "$3 from the $1 machine could not connect with verify-full"
  read -r user ssl version cipher dn from <<<"$row"
  [ "$user" = "$3" ] || fail "$3: session user is $user"
  [ "$ssl" = t ] || fail "$3: session is not TLS ($row)"
  [ "$version" = TLSv1.3 ] || fail "$3: TLS version $version, not TLSv1.3"
  [ "$dn" = "/CN=$3" ] || fail "$3: client certificate DN \"$dn\", not /CN=$3"
  [ "$from" = "$4" ] || fail "$3: came from $from, not the $1 machine's $4"
  ok "$3 from $1 ($from): verify-full, $version, cipher $cipher, client certificate $dn"
}
check_session host "$LAB_DSN_HOST" relay_host_login "$LAB_ADDR_HOST"
check_session robot "$LAB_DSN_ROBOT_1" relay_robot_1_login "$LAB_ADDR_ROBOT"
check_session host "$LAB_DSN_ANALYST" relay_analyst_login "$LAB_ADDR_HOST"

# Name-based verification: the certificate's DNS name with the address given apart.
by_name="host=$LAB_SERVER_NAME hostaddr=$LAB_ADDR_DB ${LAB_DSN_HOST#host=* }"
[ "$(on host "$by_name" 'SELECT 1')" = 1 ] || fail "verify-full by name $LAB_SERVER_NAME failed"
ok "verify-full by name: host=$LAB_SERVER_NAME hostaddr=$LAB_ADDR_DB accepted"

# --- refused
pki=$LAB_PKI
base="host=$LAB_ADDR_DB port=$LAB_PORT dbname=relay passfile=$LAB_DIR/pgpass"
tls="sslmode=verify-full sslrootcert=$pki/ca.crt"
host_cert="sslcert=$pki/relay_host_login.crt sslkey=$pki/relay_host_login.key"

expect_refused "plaintext TCP (sslmode=disable)" host "$base user=relay_host_login sslmode=disable" \
  'pg_hba.conf rejects connection .*no encryption'

# Another CA with the same name and a certificate with the right CN: trust is the key, not the name.
"$deploy/pki" ca "$scratch/other-ca" --cn "relay lab $LAB_NAME CA" >/dev/null
"$deploy/pki" client "$scratch/other-ca" relay_host_login >/dev/null
m=$(log_mark)
expect_refused "client certificate of another CA" host \
  "$base user=relay_host_login $tls sslcert=$scratch/other-ca/relay_host_login.crt sslkey=$scratch/other-ca/relay_host_login.key" \
  'unknown ca|certificate verify failed'
line=$(log_since "$m" 'could not accept SSL connection: certificate verify failed') \
  || fail "the server did not log a certificate verification failure for the other CA's certificate"
ok "  server: ${line#*LOG:  }"

"$deploy/pki" client "$pki" relay_host_login --name expired_host \
  --start 20200101000000Z --end 20200102000000Z >/dev/null
m=$(log_mark)
expect_refused "expired client certificate (2020-01-01..02)" host \
  "$base user=relay_host_login $tls sslcert=$pki/expired_host.crt sslkey=$pki/expired_host.key" \
  'certificate expired'
line=$(log_since "$m" 'could not accept SSL connection') || fail "the server did not log refusing the expired certificate"
ok "  server: ${line#*LOG:  }"

m=$(log_mark)
expect_refused "robot 2's certificate as relay_robot_1_login" robot \
  "$base user=relay_robot_1_login $tls sslcert=$pki/relay_robot_2_login.crt sslkey=$pki/relay_robot_2_login.key" \
  'authentication failed for user "relay_robot_1_login"'
line=$(log_since "$m" 'clientcert=verify-full\) failed for user "relay_robot_1_login": CN mismatch') \
  || fail "the server did not log the CN mismatch"
ok "  server: ${line#*LOG:  }"

expect_refused "no client certificate" host \
  "$base user=relay_host_login $tls sslcert=$scratch/none.crt sslkey=$scratch/none.key" \
  'requires a valid client certificate'

expect_refused "wrong server name (verify-full, host=wrong.name)" host \
  "host=wrong.name hostaddr=$LAB_ADDR_DB port=$LAB_PORT dbname=relay passfile=$LAB_DIR/pgpass user=relay_host_login $tls $host_cert" \
  'does not match host name "wrong.name"'

: > "$scratch/empty-pgpass"
chmod 600 "$scratch/empty-pgpass"
expect_refused "right certificate, wrong password" host \
  "host=$LAB_ADDR_DB port=$LAB_PORT dbname=relay passfile=$scratch/empty-pgpass password=wrong user=relay_host_login $tls $host_cert" \
  'password authentication failed for user "relay_host_login"'

expect_refused "TLS 1.2 (server's minimum is TLSv1.3)" host \
  "$base user=relay_host_login $tls $host_cert ssl_max_protocol_version=TLSv1.2" \
  'protocol version|unsupported protocol'

expect_refused "the superuser over the network" host "$base user=postgres $tls $host_cert" \
  'no pg_hba.conf entry for host .* user "postgres"'

# The server's own view of the rules: exactly the socket for postgres, plaintext rejected,
# hostssl scram with verify-full for each relay login.
rules=$(owner -F ' ' -c "SELECT type, array_to_string(database, ','), array_to_string(user_name, ','),
                                 coalesce(address, '-'), auth_method, coalesce(array_to_string(options, ','), '-')
                          FROM pg_hba_file_rules ORDER BY line_number")
echo "$rules" | sed 's/^/  pg_hba: /'
[ "$(echo "$rules" | grep -c '^hostssl relay relay_[a-z0-9_]*_login .* scram-sha-256 clientcert=verify-full$')" -eq 5 ] \
  || fail "pg_hba.conf does not hold one hostssl scram-sha-256 clientcert=verify-full line per login"
grep -qx 'hostnossl all all 0.0.0.0 reject -' <<<"$rules" || fail "pg_hba.conf has no hostnossl reject"
grep -qx 'local all postgres - trust -' <<<"$rules" || fail "pg_hba.conf has no local postgres line"
[ "$(echo "$rules" | wc -l)" -eq 7 ] || fail "pg_hba.conf has other rules"
settings=$(owner -c "SELECT string_agg(name || '=' || setting, ' ' ORDER BY name) FROM pg_settings
                     WHERE name IN ('ssl', 'ssl_min_protocol_version', 'password_encryption', 'listen_addresses')")
[ "$settings" = "listen_addresses=$LAB_ADDR_DB password_encryption=scram-sha-256 ssl=on ssl_min_protocol_version=TLSv1.3" ] \
  || fail "server settings: $settings"
ok "pg_hba.conf: 7 rules as intended; server: $settings"
echo "PASS: lab TLS"
