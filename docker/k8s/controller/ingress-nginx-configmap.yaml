# The ingress-nginx controller's ConfigMap (the name and namespace of its usual install; with
# Helm, put these keys under controller.config instead). Not applied by `kubectl apply -f
# docker/k8s/`: it is the controller's, shared with every other Ingress it serves; merge these
# keys into it.
#
# http-snippet defines $glint_doc, the key the Ingresses hash on (upstream-hash-by), from the
# same paths as docker/cluster/nginx.conf. Where a request names no document the key is
# $request_id, random: the controller's hash has no round-robin fallback for an empty key (it
# would send every list, config and file request to one pod), so a random key spreads them.
# The other keys are docker/nginx.d/http.conf's hardening in the controller's words.
apiVersion: v1
kind: ConfigMap
metadata:
  name: ingress-nginx-controller
  namespace: ingress-nginx
data:
  http-snippet: |
    map $uri $glint_doc {
        default                  $request_id;
        ~^/ws/([^/?]+)           $1;
        ~^/api/docs/([^/?]+)     $1;
    }
  client-header-timeout: "10"
  client-body-timeout: "10"
  client-header-buffer-size: "1k"
  large-client-header-buffers: "4 16k"
  client-body-buffer-size: "1m"
  proxy-body-size: "32m"
  server-tokens: "false"
  max-worker-connections: "16384"
  max-worker-open-files: "40000"
  limit-req-status-code: "429"
  limit-conn-status-code: "429"
  # $uri, never $request or $request_uri: REST accepts ?token=, a capability.
  log-format-upstream: '$remote_addr [$time_local] "$request_method $uri $server_protocol" $status $body_bytes_sent $request_time upstream=$upstream_addr/$upstream_status/$upstream_response_time "$http_user_agent"'
  error-log-level: crit
