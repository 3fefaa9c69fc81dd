#pragma once
// A bench configuration written back as a bench file: every field, whatever its value, so that
// the text alone says what a session ran on, whatever the defaults of a later version are.
// parseBenchConfig(benchConfigToToml(cfg)) == cfg for every configuration parseBenchConfig can
// produce (a test keeps it so for the default and every committed bench file).

#include <string>

#include "acquisition/bench_config.h"

namespace sb::acq {

// TOML text in the layout of docs/configuration.md, one table per instrument part. Only the keys
// the reader accepts for each link kind are written (no [sim] or [faults] for real instruments;
// their values are the defaults then, which the reader restores).
std::string benchConfigToToml(const BenchConfig& bench);

}  // namespace sb::acq
