"""Shyway's 1000-agent corridor against JuPedSim, side by side in one run (docs/simulation-validation.md).

    python3 tests/reference/sim/speed_table.py CORRIDOR_BIN [ROUNDS] [T_SIM]

CORRIDOR_BIN is the release build of the corridor example
(`cargo build -p shyway-sim --release --example corridor`, then `target/release/examples/corridor`).
Each round runs, one after the other: Shyway with cut-off 10 m (the default) and 4 m, each with the
batched neighbour pass at every SIMD level this CPU has and with the pair loop, at 2 threads and at
1; then JuPedSim's three set-ups (`jupedsim_corridor.py bench`). Wall times drift on a shared
machine, so the table gives each set-up's fastest round and every ratio is taken against the
fastest JuPedSim model's fastest round of the same run. Prints a Markdown table; no pass/fail.
"""

import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def shyway(binary, cutoff, t_sim, simd, threads, pass_):
    env = dict(os.environ, SHYWAY_SIM_SIMD=simd, RAYON_NUM_THREADS=str(threads))
    args = [binary, "bench", "1000", str(t_sim), str(cutoff),
            "--batched-only" if pass_ == "batched" else "--pair-loop-only"]
    out = subprocess.run(args, env=env, capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        m = re.match(r"(batched|pair-loop)\s.*wall_per_sim_s (\S+) deepest_agent_m (\S+) deepest_wall_m (\S+)", line)
        if m:
            rows[m.group(1)] = (float(m.group(2)), float(m.group(3)), float(m.group(4)))
    level = re.search(r"batched \((\w+)\)", out)
    return rows, level.group(1) if level else simd


def main():
    binary = sys.argv[1]
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    t_sim = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
    scenario = subprocess.run([binary, "scenario", "1000", "100", "10", "1"],
                              capture_output=True, text=True, check=True).stdout
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        f.write(scenario)
        path = f.name
    best = {}

    def keep(name, per, agent, wall):
        if name not in best or per < best[name][0]:
            best[name] = (per, agent, wall)

    for _ in range(rounds):
        for cutoff in (10, 4):
            levels = ["avx512", "avx2", "sse2"]
            seen = set()
            for simd in levels:
                for threads in (2, 1):
                    rows, level = shyway(binary, cutoff, t_sim, simd, threads, "batched")
                    if (level, threads) in seen:
                        continue  # capped to a level already measured
                    seen.add((level, threads))
                    keep(f"Shyway, cut-off {cutoff} m, batched ({level}), {threads} thread(s)",
                         *rows["batched"])
            for threads in (2, 1):
                rows, _ = shyway(binary, cutoff, t_sim, "sse2", threads, "pair-loop")
                keep(f"Shyway, cut-off {cutoff} m, pair loop, {threads} thread(s)", *rows["pair-loop"])
        out = subprocess.run([sys.executable, os.path.join(HERE, "jupedsim_corridor.py"), "bench",
                              path, str(t_sim)], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            d = json.loads(line)
            keep(f"JuPedSim {d['model'].split()[-1]}, dt {d['dt_s']} s, 1 thread",
                 d["wall_per_sim_s"], d["deepest_agent_m"], d["deepest_wall_m"])
    os.unlink(path)
    fastest_j = min(v[0] for k, v in best.items() if k.startswith("JuPedSim"))
    print(f"{rounds} rounds, {t_sim:g} s simulated; ratio = fastest JuPedSim model / this\n")
    print("| set-up | wall time per simulated s (s) | ratio | deepest agent / wall overlap (m) |")
    print("|---|---|---|---|")
    for name, (per, agent, wall) in sorted(best.items(), key=lambda kv: kv[1][0]):
        print(f"| {name} | {per:.4f} | {fastest_j / per:.2f} | {agent:.3f} / {wall:.3f} |")


if __name__ == "__main__":
    main()
