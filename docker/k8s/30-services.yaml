# glint-nodes: the StatefulSet's governing Service, headless: each pod gets a stable DNS name
# (glint-0.glint-nodes.glint.svc), ready or not.
apiVersion: v1
kind: Service
metadata:
  name: glint-nodes
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/name: glint
    app.kubernetes.io/component: node
  ports:
    - name: gateway
      port: 8090
      targetPort: gateway
---
# glint: the ready pods' gateways, for the Ingress (which hashes on the document over their
# endpoints: ingress.yaml) and for clients inside the cluster.
apiVersion: v1
kind: Service
metadata:
  name: glint
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: glint
    app.kubernetes.io/component: node
  ports:
    - name: gateway
      port: 8090
      targetPort: gateway
---
# One Service per pod, for its advertised URL, https://HOST/nodes/glint-N (the Ingress routes
# /nodes/glint-N/ here). Ready or not: a pod that still owns documents is reached as long as it
# runs. More replicas: one more of these, and its two paths in ingress.yaml.
apiVersion: v1
kind: Service
metadata:
  name: glint-0
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
spec:
  selector:
    app.kubernetes.io/name: glint
    statefulset.kubernetes.io/pod-name: glint-0
  publishNotReadyAddresses: true
  ports:
    - name: gateway
      port: 8090
      targetPort: gateway
---
apiVersion: v1
kind: Service
metadata:
  name: glint-1
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
spec:
  selector:
    app.kubernetes.io/name: glint
    statefulset.kubernetes.io/pod-name: glint-1
  publishNotReadyAddresses: true
  ports:
    - name: gateway
      port: 8090
      targetPort: gateway
---
apiVersion: v1
kind: Service
metadata:
  name: glint-2
  namespace: glint
  labels:
    app.kubernetes.io/name: glint
spec:
  selector:
    app.kubernetes.io/name: glint
    statefulset.kubernetes.io/pod-name: glint-2
  publishNotReadyAddresses: true
  ports:
    - name: gateway
      port: 8090
      targetPort: gateway
