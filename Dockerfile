# mammasim service image.
#
# Build:  podman build -t mammasim .        (or docker build; both read this file)
# Run:    podman run -p 8080:8080 -v mammasim-data:/data \
#           -e MAMMASIM_BIND=0.0.0.0:8080 \
#           -e MAMMASIM_API_KEYS='[{key="change-me-please", tenant="lab"}]' mammasim
# (Without API keys the server serves loopback only, which is useless in a container.)
# A worker process of a PostgreSQL deployment runs the same image with another command:
#   podman run mammasim worker --database-url postgres://... --health-bind 0.0.0.0:8080
# (deploy/docker-compose.yml: PostgreSQL, one API, N workers).
#
# Without a container registry (an offline builder): make the base from Debian's packages
# and put in a binary built outside, as `.ci/image.sh` does:
#   debootstrap --variant=minbase --include=ca-certificates,curl bookworm rootfs
#   tar -C rootfs -c . | podman import - localhost/debian-bookworm-minbase
#   cargo build --release
#   podman build --build-arg BASE=localhost/debian-bookworm-minbase \
#     --build-arg BINARY=prebuilt -t mammasim .

ARG BUILDER=docker.io/library/rust:1-slim-bookworm
ARG BASE=docker.io/library/debian:bookworm-slim
# build: compile in the image; prebuilt: take target/release/mammasim from the context
ARG BINARY=build

FROM ${BUILDER} AS binary-build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY crates ./crates
COPY migrations ./migrations
COPY benches ./benches
RUN cargo build --release --locked && strip target/release/mammasim \
    && mkdir /out && cp target/release/mammasim /out/

FROM scratch AS binary-prebuilt
COPY target/release/mammasim /out/mammasim

FROM binary-${BINARY} AS binary

FROM ${BASE}
RUN (command -v curl >/dev/null || (apt-get update \
        && apt-get install -y --no-install-recommends curl ca-certificates \
        && rm -rf /var/lib/apt/lists/*)) \
    && useradd --system --uid 10001 --home /data mammasim \
    && mkdir -p /data /etc/mammasim && chown mammasim /data
COPY --from=binary /out/mammasim /usr/local/bin/mammasim
COPY config/default.toml /etc/mammasim/default.toml
USER mammasim
VOLUME /data
EXPOSE 8080
ENV MAMMASIM_DATA_DIR=/data
HEALTHCHECK --interval=30s --timeout=3s --start-period=20s \
    CMD curl -fsS http://127.0.0.1:8080/readyz || exit 1
ENTRYPOINT ["mammasim"]
CMD ["serve", "--config", "/etc/mammasim/default.toml"]
