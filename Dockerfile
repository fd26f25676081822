# mammasim service image. Untested here (no Docker engine on the development machines).
# Build:  docker build -t mammasim .
# Run:    docker run -p 8080:8080 -v mammasim-data:/data \
#           -e MAMMASIM_BIND=0.0.0.0:8080 \
#           -e MAMMASIM_API_KEYS='[{key="change-me-please", tenant="lab"}]' mammasim
# (Without API keys the server serves loopback only, which is useless in a container.)

FROM rust:1-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY crates ./crates
COPY migrations ./migrations
COPY benches ./benches
RUN cargo build --release --locked && strip target/release/mammasim

FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends curl ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home /data mammasim \
    && mkdir -p /data /etc/mammasim && chown mammasim /data
COPY --from=build /src/target/release/mammasim /usr/local/bin/mammasim
COPY config/default.toml /etc/mammasim/default.toml
USER mammasim
VOLUME /data
EXPOSE 8080
ENV MAMMASIM_DATA_DIR=/data
HEALTHCHECK --interval=30s --timeout=3s --start-period=20s \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["mammasim", "serve", "--config", "/etc/mammasim/default.toml"]
