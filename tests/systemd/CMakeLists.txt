# systemd units for relay-host, relay-lower and the history retention (relay-retention.service
# and .timer, running relay-db), checked with systemd-analyze verify.
# The units of deploy/systemd, installed by deploy/systemd/install into a staging root with these
# binaries, checked offline (systemd-analyze verify and security --offline, no service started),
# and the example configs and relay-retention.env run through the binaries themselves. Skips
# (77) without systemd-analyze (Debian package systemd).
add_test(NAME systemd_units
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd_units_test.sh ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:relay-lower> $<TARGET_FILE:relay-host> $<TARGET_FILE:relay-keys>
          $<TARGET_FILE:relay-db>)
set_tests_properties(systemd_units PROPERTIES LABELS deploy TIMEOUT 120 SKIP_RETURN_CODE 77)
