#!/usr/bin/python3
"""Draws `cellframe bench alloc`'s CSV: peak command memory and CPU stall per frame against the
SPU count, one line per strategy and block size (docs/PERF.md "Allocator").

    /usr/bin/python3 tools/plot_alloc_bench.py RESULTS.csv OUT.png

Uses Debian's python3-matplotlib (tools/setup installs it); `cellframe bench alloc --plot` runs it.
"""
import csv
import sys
from collections import defaultdict

try:
    import matplotlib
    matplotlib.use("Agg")  # no display: write the file only
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_alloc_bench.py: matplotlib is missing (apt-get install python3-matplotlib)")


def main(argv):
    if len(argv) != 3:
        sys.exit("usage: plot_alloc_bench.py RESULTS.csv OUT.png")
    series = defaultdict(list)  # (strategy, block size) -> [(spus, peak KiB, stall us, worst us)]
    gpu = ""
    with open(argv[1], newline="") as f:
        for row in csv.DictReader(f):
            gpu = row["gpu"]
            series[(row["strategy"], int(row["block_size"]))].append(
                (int(row["spus"]), float(row["peak_bytes"]) / 1024, float(row["stall_mean_us"]),
                 float(row["stall_max_us"])))
    if not series:
        sys.exit("plot_alloc_bench.py: " + argv[1] + " holds no cases")

    styles = {"blocks": "-o", "ring": "--s", "double": ":^"}
    fig, (mem, stall) = plt.subplots(1, 2, figsize=(12, 4.5))
    for (strategy, block), points in sorted(series.items()):
        points.sort()
        spus = [p[0] for p in points]
        label = f"{strategy} {block // 1024 if block >= 1024 else block}{' KiB' if block >= 1024 else ' B'}"
        mem.plot(spus, [p[1] for p in points], styles.get(strategy, "-"), label=label)
        stall.plot(spus, [p[2] for p in points], styles.get(strategy, "-"), label=label)
    mem.set(title="Peak command memory", xlabel="SPUs", ylabel="KiB")
    stall.set(title="CPU stall per frame (mean)", xlabel="SPUs", ylabel="µs")
    for ax in (mem, stall):
        ax.grid(True, alpha=0.3)
        ax.set_xticks(sorted({p[0] for pts in series.values() for p in pts}))
    mem.legend(fontsize="small")
    fig.suptitle(f"cellframe bench alloc ({gpu} GPU)")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=100)


if __name__ == "__main__":
    main(sys.argv)
