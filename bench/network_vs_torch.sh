#!/bin/sh
# The network core against its PyTorch peer (bench/RESULTS.md, "The network core against PyTorch"): ratbody's
# ref rows and the peer back to back, then the vk rows, then ref and the peer again; the load average before
# each part, since the machines are shared.  Usage: bench/network_vs_torch.sh [BUILD_DIR]
set -e
BUILD=${1:-build}
BENCH="$BUILD/bench/ratbody_bench --benchmark_filter"
for round in 1 2; do
  echo "== round $round"
  uptime; $BENCH='network_.*/ref/' 2>/dev/null | grep network
  uptime; /usr/bin/python3 bench/peer_torch.py
  if [ $round = 1 ]; then uptime; $BENCH='network_.*/vk/' 2>/dev/null | grep network; fi
done
uptime
