# systemd units for relay-host and relay-lower, checked with systemd-analyze verify.
# The units of deploy/systemd, installed by deploy/systemd/install into a staging root with these
# binaries, checked offline (systemd-analyze verify and security --offline, no service started),
# and the example configs run through the binaries' own config loaders. Skips (77) without
# systemd-analyze (Debian package systemd).
add_test(NAME systemd_units
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd_units_test.sh ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:relay-lower> $<TARGET_FILE:relay-host> $<TARGET_FILE:relay-keys>)
set_tests_properties(systemd_units PROPERTIES LABELS deploy TIMEOUT 120 SKIP_RETURN_CODE 77)
