#include "motion_bound.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

namespace sati::planning::internal {

std::vector<std::pair<int, double>> MotionArms(const RobotModel& model, int link, double radius,
                                               int above) {
  std::map<int, double> arms;
  double reach = radius;  // bound on the distance of any body point from the current frame
  for (int l = link; l >= 0 && l != above && model.links()[l].parent_joint >= 0;) {
    const Joint& j = model.joints()[model.links()[l].parent_joint];
    const int driver = j.variable >= 0 ? j.variable : j.mimic_variable;
    const double gain = j.variable >= 0 ? 1.0 : std::abs(j.mimic_multiplier);
    if (driver >= 0) {
      arms[driver] += gain * (j.type == JointType::kPrismatic ? 1.0 : reach);
      if (j.type == JointType::kPrismatic) {
        const Variable& v = model.variables()[driver];
        reach += gain * std::max(std::abs(v.lower), std::abs(v.upper));
      }
    }
    if (j.type == JointType::kPrismatic) reach += std::abs(j.mimic_offset);
    reach += j.origin.translation().norm();
    l = j.parent_link;
  }
  return {arms.begin(), arms.end()};
}

int CommonAncestor(const RobotModel& model, int a, int b) {
  auto parent = [&](int l) {
    const int j = model.links()[l].parent_joint;
    return j >= 0 ? model.joints()[j].parent_link : -1;
  };
  std::vector<int> up;
  for (int l = a; l >= 0; l = parent(l)) up.push_back(l);
  for (int l = b; l >= 0; l = parent(l)) {
    if (std::find(up.begin(), up.end(), l) != up.end()) return l;
  }
  return -1;
}

}  // namespace sati::planning::internal
