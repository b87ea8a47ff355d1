# syntax=docker/dockerfile:1
# towerscan: `docker build -f deploy/Dockerfile -t towerscan .` from the repository root.
# The build stage installs exactly deploy/install-deps.sh's packages; the runtime stage
# holds only the shared libraries the binary links (checked against install-deps.sh and
# the binary by deploy/check-dockerfile-packages.sh, run by ctest as deploy_files).

FROM debian:bookworm-slim AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN TOWERSCAN_BROWSER_TESTS=0 bash deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# Only the executable: the tests need the shared real-data folder and far more time.
RUN --mount=type=cache,target=/root/.cache/ccache \
    cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null \
    && cmake --build /build --target towerscan \
    && strip /build/towerscan

FROM debian:bookworm-slim AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
# runtime-packages:begin (one per line; libraries the binary links, then tools)
RUN apt-get update -qq \
    && apt-get install -y -qq --no-install-recommends \
       fonts-dejavu-core \
       libc6 \
       libcairo2 \
       libcpp-httplib0.11 \
       libfmt9 \
       libgcc-s1 \
       libglib2.0-0 \
       libgmp10 \
       libgomp1 \
       libopencv-core406 \
       libopencv-imgproc406 \
       libpcl-io1.13 \
       libpq5 \
       librsvg2-2 \
       libspdlog1.10 \
       libsqlite3-0 \
       libssl3 \
       libstdc++6 \
       sqlite3 \
    && rm -rf /var/lib/apt/lists/*
# runtime-packages:end
RUN groupadd --system --gid 10001 towerscan \
    && useradd --system --uid 10001 --gid towerscan --home-dir /var/lib/towerscan \
       --no-create-home --shell /usr/sbin/nologin towerscan \
    && install -d -o towerscan -g towerscan -m 0750 /var/lib/towerscan /srv/towerscan
COPY --from=build /build/towerscan /usr/local/bin/towerscan

# Published ports need a non-loopback bind, and the server refuses one without a token:
# give TOWERSCAN_TOKEN (or TOWERSCAN_TOKEN_FILE, e.g. a secret) at run time, never here.
ENV TOWERSCAN_BIND=0.0.0.0 \
    TOWERSCAN_PORT=8080 \
    TOWERSCAN_DATA_DIR=/var/lib/towerscan
VOLUME ["/var/lib/towerscan"]
WORKDIR /var/lib/towerscan
USER towerscan:towerscan
EXPOSE 8080
# SIGTERM: running jobs return to the queue at their next stage boundary.
STOPSIGNAL SIGTERM
# /healthz needs no token; bash's /dev/tcp keeps curl out of the image.
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/${TOWERSCAN_PORT:-8080} && printf 'GET /healthz HTTP/1.0\\r\\nHost: localhost\\r\\n\\r\\n' >&3 && head -n 1 <&3 | grep -q ' 200 '"]
ENTRYPOINT ["/usr/local/bin/towerscan"]
CMD ["serve"]
