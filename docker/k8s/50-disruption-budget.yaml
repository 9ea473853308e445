# Drains and upgrades take one pod at a time: its documents move to the next pods on the ring,
# once each lease expires (at most --lease-ms), and its clients reconnect.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: glint
  namespace: glint
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: glint
      app.kubernetes.io/component: node
