# Label cluster: the store suite on PostgreSQL (tests/server/unit.cmake) and the cluster of
# `glint serve` nodes behind nginx. The postgres fixture starts a throwaway PostgreSQL server
# (postgres_server.py: initdb in the build folder, as an unprivileged user when run as root) once
# for every test that requires it, and removes it afterwards.
set(GLINT_TEST_POSTGRES_DIR ${CMAKE_CURRENT_BINARY_DIR}/postgres)
add_test(NAME postgres_start
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/postgres_server.py start
          --dir ${GLINT_TEST_POSTGRES_DIR} --url-file ${GLINT_TEST_POSTGRES_FILE})
add_test(NAME postgres_stop
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/postgres_server.py stop
          --dir ${GLINT_TEST_POSTGRES_DIR} --url-file ${GLINT_TEST_POSTGRES_FILE})
set_tests_properties(postgres_start PROPERTIES FIXTURES_SETUP postgres LABELS cluster TIMEOUT 120)
set_tests_properties(postgres_stop PROPERTIES FIXTURES_CLEANUP postgres LABELS cluster TIMEOUT 60)
# Three `glint serve` nodes on one throwaway PostgreSQL behind docker/cluster/nginx.conf, with
# third-party clients through nginx: one owner per document, 20 kill -9 of an owner mid-edit
# (nothing acknowledged lost or doubled), an owner paused past its lease and fenced (about 4
# minutes: 20 failovers of a 3 s lease). Alone, so the failover times mean something.
add_test(NAME cluster_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_cluster.py
          --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR})
set_tests_properties(cluster_test PROPERTIES LABELS cluster TIMEOUT 900 RUN_SERIAL TRUE)
