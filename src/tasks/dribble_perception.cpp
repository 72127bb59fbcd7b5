#include "tasks/dribble_perception.hpp"

#include <cmath>

namespace headstart::tasks {

namespace {

Vec2 LocalPoint(const Detection& d) {
  return {d.range_m * std::cos(d.bearing_rad), d.range_m * std::sin(d.bearing_rad)};
}

Pose2 Compose(const Pose2& pose, const Odometry& odometry) {
  const Vec2 p = pose.ToParent({odometry.dx_m, odometry.dy_m});
  return {p.x(), p.y(), WrapAngle(pose.phi + odometry.dphi_rad)};
}

}  // namespace

DribblePerception::DribblePerception(const DribbleSpec& spec, const FieldSpec& field,
                                     const Pose2& start_pose, int attacked_goal)
    : spec_(spec), field_(field), attacked_goal_(attacked_goal) {
  // Goal A seen from the field is goal B turned by 180 degrees: post 2 stands where post 3 does
  // (on the attacker's left), post 1 where post 4 does, so the one-post geometry below holds.
  if (attacked_goal == 0) {
    post_ids_[0] = ObjectId::kPost2;
    post_ids_[1] = ObjectId::kPost1;
  }
  if (spec.state_source != DribbleStateSource::kLocalisation) return;
  if (spec.robot == sim::RobotKind::kRoboSapien) {
    grid_.emplace(field);
    grid_->Reset(start_pose, 0.2, 0.2);
  } else {
    filter_.emplace(field, perception::PoseFilterParams{}, start_pose);
  }
}

Pose2 DribblePerception::Estimate() const {
  if (grid_) return grid_->Estimate().mean;
  if (filter_) return filter_->pose();
  return odometry_pose_;
}

void DribblePerception::Update(const Odometry& odometry, double dt_s, const CameraFrame& frame) {
  if (grid_) grid_->Predict(odometry);
  if (filter_) filter_->Predict(odometry, dt_s);
  odometry_pose_ = Compose(odometry_pose_, odometry);
  if (grid_) grid_->Update(frame);
  if (filter_) filter_->Update(frame);

  // Goal B from its posts (3 and 4): the midpoint when both are in this frame, else the one post.
  const Detection* posts[2] = {nullptr, nullptr};
  const Detection* ball = nullptr;
  for (const Detection& d : frame.detections) {
    if (d.object == ObjectId::kBall) ball = &d;
    if (d.object == post_ids_[0]) posts[0] = &d;
    if (d.object == post_ids_[1]) posts[1] = &d;
  }
  const Pose2 frame_pose = Estimate();  // odometry pose (vision) or field estimate (localisation)
  if (ball) ball_ = {frame_pose.ToParent(LocalPoint(*ball)), frame.time_s};
  if (spec_.state_source == DribbleStateSource::kVision) {
    for (int i = 0; i < 2; ++i) {
      if (!posts[i]) continue;
      const Vec2 point = frame_pose.ToParent(LocalPoint(*posts[i]));
      int slot = i;
      // A lone post's side is unknown: it is the remembered post it lies nearer to.
      const int other = 1 - i;
      if (!posts[i]->side_known && frame.time_s - posts_[other].time_s <= spec_.goal_memory_s &&
          (frame.time_s - posts_[i].time_s > spec_.goal_memory_s ||
           (point - posts_[other].point).norm() < (point - posts_[i].point).norm())) {
        slot = other;
      }
      posts_[slot] = {point, frame.time_s};
    }
  }
}

DribblePerception::Remembered DribblePerception::Remember(double time_s) const {
  Remembered m;
  m.pose = Estimate();
  const bool localised = spec_.state_source == DribbleStateSource::kLocalisation;
  const double ball_memory = localised ? spec_.ball_memory_s : spec_.memory_s;
  if (time_s - ball_.time_s <= ball_memory) {
    m.ball_known = true;
    m.ball = ball_.point;
  }
  if (localised) {
    m.goal_known = true;
    m.goal = field_.GoalCentre(attacked_goal_);
  } else {
    // Goal B: the midpoint of its posts when both are remembered, else the one remembered post.
    const bool known[2] = {time_s - posts_[0].time_s <= spec_.goal_memory_s,
                           time_s - posts_[1].time_s <= spec_.goal_memory_s};
    if (known[0] || known[1]) {
      m.goal_known = true;
      if (known[0] && known[1]) {
        m.goal = 0.5 * (posts_[0].point + posts_[1].point);
      } else {
        // One post: the centre lies half a goal width across the line of sight, to the right of
        // post 3 (the +y post) and to the left of post 4, as seen from the field.
        const int i = known[0] ? 0 : 1;
        const Vec2 sight = (posts_[i].point - m.pose.position()).normalized();
        const Vec2 across = i == 0 ? Vec2(sight.y(), -sight.x()) : Vec2(-sight.y(), sight.x());
        m.goal = posts_[i].point + 0.5 * (field_.goal_width_m + field_.post_diameter_m) * across;
      }
    }
  }
  return m;
}

DribbleObservation DribblePerception::Observe(double time_s) const {
  const Remembered m = Remember(time_s);
  DribbleObservation o;
  if (m.ball_known) {
    const RangeBearing rb = ToRangeBearing(m.pose, m.ball);
    o.ball_range_m = rb.range;
    o.ball_bearing_rad = rb.bearing;
  }
  if (m.goal_known) {
    const RangeBearing rb = ToRangeBearing(m.pose, m.goal);
    o.goal_range_m = rb.range;
    o.goal_bearing_rad = rb.bearing;
  }
  return o;
}

}  // namespace headstart::tasks
