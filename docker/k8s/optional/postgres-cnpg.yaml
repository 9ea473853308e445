# OPTIONAL: PostgreSQL in the cluster, run by the CloudNativePG operator (which must be installed:
# it owns the Cluster kind). Use this or a managed PostgreSQL (its URL in 10-secrets.yaml), not
# both; `kubectl apply -f docker/k8s/` does not apply this folder.
#
# Three instances, one primary. The operator makes the database glint, owned by the role glint,
# and the Secret glint-pg-app (its keys include username and password); glint reaches the
# primary through the Service glint-pg-rw. So glint-postgres (10-secrets.yaml) becomes:
#   url: postgresql://glint@glint-pg-rw.glint.svc:5432/glint
#   password: the `password` of glint-pg-app (or point PGPASSWORD's secretKeyRef in
#             40-statefulset.yaml at glint-pg-app, key password)
apiVersion: postgresql.cnpg.io/v1
kind: Cluster
metadata:
  name: glint-pg
  namespace: glint
spec:
  instances: 3
  imageName: ghcr.io/cloudnative-pg/postgresql:15
  storage:
    size: 20Gi
  bootstrap:
    initdb:
      database: glint
      owner: glint
  resources:
    requests:
      cpu: "1"
      memory: 2Gi
    limits:
      memory: 2Gi
