//! Throughput measurements behind `forage bench` (in progress).
