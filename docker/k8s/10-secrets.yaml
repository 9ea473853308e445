# The secrets, as templates: make them with kubectl instead of committing real values, e.g.
#   kubectl -n glint create secret generic glint-postgres \
#     --from-literal=url='postgresql://glint@db.example.internal:5432/glint?sslmode=require' \
#     --from-literal=password="$PASSWORD"
#   kubectl -n glint create secret generic glint-owner \
#     --from-literal=owner-token="$(openssl rand -base64 24 | tr '+/' '-_')"
#
# glint-postgres: the database, a managed PostgreSQL (its URL here) or the CloudNativePG cluster
# of optional/postgres-cnpg.yaml. The URL names no password: libpq, which opens it, takes it
# from PGPASSWORD (the StatefulSet sets it from `password`), so it is not in any process's
# command line. Any libpq URL parameter works (sslmode=verify-full, ...).
apiVersion: v1
kind: Secret
metadata:
  name: glint-postgres
  namespace: glint
type: Opaque
stringData:
  url: postgresql://glint@db.example.internal:5432/glint?sslmode=require
  password: CHANGE-ME
---
# glint-owner: the owner token, one for the cluster: every pod finds it as /data/owner-token
# (glint serve reads an owner-token that is there, and makes one only when there is none). At
# least 32 characters; whoever holds it edits and lists every document (docs/deploy.md,
# "Tokens and capabilities"). The placeholders are too short on purpose: a template applied
# unchanged stops glint at start ("holds no token") rather than serve a token everyone knows.
apiVersion: v1
kind: Secret
metadata:
  name: glint-owner
  namespace: glint
type: Opaque
stringData:
  owner-token: CHANGE-ME
