# docker compose -f docker/compose.yaml up --build
services:
  gaitd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
    environment:
      GAITD_WORKERS: "2"
      GAITD_CACHE_MAX_MB: "512"
      # GAITD_API_KEY: "change-me"
      # GAITD_CORS_ORIGINS: "https://dashboard.example"
    volumes:
      - gaitd-cache:/var/lib/gaitd
    stop_grace_period: 20s
    restart: unless-stopped
volumes:
  gaitd-cache:
