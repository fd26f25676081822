#!/usr/bin/env python3
"""Load and soak of a running `mammasim serve` (standard library only).

Load: `--clients` threads read a finished job's status, result and mesh (JSON) for
`--seconds` while two long solves keep both workers busy; prints p50/p99 latency and
throughput per endpoint and the count of errors. Soak: queues `--queued` jobs (the workers
still busy) and prints the server's resident memory before and after, and the time to list
them. The server's pid (for its memory) is found by its port in /proc.

    cargo build --release
    target/release/mammasim serve --bind 127.0.0.1:18200 --data-dir /tmp/load --workers 2 &
    python3 benches/load.py --url http://127.0.0.1:18200
"""

import argparse
import http.client
import json
import os
import statistics
import threading
import time
import urllib.parse

TINY = {"kind": "static", "mesh": "breast_on_slab", "element": "tet4",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
        "steps": 1}


def long_job(steps):
    job = dict(TINY)
    job["element"] = "default"
    job["steps"] = steps
    job["solver"] = {"max_increment": 1.0 / steps}
    return job


class Client:
    def __init__(self, url):
        u = urllib.parse.urlparse(url)
        self.conn = http.client.HTTPConnection(u.hostname, u.port, timeout=60)

    def request(self, method, path, body=None):
        headers = {"Content-Type": "application/json"} if body is not None else {}
        data = json.dumps(body).encode() if body is not None else None
        self.conn.request(method, path, body=data, headers=headers)
        r = self.conn.getresponse()
        payload = r.read()
        return r.status, payload


def wait_for(client, path, status, limit_s):
    t0 = time.time()
    while time.time() - t0 < limit_s:
        code, body = client.request("GET", path)
        if code == 200 and json.loads(body)["status"] == status:
            return
        time.sleep(0.1)
    raise SystemExit(f"{path} not {status} after {limit_s} s")


def rss_mb(port):
    """Resident memory of the process listening on `port`, MB (None if not found)."""
    inode = None
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            with open(table) as f:
                for line in f.readlines()[1:]:
                    parts = line.split()
                    if int(parts[1].split(":")[1], 16) == port and parts[3] == "0A":
                        inode = parts[9]
        except OSError:
            pass
    if inode is None:
        return None
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                if os.readlink(f"/proc/{pid}/fd/{fd}") == f"socket:[{inode}]":
                    with open(f"/proc/{pid}/status") as s:
                        for line in s:
                            if line.startswith("VmRSS"):
                                return int(line.split()[1]) / 1024
        except OSError:
            continue
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", default="http://127.0.0.1:18200")
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--queued", type=int, default=1000)
    a = ap.parse_args()
    port = urllib.parse.urlparse(a.url).port
    c = Client(a.url)
    code, body = c.request("POST", "/v1/jobs", TINY)
    assert code == 202, body
    done = "/v1/jobs/" + json.loads(body)["id"]
    wait_for(c, done, "succeeded", 120)
    busy = []
    for _ in range(2):
        code, body = c.request("POST", "/v1/jobs", long_job(2000))
        assert code == 202, body
        busy.append("/v1/jobs/" + json.loads(body)["id"])
    for job in busy:
        wait_for(c, job, "running", 60)

    endpoints = {"status": done, "result": done + "/result", "mesh": done + "/mesh?format=json"}
    lat = {name: [] for name in endpoints}
    errors = [0]
    stop = time.time() + a.seconds
    lock = threading.Lock()

    def reader(k):
        cl = Client(a.url)
        names = list(endpoints)
        i = k
        while time.time() < stop:
            name = names[i % len(names)]
            i += 1
            t0 = time.perf_counter()
            try:
                code, _ = cl.request("GET", endpoints[name])
            except OSError:
                code = 0
                cl = Client(a.url)
            dt = time.perf_counter() - t0
            with lock:
                if code == 200:
                    lat[name].append(dt)
                else:
                    errors[0] += 1

    threads = [threading.Thread(target=reader, args=(k,)) for k in range(a.clients)]
    t0 = time.time()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.time() - t0
    for job in busy:
        code, _ = c.request("GET", job)
        assert code == 200
    print(f"load: {a.clients} clients, {wall:.1f} s, 2 solves running, {errors[0]} errors")
    print("| endpoint | requests | req/s | p50 ms | p99 ms |")
    print("|---|---|---|---|---|")
    for name, xs in lat.items():
        xs.sort()
        p = lambda q: 1000 * xs[min(len(xs) - 1, int(q * len(xs)))]
        print(f"| {name} | {len(xs)} | {len(xs) / wall:.0f} | {p(0.5):.1f} | {p(0.99):.1f} |")

    before = rss_mb(port)
    t0 = time.time()
    for _ in range(a.queued):
        code, body = c.request("POST", "/v1/jobs", TINY)
        assert code == 202, body
    submit = time.time() - t0
    after = rss_mb(port)
    t0 = time.time()
    code, body = c.request("GET", "/v1/jobs?status=queued&page_size=500")
    listing = time.time() - t0
    queued = len(json.loads(body)["jobs"])
    print(f"soak: {a.queued} jobs queued in {submit:.1f} s ({a.queued / submit:.0f}/s); "
          f"server RSS {before:.0f} -> {after:.0f} MB; listing 500 of them {1000 * listing:.0f} ms"
          f" ({queued} listed)")
    for job in busy:
        c.request("POST", job + "/cancel")


if __name__ == "__main__":
    main()
