# The gateway beside glint in each pod: ONE port, 8090, for both of glint's listeners (/ws/ to
# the WebSocket on 8081, the rest to REST on 8080). The ingress controller's consistent hash
# puts each endpoint on its ring by ADDRESS:PORT (ingress-nginx's balancer/chash.lua), as
# nginx's does by host and port: two Services, one per listener, would be two rings, and a
# document's WebSocket and REST could go to two pods. Through one port they go to one pod.
#
# It also strips /nodes/POD-NAME/ from an advertised URL's requests (the Ingress sends those to
# that pod only), holds the controller's keepalive connections (cpp-httplib would spend a thread
# on each), and lets a request body up to 32 MiB through, as docker/nginx.d/http.conf does. The
# client-facing limits (timeouts, header sizes, rates) are the controller's:
# controller/ingress-nginx-configmap.yaml and the Ingresses' annotations.
apiVersion: v1
kind: ConfigMap
metadata:
  name: glint-gateway
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
data:
  nginx.conf: |
    # Runs as the image's user nginx (101) on a read-only root: pid and temporary files in /tmp.
    worker_processes 2;   # not auto: that would be the node's cores, not the pod's
    pid /tmp/nginx.pid;
    error_log /dev/stderr crit;   # below crit, lines carry the request line and its ?token=

    events {
        worker_connections 8192;
    }

    http {
        client_body_temp_path /tmp/client_body;
        proxy_temp_path /tmp/proxy;
        fastcgi_temp_path /tmp/fastcgi;
        uwsgi_temp_path /tmp/uwsgi;
        scgi_temp_path /tmp/scgi;

        server_tokens off;
        access_log off;   # the controller logs each request, without its query string

        client_header_timeout 10s;
        client_body_timeout 10s;
        client_header_buffer_size 1k;
        large_client_header_buffers 4 16k;
        client_max_body_size 32m;
        client_body_buffer_size 1m;
        keepalive_timeout 60s;   # the controller's idle connections to this pod: here, not in glint

        map $http_upgrade $connection_upgrade {
            default upgrade;
            ''      close;
        }

        server {
            listen 8090;

            # One connection to glint per request, closed after it (Connection: close).
            proxy_http_version 1.1;
            proxy_connect_timeout 2s;
            proxy_set_header Host $http_host;   # X-Real-IP, X-Forwarded-*: the controller's

            # An advertised URL: the Ingress sent it to this pod; serve it as the path after it.
            location /nodes/ {
                rewrite ^/nodes/[^/]+(/.*)$ $1 last;
                return 404;
            }
            location /ws/ {
                proxy_set_header Host $http_host;
                proxy_set_header Upgrade $http_upgrade;
                proxy_set_header Connection $connection_upgrade;
                proxy_buffering off;
                proxy_read_timeout 1h;
                proxy_send_timeout 1h;
                proxy_pass http://127.0.0.1:8081;   # glint serve --ws-port
            }
            location = /ws {
                proxy_set_header Host $http_host;
                proxy_set_header Upgrade $http_upgrade;
                proxy_set_header Connection $connection_upgrade;
                proxy_buffering off;
                proxy_read_timeout 1h;
                proxy_send_timeout 1h;
                proxy_pass http://127.0.0.1:8081;
            }
            location / {
                proxy_read_timeout 115s;   # under the Ingress's 120 s
                proxy_pass http://127.0.0.1:8080;   # glint serve --port
            }
        }
    }
