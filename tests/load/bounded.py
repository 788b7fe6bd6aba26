#!/usr/bin/env python3
"""Bounded work, tried as an attacker and as an unlucky user would (issue 14).

Starts `BIN serve` (embedded Milan) on 127.0.0.1 for each scenario and measures:

  far      a far origin-destination pair (a 25 km box): the answer, its time, and the
           CPU-seconds the service spends after answering
  flood    CLIENTS clients asking distinct cold type1 boxes for SECONDS: answers by status,
           betweenness computations run / cancelled, CPU-seconds after the load, peak and
           idle resident memory
  zone     a POST /route with one shared-space polygon of VERTICES vertices
  slow     SLOW clients that send half a request and wait (slowloris) against a service
           whose open-file limit is 1024: does /health still answer, and are they closed?
  sigterm  SIGTERM with heavy work in flight: seconds to exit

Every loop is bounded in count and time, and all traffic goes to 127.0.0.1. With --check
the script fails when the bounds the service promises do not hold (answers within the
request timeout, no CPU after the load beyond a few seconds, /health under slow clients,
exit within 10 s); without it, it only reports (for the binary before the fix).

  python3 tests/load/bounded.py --bin target/release/shyway --check
  python3 tests/load/bounded.py --bin OLD --bin NEW   # side by side
"""

import argparse
import json
import math
import os
import random
import resource
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

TICK = os.sysconf("SC_CLK_TCK")
MILAN = (45.4642, 9.19)


