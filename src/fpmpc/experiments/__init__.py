"""Campaigns and measurements: bench, perf, the paper's reproduction, reports."""
