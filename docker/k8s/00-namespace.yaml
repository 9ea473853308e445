# Glint on Kubernetes, on paper (docs/deploy.md, "Kubernetes, on paper"): nothing here has run on
# a cluster; tests/docker/test_k8s_manifests.py checks that the files parse and agree with each
# other. `kubectl apply -f docker/k8s/` applies this folder in file order; controller/ and
# optional/ are applied on purpose, or not at all.
apiVersion: v1
kind: Namespace
metadata:
  name: glint
  labels:
    app.kubernetes.io/name: glint
