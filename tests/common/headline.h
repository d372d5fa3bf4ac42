// The headline bounds in gtest: the one table (validation/report.h HeadlineBounds) that the
// demo's report, the tests and the README take.
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "validation/report.h"

namespace panoptes::testing {

// EXPECT_TRUE(WithinHeadlineBound("rig.cam1_swir.rot_err_deg", err)): the value against the
// first bound whose pattern matches the concrete metrics.json path (a failure when none does).
inline ::testing::AssertionResult WithinHeadlineBound(const std::string& path, double value, bool quick_run = false) {
  const auto* b = validation::report::FindHeadlineBound(path);
  if (!b) return ::testing::AssertionFailure() << "no headline bound matches " << path;
  if (b->Holds(value, quick_run)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << path << " = " << value << ", bound " << b->Text(quick_run) << " (" << b->source << ")";
}

// Every headline bound under `prefix` ("imu", "pano.with_range") against a metrics.json section
// (the stage's metrics, keyed below the prefix): each must match at least one number and hold.
inline ::testing::AssertionResult HeadlinesHold(const nlohmann::json& section, const std::string& prefix, bool quick_run = false) {
  int checked = 0;
  for (const auto& b : validation::report::HeadlineBounds()) {
    if (b.path.rfind(prefix + ".", 0) != 0) continue;
    const auto found = validation::report::Lookup(section, b.path.substr(prefix.size() + 1));
    if (found.empty()) return ::testing::AssertionFailure() << b.path << ": not in the metrics";
    for (const auto& [path, v] : found) {
      if (!v.is_number()) return ::testing::AssertionFailure() << prefix << "." << path << " = " << v.dump() << ", not a number";
      if (!b.Holds(v.get<double>(), quick_run))
        return ::testing::AssertionFailure() << prefix << "." << path << " = " << v.get<double>() << ", bound " << b.Text(quick_run) << " (" << b.source << ")";
      ++checked;
    }
  }
  if (checked == 0) return ::testing::AssertionFailure() << "no headline bound under " << prefix;
  return ::testing::AssertionSuccess();
}

}  // namespace panoptes::testing
