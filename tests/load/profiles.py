"""Type1 vs type2 shortest routes on seeded pairs 2-5 km apart, one binary at a time.

    python3 tests/load/profiles.py BIN MAP|embedded [PAIRS]

Starts `BIN serve` on MAP, asks /route for both profiles per pair, prints one JSON line: pairs
routed per profile, error codes, and the type1/type2 ratio of shortest lengths (median, p90,
max). Used for the "Profiles" rows of the README (before/after a profile change)."""
import json, math, random, socket, subprocess, sys, time, urllib.request, urllib.error, statistics as st
bin_, map_, n = sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 60
s = socket.socket(); s.bind(("127.0.0.1", 0)); port = s.getsockname()[1]; s.close()
args = [bin_, "serve", "--listen", f"127.0.0.1:{port}"] + (["--map", map_] if map_ != "embedded" else [])
p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
base = f"http://127.0.0.1:{port}"
for _ in range(300):
    try:
        h = json.load(urllib.request.urlopen(base + "/health")); break
    except Exception: time.sleep(0.2)
bb = h["area"]["bbox"]; w, s_, e, n_ = bb
sh = 0.15; dx, dy = (e - w) * sh, (n_ - s_) * sh
rng = random.Random(7)
def hav(a, b):
    R = 6371008.8; p1, p2 = math.radians(a[0]), math.radians(b[0]); dp = p2 - p1; dl = math.radians(b[1] - a[1])
    return 2 * R * math.asin(math.sqrt(math.sin(dp/2)**2 + math.cos(p1)*math.cos(p2)*math.sin(dl/2)**2))
pairs = []
while len(pairs) < n:
    a = (rng.uniform(s_ + dy, n_ - dy), rng.uniform(w + dx, e - dx)); b = (rng.uniform(s_ + dy, n_ - dy), rng.uniform(w + dx, e - dx))
    if 2000 <= hav(a, b) <= 5000: pairs.append((a, b))
res = {"type1": [], "type2": []}; codes = {"type1": {}, "type2": {}}
for a, b in pairs:
    row = {}
    for prof in ("type1", "type2"):
        url = f"{base}/route?from={a[0]:.5f},{a[1]:.5f}&to={b[0]:.5f},{b[1]:.5f}&profile={prof}"
        try:
            d = json.load(urllib.request.urlopen(url, timeout=120)); row[prof] = d["meta"]["lsp_m"]
        except urllib.error.HTTPError as err:
            c = json.load(err).get("code", err.code); codes[prof][c] = codes[prof].get(c, 0) + 1; row[prof] = None
    res["type1"].append(row["type1"]); res["type2"].append(row["type2"])
p.terminate(); p.wait()
both = [(t1, t2) for t1, t2 in zip(res["type1"], res["type2"]) if t1 and t2]
ratios = sorted(t1 / t2 for t1, t2 in both)
q = lambda xs, f: xs[min(len(xs) - 1, int(f * len(xs)))]
print(json.dumps({"map": map_, "pairs": n, "type1_ok": sum(1 for x in res["type1"] if x), "type2_ok": sum(1 for x in res["type2"] if x),
  "codes": codes, "both": len(both), "type1/type2 shortest median": round(st.median(ratios), 3), "p90": round(q(ratios, 0.9), 3), "max": round(ratios[-1], 3),
  "over 1.5x": sum(1 for r in ratios if r > 1.5)}))
