# docker compose -f docker/compose.yaml up --build
# Published on 127.0.0.1 only by default.  To serve a lab network, publish on
# every interface and set an API key (README, "Docker"):
#   GAITD_PUBLISH=0.0.0.0 GAITD_API_KEY=<key> docker compose -f docker/compose.yaml up -d
services:
  gaitd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "${GAITD_PUBLISH:-127.0.0.1}:${GAITD_PORT:-8080}:${GAITD_PORT:-8080}"
    environment:
      GAITD_PORT: "${GAITD_PORT:-8080}"
      GAITD_WORKERS: "2"
      GAITD_CACHE_MAX_MB: "512"
      # empty: no key (every request is served); set it whenever the port is
      # reachable from other machines
      GAITD_API_KEY: "${GAITD_API_KEY:-}"
      # GAITD_CORS_ORIGINS: "https://dashboard.example"
    volumes:
      - gaitd-cache:/var/lib/gaitd
    stop_grace_period: 20s
    restart: unless-stopped
volumes:
  gaitd-cache:
