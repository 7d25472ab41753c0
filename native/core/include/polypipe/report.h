// JSON summaries of results, shared by the command-line program and the
// Python bindings so both report the same figures under the same names.
#pragma once

#include <string>

#include "polypipe/pipeline.h"
#include "polypipe/polypipe.h"

namespace polypipe {

// Counts of the skeleton and poly-pipe, topology, timings.
std::string polypipe_report_json(const PolyPipeResult& result);

// The figures of metrics.md: stretch, distances, quad quality, validity.
std::string quality_report_json(const QualityReport& report);

// Both of the above plus the output mesh's counts and all stage timings.
std::string quadrangulation_report_json(const QuadrangulationResult& result);

}  // namespace polypipe
