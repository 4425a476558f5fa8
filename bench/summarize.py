#!/usr/bin/env python3
"""Markdown tables from `ratbody_bench --benchmark_format=json` output, with vk/ref/OpenBLAS ratios.

    build/bench/ratbody_bench --benchmark_format=json > bench.json && python3 bench/summarize.py bench.json
"""
import json
import re
import sys


def main(path):
    d = json.load(open(path))
    rows = {}
    for b in d["benchmarks"]:
        m = re.match(r"BM_gemm_(vk|ref|openblas)(_cputime)?/M:(\d+)/K:(\d+)/N:(\d+)", b["name"])
        if m:
            kind = m.group(1) + (" (CPU time)" if m.group(2) else "")
            rows.setdefault((int(m.group(3)), int(m.group(4)), int(m.group(5))), {})[kind] = b["GFLOP/s"]
    ctx = d["context"]
    print(f"machine: {ctx.get('host_name', '?')}, {ctx['num_cpus']} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
          f"load average {ctx.get('load_avg', '?')}")
    print()
    print("| M, K, N | vk GFLOP/s | ref GFLOP/s | OpenBLAS GFLOP/s | vk / OpenBLAS | vk / OpenBLAS (process CPU time) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for (M, K, N), r in rows.items():
        vk, ob = r.get("vk", 0), r.get("openblas", 0)
        vkc, obc = r.get("vk (CPU time)", 0), r.get("openblas (CPU time)", 0)
        print(f"| {M}, {K}, {N} | {vk:.1f} | {r.get('ref', 0):.1f} | {ob:.1f} | {vk / ob if ob else 0:.1%} | "
              f"{vkc / obc if obc else 0:.1%} |")
    print()
    print("| benchmark | time | throughput |")
    print("| --- | ---: | ---: |")
    for b in d["benchmarks"]:
        if "Gelem/s" in b:
            print(f"| {b['name']} | {b['real_time']:.2f} {b['time_unit']} | {b['Gelem/s']:.3f} Gelem/s |")


if __name__ == "__main__":
    main(sys.argv[1])
