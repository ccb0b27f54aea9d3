# gaitd on Debian 12.  From the repository root:
#   docker build -f docker/Dockerfile -t gaitd .
#   docker compose -f docker/compose.yaml up --build
# The build stage installs what `make all` needs through scripts/deps.sh run
# (the same list as `make run`, zlib1g-dev among it); the runtime stage only the shared libraries
# `ldd bin/gaitd` names (their own dependencies come with them) and curl for
# the healthcheck.  tests/test_docker.sh checks both lists against Debian 12
# and ldd.
FROM debian:12-slim AS build
WORKDIR /src
COPY scripts/deps.sh scripts/deps.sh
RUN sh scripts/deps.sh run && rm -rf /var/lib/apt/lists/*
COPY . .
RUN make clean && make -j2 all

FROM debian:12-slim
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libmicrohttpd12 libjansson4 libsqlite3-0 libsundials-cvode6 libnlopt0 zlib1g \
      curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --home /var/lib/gaitd --create-home gaitd
COPY --from=build /src/bin/gaitd /usr/local/bin/gaitd
USER gaitd
WORKDIR /var/lib/gaitd
ENV GAITD_HOST=0.0.0.0 GAITD_PORT=8080 GAITD_CACHE=/var/lib/gaitd/cache.sqlite
EXPOSE 8080
# Shell form, so the port is the container's GAITD_PORT at run time; /healthz
# never needs the API key.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s \
  CMD curl -fsS "http://127.0.0.1:${GAITD_PORT:-8080}/healthz" >/dev/null || exit 1
# SIGTERM (docker stop) shuts down cleanly: in-flight jobs finish within --grace-ms.
STOPSIGNAL SIGTERM
CMD ["gaitd"]
