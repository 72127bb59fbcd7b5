#pragma once
// The world a job runs in: the experiment's shared world, or, when the job's sweep point sets a key
// of a world section (field, physics, humanoid, robosapien), a world built from its own config.

#include <memory>

#include "farm/experiment.hpp"
#include "farm/job.hpp"

namespace headstart::farm {

/// Throws InputError like BuildWorldSpec.
std::shared_ptr<const sim::WorldSpec> WorldFor(const JobSpec& job,
                                               const ExperimentSpec& experiment);

}  // namespace headstart::farm
