#!/usr/bin/env python3
"""deploy/compose.nodes.yaml holds together: postgres, an API node that migrates and serves
with no workers, a worker service that can be scaled, one shared data dir, no password inline.
    check_compose_nodes.py deploy/compose.nodes.yaml   (exit 1 naming what is wrong)"""
import os
import sys

import yaml

DATA = "/srv/towerscan"


def problems(path):
    doc = yaml.safe_load(open(path))
    svc = doc["services"]
    found = []

    def need(ok, what):
        if not ok:
            found.append(what)

    need(set(svc) == {"postgres", "api", "worker"}, "services are postgres, api, worker")
    need(str(svc["postgres"].get("image", "")).startswith("postgres:15"), "postgres:15")
    need("healthcheck" in svc["postgres"], "postgres healthcheck (pg_isready)")

    def flag(cmd, name):
        return cmd[cmd.index(name) + 1] if name in cmd else None

    for name, first in (("api", "serve"), ("worker", "worker")):
        s = svc[name]
        cmd = [str(c) for c in s.get("command", [])]
        need(cmd[:1] == [first], f"{name} runs `towerscan {first}`")
        url = flag(cmd, "--database") or ""
        need(url.startswith("postgresql://") and "@postgres:" in url, f"{name} --database postgresql://…@postgres")
        need(":" not in url.split("//", 1)[-1].split("@")[0], f"{name}: no password in the URL")
        need(flag(cmd, "--data-dir") == DATA, f"{name} --data-dir {DATA}")
        mounts = [str(v).split(":") for v in s.get("volumes", [])]
        shared = [m[0] for m in mounts if len(m) >= 2 and m[1] == DATA]
        need(len(shared) == 1 and shared[0] in (doc.get("volumes") or {}), f"{name} mounts the shared volume at {DATA}")
        build = s.get("build") or {}
        need(os.path.isfile(os.path.join(os.path.dirname(path), build.get("context", "?"), build.get("dockerfile", "?"))),
             f"{name} builds deploy/Dockerfile")
        env = s.get("environment") or {}
        need(all(str(v).startswith("${") for v in env.values()), f"{name}: environment values come from outside")
    api, worker = svc["api"], svc["worker"]
    need(flag([str(c) for c in api["command"]], "--workers") == "0", "api --workers 0 (a pure API node)")
    need(api.get("env_file") == ["towerscan.env"], "api env_file towerscan.env (the token)")
    need(api.get("depends_on", {}).get("postgres", {}).get("condition") == "service_healthy", "api waits for postgres")
    # Scalable: nothing a second replica would collide on.
    need("ports" not in worker and "container_name" not in worker, "worker has no ports or container_name")
    need(worker.get("depends_on", {}).get("api", {}).get("condition") == "service_healthy",
         "worker starts after the API node has migrated")
    need((worker.get("healthcheck") or {}).get("disable") is True, "worker disables the HTTP healthcheck")
    shared = {str(v).split(":")[0] for n in ("api", "worker") for v in svc[n]["volumes"] if str(v).endswith(":" + DATA)}
    need(len(shared) == 1, "api and worker share one data volume")
    pw = str(svc["postgres"].get("environment", {}).get("POSTGRES_PASSWORD", ""))
    need(pw.startswith("${"), "the postgres password comes from outside")
    return found


if __name__ == "__main__":
    wrong = problems(sys.argv[1])
    for w in wrong:
        print(f"compose.nodes.yaml: {w}", file=sys.stderr)
    sys.exit(1 if wrong else 0)
