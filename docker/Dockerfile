# gaitd on Debian 12 with the same packages as scripts/deps.sh (the README's
# quick start): build with `docker build -f docker/Dockerfile -t gaitd .`
# from the repository root, or `docker compose -f docker/compose.yaml up`.
FROM debian:12-slim AS build
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      build-essential pkg-config libmicrohttpd-dev libjansson-dev libsundials-dev \
      libsqlite3-dev libcmocka-dev libcurl4-openssl-dev curl \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN make clean && make -j2 all

FROM debian:12-slim
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libmicrohttpd12 libjansson4 libsqlite3-0 libsundials-cvode6 libsundials-nvecserial6 \
      libsundials-sunmatrix4 curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --home /var/lib/gaitd --create-home gaitd
COPY --from=build /src/bin/gaitd /usr/local/bin/gaitd
USER gaitd
WORKDIR /var/lib/gaitd
ENV GAITD_HOST=0.0.0.0 GAITD_PORT=8080 GAITD_CACHE=/var/lib/gaitd/cache.sqlite
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM (docker stop) shuts down cleanly: in-flight jobs finish within --grace-ms.
STOPSIGNAL SIGTERM
CMD ["gaitd"]
