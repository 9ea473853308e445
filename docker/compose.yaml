# Glint behind nginx, on one origin: http://localhost:8088 serves the studio, REST (/api/) and
# the WebSocket (/ws). From the repository root:
#   docker compose -f docker/compose.yaml up --build
# Served elsewhere (a host name, TLS), set the origin browsers see:
#   GLINT_ORIGIN=https://glint.example.org docker compose -f docker/compose.yaml up -d
# docs/deploy.md says more (the owner token, backups). Works with `docker-compose` 1.29 too.

services:
  glint:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: glint:local
    environment:
      GLINT_ORIGIN: ${GLINT_ORIGIN:-http://localhost:8088}
    volumes:
      - glint-data:/data
    expose:   # to nginx only; nothing published
      - "8080"
      - "8081"
    init: true
    stop_grace_period: 30s
    restart: unless-stopped

  nginx:
    image: nginx:1.22
    depends_on:
      - glint
    ports:
      - "8088:8088"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
      - ./nginx.d:/etc/nginx/nginx.d:ro   # the snippets nginx.conf includes
    restart: unless-stopped

volumes:
  glint-data:
    name: glint-data   # the same name whatever the project is called
