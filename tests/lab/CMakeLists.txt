# Tests of the three-host lab (deploy/lab) and its TLS setup.
# Each script brings up its own lab (network namespaces, a PostgreSQL 15 cluster on TLS) and takes
# it down on exit; they need root and working `ip netns`, and skip (77) without them.
foreach(lab_test tls robot_isolation lifecycle)
  add_test(NAME lab_${lab_test}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${lab_test}.sh ${PROJECT_SOURCE_DIR}/deploy
            $<TARGET_FILE:relay-db>)
  set_tests_properties(lab_${lab_test} PROPERTIES SKIP_RETURN_CODE 77 LABELS lab TIMEOUT 300)
endforeach()
