# Glint's server, on Debian 12, built by the scripts the README runs (scripts/install-deps.sh,
# scripts/build.sh): the image and a developer's machine cannot drift apart. One stage: a runtime
# stage would need a second package list. The context is the repository root:
#   docker compose -f docker/compose.yaml up --build      (with nginx in front: docs/deploy.md)
#   docker build -f docker/Dockerfile -t glint .
FROM debian:12

# Parallel compile jobs (scripts/build.sh: Ceres-heavy units need the memory).
ARG GLINT_JOBS=2
WORKDIR /opt/glint/src

# The packages first, in a layer of their own: rebuilt only when the list changes.
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN bash scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*

COPY . .
RUN GLINT_JOBS="$GLINT_JOBS" bash scripts/build.sh /opt/glint/build \
      -DGLINT_BUILD_TESTS=OFF -DGLINT_BUILD_BENCH=OFF \
 && find /opt/glint/build -name '*.o' -delete

RUN useradd --system --user-group --uid 10001 --home-dir /data --no-create-home \
      --shell /usr/sbin/nologin glint \
 && mkdir -p /data && chown glint:glint /data && chmod 0700 /data

# The origin the browser sees (nginx's), allowed to open the WebSocket; compose sets it.
ENV GLINT_ORIGIN=http://localhost:8088 \
    GLINT_PUBLIC_WS_URL=/ws \
    XDG_CACHE_HOME=/tmp/glint-cache

USER glint
VOLUME /data
EXPOSE 8080 8081
# Listens on all of the container's addresses, for nginx; publish nothing but nginx's port.
CMD ["/bin/sh", "-c", "exec /opt/glint/build/cli/glint serve --host 0.0.0.0 --port 8080 --ws-port 8081 --data /data --public-ws-url \"$GLINT_PUBLIC_WS_URL\" --origin \"$GLINT_ORIGIN\""]