class Service:
    """One `shyway serve` process on a free loopback port."""

    def __init__(self, binary, config=None, nofile=None):
        self.dir = tempfile.mkdtemp(prefix="shyway-bounded-")
        args = [binary, "serve", "--listen", "127.0.0.1:0"]
        if config:
            path = os.path.join(self.dir, "shyway.toml")
            with open(path, "w") as f:
                f.write(config)
            args += ["--config", path]

        def limit():
            if nofile:
                resource.setrlimit(resource.RLIMIT_NOFILE, (nofile, nofile))

        env = dict(os.environ, RUST_LOG="warn")
        self.out = open(os.path.join(self.dir, "stdout"), "w+")
        self.err = open(os.path.join(self.dir, "stderr"), "w+")
        self.proc = subprocess.Popen(
            args, stdout=self.out, stderr=self.err, env=env, preexec_fn=limit
        )
        self.base = None
        deadline = time.time() + 60
        while time.time() < deadline:
            self.out.seek(0)
            for line in self.out:
                if line.startswith("shyway listening on "):
                    self.base = line.split()[-1].strip()
            if self.base:
                break
            if self.proc.poll() is not None:
                self.err.seek(0)
                raise RuntimeError("service exited: " + self.err.read())
            time.sleep(0.1)
        if not self.base:
            raise RuntimeError("service did not start in 60 s")
        self.port = int(self.base.rsplit(":", 1)[1])

    def cpu_s(self):
        with open(f"/proc/{self.proc.pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / TICK

    def status(self, key):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024
        return float("nan")

    def rss_mb(self):
        return self.status("VmRSS")

    def threads(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("Threads:"):
                    return int(line.split()[1])
        return 0

    def metric(self, name):
        """Sum of a Prometheus series over its labels (0 when absent)."""
        try:
            text = get(self.base + "/metrics", timeout=5)[2].decode()
        except Exception:
            return float("nan")
        total = 0.0
        for line in text.splitlines():
            if line.startswith(name) and (line[len(name)] in " {"):
                total += float(line.rsplit(" ", 1)[1])
        return total

    def idle_cpu_after(self, seconds):
        """CPU-seconds spent in the next `seconds` (nothing asked meanwhile)."""
        c0 = self.cpu_s()
        time.sleep(seconds)
        return self.cpu_s() - c0

    def stop(self, timeout=30):
        t0 = time.time()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                return None
        return time.time() - t0


def get(url, timeout=60, data=None, headers=None):
    req = urllib.request.Request(url, data=data, headers=headers or {})
    t0 = time.time()
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, time.time() - t0, r.read()
    except urllib.error.HTTPError as e:
        return e.code, time.time() - t0, e.read()
    except Exception as e:  # timeouts, resets
        return type(e).__name__, time.time() - t0, b""


def code_of(body):
    try:
        return json.loads(body).get("code")
    except Exception:
        return None


def offset(lat, lon, dx_m, dy_m):
    return (lat + dy_m / 111_320.0, lon + dx_m / (111_320.0 * math.cos(math.radians(lat))))


def far_pair(binary, args):
    s = Service(binary)
    try:
        c0 = s.cpu_s()
        st, dt, body = get(
            s.base + "/route?from=45.40,9.10&to=45.54,9.42&profile=type2", timeout=90
        )
        answered_cpu = s.cpu_s() - c0
        after = s.idle_cpu_after(args.settle)
        return {
            "status": st,
            "code": code_of(body),
            "answer_s": round(dt, 2),
            "cpu_to_answer_s": round(answered_cpu, 2),
            f"cpu_in_{args.settle:g}s_after_s": round(after, 2),
        }
    finally:
        s.stop()


def flood(binary, args):
    s = Service(binary)
    try:
        rng = random.Random(7)
        stop_at = time.time() + args.seconds
        counts = {}
        lock = threading.Lock()
        peak = [s.rss_mb(), s.threads()]
        rss0 = s.rss_mb()

        def client(k):
            r = random.Random(k)
            while time.time() < stop_at:
                # A new box every time: a pair 4.5-6.5 km apart somewhere in central Milan.
                o = offset(*MILAN, r.uniform(-3000, 3000), r.uniform(-3000, 3000))
                ang, dist = r.uniform(0, 2 * math.pi), r.uniform(4500, 6500)
                d = offset(*o, dist * math.cos(ang), dist * math.sin(ang))
                url = (
                    f"{s.base}/route?from={o[0]:.5f},{o[1]:.5f}&to={d[0]:.5f},{d[1]:.5f}"
                    "&profile=type1"
                )
                st, _, body = get(url, timeout=max(1.0, stop_at - time.time() + 35))
                key = f"{st} {code_of(body) or ''}".strip()
                with lock:
                    counts[key] = counts.get(key, 0) + 1
                if st == 503:
                    time.sleep(1)  # as Retry-After asks

        def watch():
            while time.time() < stop_at + 40 and s.proc.poll() is None:
                peak[0] = max(peak[0], s.rss_mb())
                peak[1] = max(peak[1], s.threads())
                time.sleep(0.5)

        w = threading.Thread(target=watch, daemon=True)
        w.start()
        ts = [threading.Thread(target=client, args=(rng.random(),)) for _ in range(args.clients)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        t_end = time.time()
        after = s.idle_cpu_after(args.settle)
        idle_rss = s.rss_mb()
        return {
            "clients": args.clients,
            "seconds": args.seconds,
            "answers": dict(sorted(counts.items())),
            "load_took_s": round(t_end - (stop_at - args.seconds), 1),
            "bc_computations": s.metric("shyway_bc_computations_total"),
            "bc_cancelled": s.metric("shyway_bc_cancelled_total"),
            "bc_cache_mb": round(s.metric('shyway_cache_bytes{kind="betweenness"}') / 2**20, 1),
            f"cpu_in_{args.settle:g}s_after_s": round(after, 2),
            "rss_start_mb": round(rss0),
            "rss_peak_mb": round(peak[0]),
            "rss_idle_mb": round(idle_rss),
            "threads_peak": peak[1],
        }
    finally:
        s.stop()


def big_zone(binary, args):
    s = Service(binary)
    try:
        n = args.vertices
        ring = []
        for i in range(n):
            a = 2 * math.pi * i / n
            # A wiggly ring of about 600 m radius around the Duomo.
            r = 600 + 40 * math.sin(17 * a)
            lat, lon = offset(*MILAN, r * math.cos(a), r * math.sin(a))
            ring.append([round(lon, 5), round(lat, 5)])
        ring.append(ring[0])
        body = json.dumps(
            {
                "from": [45.4705, 9.1795],
                "to": [45.4745, 9.2050],
                "zones": {
                    "type": "FeatureCollection",
                    "features": [
                        {
                            "type": "Feature",
                            "properties": {"kind": "shared_space"},
                            "geometry": {"type": "Polygon", "coordinates": [ring]},
                        }
                    ],
                },
            },
            separators=(",", ":"),
        ).encode()
        c0 = s.cpu_s()
        st, dt, resp = get(
            s.base + "/route",
            timeout=90,
            data=body,
            headers={"content-type": "application/json"},
        )
        cpu = s.cpu_s() - c0
        after = s.idle_cpu_after(args.settle)
        return {
            "vertices": n,
            "body_mb": round(len(body) / 1e6, 2),
            "status": st,
            "code": code_of(resp),
            "answer_s": round(dt, 2),
            "cpu_to_answer_s": round(cpu, 2),
            f"cpu_in_{args.settle:g}s_after_s": round(after, 2),
        }
    finally:
        s.stop()


def slow_clients(binary, args):
    s = Service(binary, nofile=1024)
    socks = []
    try:
        opened = 0
        for _ in range(args.slow):
            try:
                # Short: a service that stopped accepting leaves connects hanging.
                c = socket.create_connection(("127.0.0.1", s.port), timeout=0.2)
                c.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n")  # never finished
                socks.append(c)
                opened += 1
            except OSError:
                pass
        time.sleep(0.5)
        st, dt, _ = get(s.base + "/health", timeout=5)
        # After the header timeout the service has closed the half-sent requests.
        time.sleep(args.header_wait)
        closed = 0
        for c in socks:
            try:
                c.settimeout(0.01)
                if c.recv(1) == b"":
                    closed += 1
                else:
                    closed += 1  # an error answer, then close
            except socket.timeout:
                pass
            except OSError:
                closed += 1
        st2, dt2, _ = get(s.base + "/health", timeout=5)
        alive = s.proc.poll() is None
        s.err.seek(0)
        too_many = "Too many open files" in s.err.read()
        return {
            "slow_clients": args.slow,
            "opened": opened,
            "health_during": st,
            "health_during_s": round(dt, 3),
            f"closed_after_{args.header_wait:g}s": closed,
            "health_after": st2,
            "alive": alive,
            "emfile_logged": too_many,
        }
    finally:
        for c in socks:
            c.close()
        s.stop()


def sigterm(binary, args):
    s = Service(binary)
    try:
        results = []

        def heavy(k):
            if k < 2:
                # Far pairs: a 25 km box without caps, refused with them.
                url = f"{s.base}/route?from=45.40,{9.10 + 0.01 * k}&to=45.54,9.42&profile=type2"
            else:
                # 8 km type1 boxes in different places: admitted, seconds of work each.
                o = offset(*MILAN, -2500 + 400 * k, -2000)
                d = offset(*MILAN, 2500, 2000 + 300 * k)
                url = (
                    f"{s.base}/route?from={o[0]:.5f},{o[1]:.5f}&to={d[0]:.5f},{d[1]:.5f}"
                    "&profile=type1&box_m=8000"
                )
            results.append(get(url, timeout=120)[0])

        ts = [threading.Thread(target=heavy, args=(k,)) for k in range(8)]
        for t in ts:
            t.start()
        time.sleep(2.0)
        took = s.stop(timeout=args.sigterm_wait)
        for t in ts:
            t.join(5)
        return {
            "heavy_requests": len(ts),
            "exit_s": None if took is None else round(took, 2),
            "killed_after_s": None if took is not None else args.sigterm_wait,
            "exit_code": s.proc.returncode,
            "answers": sorted(str(r) for r in results),
        }
    finally:
        s.stop()


SCENARIOS = {
    "far": far_pair,
    "flood": flood,
    "zone": big_zone,
    "slow": slow_clients,
    "sigterm": sigterm,
}


def check(name, r, args):
    """The bounds the service promises; returns failures."""
    bad = []
    after = [v for k, v in r.items() if k.startswith("cpu_in_")]
    if name == "far":
        if r["status"] != 400 or r["code"] != "TooBig" or r["answer_s"] > 2:
            bad.append("a far pair gets 400 TooBig at once")
    if name in ("far", "flood", "zone") and after and after[0] > args.max_cpu_after:
        bad.append(f"CPU after the answer {after[0]} s > {args.max_cpu_after} s")
    if name == "flood":
        if any(k.startswith("5") and not k.startswith("503") for k in r["answers"]):
            bad.append("a 5xx other than 503")
        if any(not k[0].isdigit() for k in r["answers"]):
            bad.append("a request without an answer (client timeout or reset)")
        if r["load_took_s"] > args.seconds + 35:
            bad.append("a request outlived its timeout")
    if name == "zone" and (r["status"] != 200 or r["answer_s"] > 5):
        bad.append(f"the big zone took {r['answer_s']} s or failed ({r['status']})")
    if name == "slow":
        if r["health_during"] != 200 or not r["alive"] or r["health_after"] != 200:
            bad.append("/health did not answer under slow clients")
    if name == "sigterm" and (r["exit_s"] is None or r["exit_s"] > 10 or r["exit_code"] != 0):
        bad.append(f"exit after SIGTERM took {r['exit_s']} s (code {r['exit_code']})")
    return bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", action="append", required=True, help="shyway binary (repeat to compare)")
    ap.add_argument("--only", default=",".join(SCENARIOS), help="scenarios, comma-separated")
    ap.add_argument("--clients", type=int, default=80)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--vertices", type=int, default=110_000)
    ap.add_argument("--slow", type=int, default=2000)
    ap.add_argument("--header-wait", type=float, default=12, help="s to wait for slow clients to be closed")
    ap.add_argument("--settle", type=float, default=10, help="s of CPU watched after the load")
    ap.add_argument("--max-cpu-after", type=float, default=2.0)
    ap.add_argument("--sigterm-wait", type=float, default=120, help="s to wait for exit before SIGKILL")
    ap.add_argument("--check", action="store_true", help="fail when a bound does not hold")
    ap.add_argument("--json", help="write all results here")
    args = ap.parse_args()
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (max(soft, min(hard, args.slow + 512)), hard))
    results, failures = {}, []
    for name in args.only.split(","):
        for b in args.bin:
            t0 = time.time()
            r = SCENARIOS[name](b, args)
            r["scenario_s"] = round(time.time() - t0, 1)
            results.setdefault(name, {})[b] = r
            print(f"{name:8s} {b}: {json.dumps(r)}", flush=True)
            if args.check:
                failures += [f"{name} ({b}): {f}" for f in check(name, r, args)]
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    for f in failures:
        print("FAIL", f)
    if args.check:
        print(f"bounded work: {len(failures)} failed" if failures else "bounded work: all bounds hold")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
