#pragma once
// How tasks copy their filters' beliefs into a RobotSnapshot (tasks/snapshot.hpp).

#include "perception/ball_filter.hpp"
#include "perception/grid_localiser.hpp"
#include "perception/pose_filter.hpp"
#include "tasks/snapshot.hpp"

namespace headstart::tasks {

void FillPoseBelief(const perception::PoseFilter& filter, RobotSnapshot& robot);
void FillBallBelief(const perception::BallFilter& filter, RobotSnapshot& robot);
void FillGridBelief(const perception::GridLocaliser& grid, RobotSnapshot& robot);

}  // namespace headstart::tasks
