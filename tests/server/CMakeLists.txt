include(${CMAKE_CURRENT_SOURCE_DIR}/unit.cmake OPTIONAL)
# Black-box tests of `glint serve`: each script starts its own server on free loopback ports
# with a fresh data folder and drives it over REST, WebSocket and raw sockets (label server).
# Debian's interpreter: it sees python3-websockets.
set(GLINT_SERVER_PYTHON /usr/bin/python3)

function(glint_server_test name script timeout)
  add_test(NAME ${name}
    COMMAND ${GLINT_SERVER_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${script}
            --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS server TIMEOUT ${timeout})
endfunction()

glint_server_test(server_collab_test test_collab.py 300)
glint_server_test(server_crash_test test_crash.py 240)
glint_server_test(server_bad_input_test test_bad_input.py 240)
glint_server_test(server_slow_client_test test_slow_client.py 240)
glint_server_test(server_http_hardening_test test_http_hardening.py 180)
glint_server_test(server_hostile_test test_hostile.py 300)
glint_server_test(server_identity_test test_identity.py 300)
glint_server_test(server_contract_test test_contract.py 180)
glint_server_test(server_review_test test_review.py 180)
glint_server_test(server_named_versions_test test_named_versions.py 240)
glint_server_test(server_webhooks_test test_webhooks.py 240)
glint_server_test(server_comments_test test_comments.py 240)
# Heavy ones (hundreds of ops, kill -9, latency measured): alone, so timings mean something.
set_tests_properties(server_collab_test server_crash_test server_slow_client_test
  PROPERTIES RUN_SERIAL TRUE)
