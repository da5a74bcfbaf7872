"""Benchmarks (`make bench`): each bench_*.py module has a `main()` writing bench/results/*.json."""
