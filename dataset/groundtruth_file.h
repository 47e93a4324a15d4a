// The ground truth of a recording: mav0/state_groundtruth_estimate0/data.csv
// in the EuRoC layout load_euroc() reads (position, orientation; velocity
// and biases written as 0). `suelo sim --record` writes the simulator's
// truth with it, so that a replay of a simulated run is scored against
// where the robot really went (the thesis's Eq. 6.1 with a true end).
#pragma once

#include <string>
#include <vector>

#include "dataset/euroc_dataset.h"

namespace suelo::hal {

// Writes `poses` (yaw about z only: a ground robot) under `root`. Returns
// 0, or -errno with `error` naming the file.
int write_groundtruth(const std::string& root, const std::vector<GroundTruthPose>& poses,
                      std::string& error);

}  // namespace suelo::hal
