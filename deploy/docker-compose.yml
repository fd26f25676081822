# mammasim on PostgreSQL: one database, one API process, N worker processes (scale them with
# `docker compose up -d --scale worker=N`, or `podman-compose`). Build the image first from
# the project root: `docker build -t mammasim .`. See deploy/README.md for backups and
# upgrades.
services:
  db:
    image: docker.io/library/postgres:16
    environment:
      POSTGRES_USER: mammasim
      POSTGRES_PASSWORD: change-me
      POSTGRES_DB: mammasim
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "mammasim"]
      interval: 5s
      retries: 20

  api:
    image: mammasim
    command: ["serve", "--config", "/etc/mammasim/default.toml", "--no-workers"]
    environment:
      MAMMASIM_DATABASE_URL: postgres://mammasim:change-me@db/mammasim
      MAMMASIM_BIND: 0.0.0.0:8080
      MAMMASIM_API_KEYS: '[{key="change-me-please", tenant="lab"}]'
    ports:
      - "8080:8080"
    depends_on:
      db:
        condition: service_healthy

  worker:
    image: mammasim
    command: ["worker", "--config", "/etc/mammasim/default.toml", "--health-bind", "0.0.0.0:8080"]
    environment:
      MAMMASIM_DATABASE_URL: postgres://mammasim:change-me@db/mammasim
      # worker threads per container (default: the container's cores)
      # MAMMASIM_WORKERS: "1"
    # a stopping worker finishes its jobs within the grace period, then re-queues them
    stop_grace_period: 40s
    deploy:
      replicas: 3
    depends_on:
      db:
        condition: service_healthy

volumes:
  pgdata:
