# ingress-nginx in front (ingressClassName nginx), one origin, https://glint.example.org:
#   * glint: REST, the studio's files, and the advertised URLs' REST (/nodes/glint-N/);
#   * glint-ws: the WebSocket (/ws/{doc}, the old /ws) and the advertised URLs' (/nodes/glint-N/ws/),
#     apart for their hour-long timeouts (an annotation is per Ingress).
# Both hash on the document: upstream-hash-by "$glint_doc", the variable that the controller's
# ConfigMap defines (controller/ingress-nginx-configmap.yaml, http-snippet). Both go to the same
# Service port (glint:8090, the gateways), so to one ring: a document's WebSocket and REST reach
# the same pod. The rest of the single node's hardening: the controller's ConfigMap (timeouts,
# header sizes, body size, log) and the limits here (per client address: 20 REST requests a
# second with bursts of 40, 32 open, 16 WebSockets).
#
# What differs from docker/cluster/nginx.conf: the controller's consistent hash (Lua,
# balancer/chash.lua) keys its ring on each pod's ADDRESS:PORT and picks the same pod again on a
# retry, so it does not walk the ring past a dead pod (proxy-next-upstream would only ask the
# same pod again: left at the controller's default): a pod's documents move when the pod leaves
# the Service's endpoints (readiness, 40-statefulset.yaml), and a pod that comes back with a new
# address takes a new share of the ring.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: glint
  namespace: glint
  annotations:
    nginx.ingress.kubernetes.io/upstream-hash-by: "$glint_doc"
    nginx.ingress.kubernetes.io/proxy-body-size: "32m"
    nginx.ingress.kubernetes.io/proxy-request-buffering: "on"
    nginx.ingress.kubernetes.io/proxy-buffering: "on"
    nginx.ingress.kubernetes.io/proxy-read-timeout: "120"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "120"
    nginx.ingress.kubernetes.io/limit-rps: "20"
    nginx.ingress.kubernetes.io/limit-burst-multiplier: "2"
    nginx.ingress.kubernetes.io/limit-connections: "32"
spec:
  ingressClassName: nginx
  tls:
    - hosts: [glint.example.org]
      secretName: glint-tls
  rules:
    - host: glint.example.org
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: glint
                port:
                  name: gateway
          - path: /nodes/glint-0/
            pathType: Prefix
            backend:
              service:
                name: glint-0
                port:
                  name: gateway
          - path: /nodes/glint-1/
            pathType: Prefix
            backend:
              service:
                name: glint-1
                port:
                  name: gateway
          - path: /nodes/glint-2/
            pathType: Prefix
            backend:
              service:
                name: glint-2
                port:
                  name: gateway
---
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: glint-ws
  namespace: glint
  annotations:
    nginx.ingress.kubernetes.io/upstream-hash-by: "$glint_doc"
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"   # an idle studio stays connected
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-buffering: "off"
    nginx.ingress.kubernetes.io/limit-connections: "16"
spec:
  ingressClassName: nginx
  tls:
    - hosts: [glint.example.org]
      secretName: glint-tls
  rules:
    - host: glint.example.org
      http:
        paths:
          - path: /ws/
            pathType: Prefix
            backend:
              service:
                name: glint
                port:
                  name: gateway
          - path: /ws
            pathType: Exact
            backend:
              service:
                name: glint
                port:
                  name: gateway
          - path: /nodes/glint-0/ws/
            pathType: Prefix
            backend:
              service:
                name: glint-0
                port:
                  name: gateway
          - path: /nodes/glint-1/ws/
            pathType: Prefix
            backend:
              service:
                name: glint-1
                port:
                  name: gateway
          - path: /nodes/glint-2/ws/
            pathType: Prefix
            backend:
              service:
                name: glint-2
                port:
                  name: gateway
