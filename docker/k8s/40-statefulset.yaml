# The nodes: 3 pods glint-0..glint-2, each glint serve (REST 8080, WebSocket 8081) and the
# gateway (8090, the only port Services use: 20-gateway-configmap.yaml says why). Its node id
# and advertised URL are its pod name; its documents are in PostgreSQL (10-secrets.yaml), so a
# pod keeps nothing of its own and a StatefulSet is for the names (glint-0, ... stay glint-0,
# ...), not for volumes.
#
# Sized at 2 cores and 2 GiB a node for now; docs/performance.md gives what a node carries.
# Image: docker/Dockerfile, built and pushed to a registry the cluster pulls from.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: glint
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
spec:
  serviceName: glint-nodes
  replicas: 3
  # The pods do not need each other to start (the owner token is a Secret, the schema is set up
  # in one transaction): start and replace them all at once.
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: glint
      app.kubernetes.io/component: node
  template:
    metadata:
      labels:
        app.kubernetes.io/name: glint
        app.kubernetes.io/component: node
    spec:
      # SIGTERM, then this long to finish (glint stops cleanly on SIGTERM: docs/protocol.md).
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        fsGroup: 10001          # the image's user glint: /data and the owner token readable
      affinity:
        podAntiAffinity:        # one node per machine where the cluster has the machines
          preferredDuringSchedulingIgnoredDuringExecution:
            - weight: 100
              podAffinityTerm:
                topologyKey: kubernetes.io/hostname
                labelSelector:
                  matchLabels:
                    app.kubernetes.io/name: glint
                    app.kubernetes.io/component: node
      containers:
        - name: glint
          image: registry.example.org/glint:latest   # docker/Dockerfile
          command: ["/opt/glint/build/cli/glint", "serve"]
          args:
            - --host
            - 0.0.0.0           # the pod's addresses: the gateway, and the kubelet's probes
            - --port
            - "8080"
            - --ws-port
            - "8081"
            - --data
            - /data             # the owner token (the Secret glint-owner)
            - --store
            - $(GLINT_STORE)
            - --node-id
            - $(POD_NAME)
            - --advertise-url
            - $(GLINT_PUBLIC_URL)/nodes/$(POD_NAME)
            - --lease-ms
            - "3000"
            - --origin
            - $(GLINT_PUBLIC_URL)
            - --public-ws-url
            - /ws
          env:
            - name: POD_NAME    # glint-0, glint-1, ...: the downward API
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: GLINT_PUBLIC_URL   # the origin browsers use: the Ingress's host, with TLS
              value: https://glint.example.org
            - name: GLINT_STORE
              valueFrom:
                secretKeyRef:
                  name: glint-postgres
                  key: url
            - name: PGPASSWORD  # libpq's, for the URL that names no password
              valueFrom:
                secretKeyRef:
                  name: glint-postgres
                  key: password
            - name: XDG_CACHE_HOME
              value: /tmp/glint-cache
          ports:
            - name: http
              containerPort: 8080
            - name: ws
              containerPort: 8081
          # Ready: answers REST. The pod leaves the Services' endpoints (and so the Ingress's
          # ring) within about 4 s of not answering; its documents then go to the next pod.
          readinessProbe:
            httpGet:
              path: /api/config
              port: http
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 2
          # Alive: generous (a minute of silence), so that a busy node is not restarted, which
          # would cost its clients their sessions; a node that hangs is restarted.
          livenessProbe:
            httpGet:
              path: /api/config
              port: http
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 6
          startupProbe:         # the first start builds the schema and the examples
            httpGet:
              path: /api/config
              port: http
            periodSeconds: 2
            failureThreshold: 60
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              memory: 2Gi
          securityContext:
            runAsUser: 10001
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
            - name: owner
              mountPath: /data/owner-token
              subPath: owner-token
              readOnly: true
            - name: tmp
              mountPath: /tmp
        - name: gateway
          image: nginx:1.22
          ports:
            - name: gateway
              containerPort: 8090
          # Ready: glint answers through it (the whole path the Ingress uses).
          readinessProbe:
            httpGet:
              path: /api/config
              port: gateway
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            tcpSocket:
              port: gateway
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests:
              cpu: 100m
              memory: 64Mi
            limits:
              memory: 256Mi
          securityContext:
            runAsUser: 101      # the image's user nginx
            readOnlyRootFilesystem: true
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: gateway-conf
              mountPath: /etc/nginx/nginx.conf
              subPath: nginx.conf
              readOnly: true
            - name: gateway-tmp
              mountPath: /tmp
      volumes:
        - name: data
          emptyDir: {}
        - name: tmp
          emptyDir: {}
        - name: gateway-tmp
          emptyDir: {}
        - name: owner
          secret:
            secretName: glint-owner
            defaultMode: 0440   # group 10001 (fsGroup) reads it
        - name: gateway-conf
          configMap:
            name: glint-gateway
