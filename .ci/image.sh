#!/usr/bin/env bash
# Builds the service image with podman (daemonless, Debian's package) without a container
# registry: the base from Debian's packages by debootstrap, the binary from
# `cargo build --release`; then starts it and submits a job. Not part of `.ci/run` (minutes
# of downloads). Needs root, podman and debootstrap (`apt-get install -y podman debootstrap`).
#
# Where containers cannot start (seen here: crun refuses a hybrid cgroup v1/v2 host, runc may
# not set rlimits), the image's own filesystem is run instead: mounted read-only, the data
# volume bound in, the entrypoint run under chroot as the image's user. That checks the
# image (binary, config path, user, volume), not the container runtime.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${TMPDIR:-/tmp}/mammasim-image
mkdir -p "$work"
base=localhost/debian-bookworm-minbase
if ! podman image exists "$base"; then
    rm -rf "$work/rootfs"
    debootstrap --variant=minbase --include=ca-certificates,curl bookworm "$work/rootfs" \
        http://deb.debian.org/debian
    tar -C "$work/rootfs" -c . | podman import - "$base"
fi
cargo build --release --locked
ctx="$work/context"
rm -rf "$ctx" && mkdir -p "$ctx/target/release"
cp Dockerfile .dockerignore "$ctx/" && cp -r config "$ctx/"
cp target/release/mammasim "$ctx/target/release/"
podman build --isolation=chroot --build-arg BASE="$base" --build-arg BINARY=prebuilt \
    -t localhost/mammasim "$ctx"
port=18090
job='{"kind":"static","mesh":"breast_on_slab","element":"tet4","materials":{"breast":{"model":"neo_hookean","c10_kpa":0.54,"nu":0.495},"chestwall":{"model":"neo_hookean","c10_kpa":5.0,"nu":0.495}},"gravity_m_s2":[0,-9.81,0],"fixed":["posterior"],"landmarks":["nipple"],"steps":1}'
check() {
    for _ in $(seq 100); do curl -fsS "localhost:$port/readyz" >/dev/null 2>&1 && break; sleep 0.2; done
    curl -fsS "localhost:$port/healthz" && echo
    curl -fsS -X POST "localhost:$port/v1/jobs" -H 'Content-Type: application/json' -d "$job" >/dev/null
    for _ in $(seq 100); do
        curl -fsS "localhost:$port/v1/jobs?status=succeeded" | grep -q '"succeeded"' && { echo "image: a job succeeded"; return 0; }
        sleep 0.5
    done
    echo "image: no job succeeded" >&2; return 1
}
if podman run -d --rm --name mammasim-image-check --network=host \
    -e MAMMASIM_BIND="127.0.0.1:$port" localhost/mammasim; then
    trap 'podman stop mammasim-image-check >/dev/null' EXIT
    check
else
    echo "image: the container runtime cannot start containers here; running the image's filesystem under chroot"
    root=$(podman image mount localhost/mammasim)
    data="$work/data"; rm -rf "$data"; mkdir -p "$data"; chown 10001:10001 "$data"
    mount --bind "$data" "$root/data"
    MAMMASIM_BIND="127.0.0.1:$port" chroot --userspec=10001:10001 "$root" \
        /usr/local/bin/mammasim serve --config /etc/mammasim/default.toml > "$work/serve.log" 2>&1 &
    pid=$!
    trap 'kill $pid; wait $pid 2>/dev/null; umount "$root/data"; podman image unmount localhost/mammasim >/dev/null' EXIT
    check
fi
