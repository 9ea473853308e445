# Three `glint serve` nodes on one PostgreSQL, behind nginx on one origin: http://localhost:8088.
# From the repository root, once:
#   echo "GLINT_PG_PASSWORD=$(openssl rand -hex 16)" > docker/cluster/.env   # git ignores it
#   docker compose -f docker/cluster/compose.yaml build node-1    # the one image, glint:local
#   docker compose -f docker/cluster/compose.yaml up -d
# docs/deploy.md, "A cluster on PostgreSQL", says more (the owner token, a node that dies, the
# lease). docker/compose.yaml is the one-node setup; this file does not touch its volume.

# What every node shares: one image, glint:local, of docker/Dockerfile (`up` builds it when it
# is missing; after a change, `build node-1` rebuilds it for all three), the database's
# password, the folder of the owner token.
x-node: &node
  build:
    context: ../..
    dockerfile: docker/Dockerfile
  image: glint:local
  environment:
    # The password for --store's URL, which names none: libpq reads PGPASSWORD, and a URL on
    # the command line would show it to anyone who lists the host's processes.
    PGPASSWORD: ${GLINT_PG_PASSWORD:?set GLINT_PG_PASSWORD (docker/cluster/.env)}
  volumes:
    # The owner token (DATA/owner-token), one for the cluster: node-1 creates it on its first
    # start, node-2 and node-3 start once node-1 answers, and read it.
    - glint-cluster-owner:/data
  expose:   # to nginx only; nothing published
    - "8080"
    - "8081"
  healthcheck:
    test: ["CMD", "python3", "-c",
           "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8080/api/config', timeout=2)"]
    interval: 5s
    timeout: 3s
    retries: 3
    start_period: 60s
  init: true
  stop_grace_period: 30s
  restart: unless-stopped

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: glint
      POSTGRES_DB: glint
      POSTGRES_PASSWORD: ${GLINT_PG_PASSWORD:?set GLINT_PG_PASSWORD (docker/cluster/.env)}
    volumes:
      - glint-pg:/var/lib/postgresql/data
    healthcheck:
      # Over TCP: during its first start the image runs a server on its socket only, to set up
      # the database, and pg_isready on the socket would call that ready.
      test: ["CMD-SHELL", "pg_isready -h 127.0.0.1 -U glint -d glint"]
      interval: 2s
      timeout: 3s
      retries: 30
    stop_grace_period: 30s
    restart: unless-stopped

  # Each node: REST and the studio's files on 8080, the WebSocket on 8081 (nginx.conf's gateways),
  # its id in --node-id, and where clients reach it directly, through nginx, in --advertise-url.
  node-1:
    <<: *node
    command: ["/opt/glint/build/cli/glint", "serve", "--host", "0.0.0.0",
              "--port", "8080", "--ws-port", "8081", "--data", "/data",
              "--store", "postgresql://glint@postgres:5432/glint",
              "--node-id", "node-1",
              "--advertise-url", "${GLINT_ORIGIN:-http://localhost:8088}/nodes/node-1",
              "--lease-ms", "3000",
              "--origin", "${GLINT_ORIGIN:-http://localhost:8088}", "--public-ws-url", "/ws"]
    depends_on:
      postgres:
        condition: service_healthy

  node-2:
    <<: *node
    command: ["/opt/glint/build/cli/glint", "serve", "--host", "0.0.0.0",
              "--port", "8080", "--ws-port", "8081", "--data", "/data",
              "--store", "postgresql://glint@postgres:5432/glint",
              "--node-id", "node-2",
              "--advertise-url", "${GLINT_ORIGIN:-http://localhost:8088}/nodes/node-2",
              "--lease-ms", "3000",
              "--origin", "${GLINT_ORIGIN:-http://localhost:8088}", "--public-ws-url", "/ws"]
    depends_on:
      postgres:
        condition: service_healthy
      node-1:   # which made the owner token
        condition: service_healthy

  node-3:
    <<: *node
    command: ["/opt/glint/build/cli/glint", "serve", "--host", "0.0.0.0",
              "--port", "8080", "--ws-port", "8081", "--data", "/data",
              "--store", "postgresql://glint@postgres:5432/glint",
              "--node-id", "node-3",
              "--advertise-url", "${GLINT_ORIGIN:-http://localhost:8088}/nodes/node-3",
              "--lease-ms", "3000",
              "--origin", "${GLINT_ORIGIN:-http://localhost:8088}", "--public-ws-url", "/ws"]
    depends_on:
      postgres:
        condition: service_healthy
      node-1:
        condition: service_healthy

  # No depends_on: its gateways resolve the nodes when requests come, so it starts, and keeps
  # running, whichever nodes are up.
  nginx:
    image: nginx:1.22
    ports:
      - "8088:8088"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
      - ../nginx.d:/etc/nginx/nginx.d:ro   # the snippets nginx.conf includes
    restart: unless-stopped

volumes:
  glint-pg:
    name: glint-pg
  glint-cluster-owner:
    name: glint-cluster-owner
