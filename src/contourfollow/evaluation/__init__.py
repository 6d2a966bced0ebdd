"""Metrics, plots, campaigns, comparisons, benchmarks and baseline controllers."""
