# docker/ without a Docker engine: the Dockerfile runs the README's scripts, compose and nginx.conf
# agree with it, and (where nginx is installed) nginx.conf passes `nginx -t` and proxies REST,
# static files and the WebSocket upgrade to fake upstreams. Without nginx those parts skip.
add_test(NAME docker_files_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_docker_files.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(docker_files_test PROPERTIES LABELS server TIMEOUT 120)
