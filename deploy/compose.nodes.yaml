# Several nodes on PostgreSQL (docs/SCALING.md): one API node, any number of worker nodes,
# one shared data dir. From the repository root:
#   docker compose -f deploy/compose.nodes.yaml up -d --build --scale worker=4
# Needs deploy/towerscan.env (TOWERSCAN_TOKEN, as for compose.yaml) and the database
# password in TOWERSCAN_DB_PASSWORD (the shell, or deploy/.env beside this file). The
# single-machine compose.yaml (SQLite) is unchanged.
name: towerscan-nodes
x-towerscan: &towerscan
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  image: towerscan:latest
  environment:
    # libpq reads the password from here: it stays out of the URL and the command line.
    PGPASSWORD: ${TOWERSCAN_DB_PASSWORD:?set TOWERSCAN_DB_PASSWORD}
  volumes:
    # Every node's scan files. On several hosts, make this an NFS (or CephFS, EFS) volume:
    #   driver_opts: {type: nfs, o: "addr=nfs.example,nfsvers=4.1,hard", device: ":/towerscan"}
    - towerscan-shared:/srv/towerscan
  restart: unless-stopped
  # Time for running jobs to reach a stage boundary and return to the queue.
  stop_grace_period: 2m
  init: true
services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: towerscan
      POSTGRES_DB: towerscan
      POSTGRES_PASSWORD: ${TOWERSCAN_DB_PASSWORD:?set TOWERSCAN_DB_PASSWORD}
    volumes:
      - towerscan-postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "towerscan", "-d", "towerscan"]
      interval: 5s
      timeout: 5s
      retries: 12
    restart: unless-stopped
  # The API node: HTTP only, no workers; it runs the migrations at start.
  api:
    <<: *towerscan
    command: ["serve", "--workers", "0",
              "--database", "postgresql://towerscan@postgres:5432/towerscan",
              "--data-dir", "/srv/towerscan"]
    env_file:
      - towerscan.env
    depends_on:
      postgres:
        condition: service_healthy
    # Loopback only, as in compose.yaml: nginx in front for TLS.
    ports:
      - "127.0.0.1:8080:8080"
  # Worker nodes: analyses, no HTTP. Scale with --scale worker=N.
  worker:
    <<: *towerscan
    command: ["worker",
              "--database", "postgresql://towerscan@postgres:5432/towerscan",
              "--data-dir", "/srv/towerscan"]
    depends_on:
      # Started once the API node has migrated the database and answers.
      api:
        condition: service_healthy
    # The image's HEALTHCHECK asks /healthz, which a worker does not serve.
    healthcheck:
      disable: true
volumes:
  towerscan-shared:
  towerscan-postgres:
