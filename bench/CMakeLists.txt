# Benchmarks (Google Benchmark and the `cellframe bench` harness) arrive with the modules they
# measure; figures are recorded in docs/PERF.md.
