# docker compose -f deploy/compose.yaml up -d --build   (from the repository root)
# Needs deploy/towerscan.env (copy towerscan.env.example and set TOWERSCAN_TOKEN).
name: towerscan
services:
  towerscan:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: towerscan:latest
    env_file:
      - towerscan.env
    volumes:
      - towerscan-data:/var/lib/towerscan
    # Loopback only: put nginx (deploy/nginx-towerscan.conf) in front for TLS. Use
    # "8080:8080" to serve the LAN directly (the token is still required).
    ports:
      - "127.0.0.1:8080:8080"
    restart: unless-stopped
    # Time for running jobs to reach a stage boundary and return to the queue.
    stop_grace_period: 2m
    init: true
volumes:
  towerscan-data:
