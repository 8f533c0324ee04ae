#pragma once
/// \file
/// The parts of MoveIt's SRDF that the planner uses: planning groups (base -> tip chains or
/// joint lists), named group states and disabled collision pairs.

#include <map>
#include <string>
#include <vector>

namespace sati::planning {

/// A planning group as the SRDF declares it: a <chain base_link tip_link> and/or a list of
/// <joint name>, plus sub-groups (<group name>) whose variables it includes.
struct SrdfGroup {
  std::string name;
  std::string base_link;  ///< empty when the group has no chain
  std::string tip_link;   ///< empty when the group has no chain
  std::vector<std::string> joints;
  std::vector<std::string> subgroups;  ///< <group name> references, resolved by RobotModel
};

/// A <group_state>: joint name -> position (rad or m).
struct SrdfGroupState {
  std::string name;
  std::string group;
  std::map<std::string, double> positions;
};

/// A <disable_collisions link1 link2 reason>.
struct SrdfDisabledPair {
  std::string link1;
  std::string link2;
  std::string reason;
};

struct Srdf {
  std::string robot_name;
  std::vector<SrdfGroup> groups;
  std::vector<SrdfGroupState> group_states;
  std::vector<SrdfDisabledPair> disabled_pairs;
};

/// Parses SRDF XML text.
/// \param[in] xml the document.
/// \param[in] where how error messages name the document (a path).
/// \throws std::runtime_error naming where and the element when the XML is malformed or a
///   required attribute is missing.
Srdf ParseSrdf(const std::string& xml, const std::string& where);

/// Reads and parses an SRDF file. \throws std::runtime_error if unreadable or malformed.
Srdf LoadSrdfFile(const std::string& path);

}  // namespace sati::planning
