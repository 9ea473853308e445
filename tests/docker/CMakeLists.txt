# docker/ without a Docker engine: the Dockerfile runs the README's scripts, compose and nginx.conf
# agree with it, and (where nginx is installed) nginx.conf passes `nginx -t` and proxies REST,
# static files and the WebSocket upgrade to fake upstreams. Without nginx those parts skip.
add_test(NAME docker_files_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_docker_files.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(docker_files_test PROPERTIES LABELS server TIMEOUT 120)
# nginx.conf as shipped, in front of a real `glint serve`, under slowloris, slow-body, stalled and
# header-flood attacks: REST and the WebSocket still answer and nginx cuts the attackers. About a
# minute (nginx's real 10 s timeouts) and 1500 sockets held at once: alone. Skips without nginx.
add_test(NAME nginx_slow_clients_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_nginx_slow_clients.py
          --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR})
set_tests_properties(nginx_slow_clients_test PROPERTIES LABELS server TIMEOUT 240 RUN_SERIAL TRUE)
# docker/cluster/ without a Docker engine: compose.yaml against nginx.conf and docs/deploy.md's
# flags; `nginx -t`; then its nginx in front of three fake nodes: a document's WebSocket and REST
# reach one node, a dead node's documents move (and no other), a POST is never sent to a second
# node. About 15 s. The running parts skip without nginx, the compose checks without PyYAML.
add_test(NAME nginx_cluster_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_nginx_cluster.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(nginx_cluster_test PROPERTIES LABELS cluster TIMEOUT 120)
# docker/k8s/ on paper: every manifest parses and is a real kind; the StatefulSet, its Services,
# probes, gateway and Ingresses agree on names and ports; glint's flags are docs/deploy.md's; the
# Ingresses hash on the variable the controller's ConfigMap defines, by docker/cluster's paths.
# Under a second; skips without PyYAML (`nginx -t` of the gateway, without nginx).
add_test(NAME k8s_manifests_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_k8s_manifests.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(k8s_manifests_test PROPERTIES LABELS cluster TIMEOUT 60)
