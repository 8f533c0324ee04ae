#include "sati/planning/srdf.h"

#include <tinyxml2.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace sati::planning {
namespace {

std::string Attr(const tinyxml2::XMLElement* e, const char* name, const std::string& where) {
  const char* v = e->Attribute(name);
  if (v == nullptr) {
    throw std::runtime_error(where + ": <" + e->Name() + "> (line " +
                             std::to_string(e->GetLineNum()) + ") has no '" + name + "' attribute");
  }
  return v;
}

SrdfGroup ParseGroup(const tinyxml2::XMLElement* g, const std::string& where) {
  SrdfGroup group;
  group.name = Attr(g, "name", where);
  for (auto* c = g->FirstChildElement(); c != nullptr; c = c->NextSiblingElement()) {
    const std::string tag = c->Name();
    if (tag == "chain") {
      group.base_link = Attr(c, "base_link", where);
      group.tip_link = Attr(c, "tip_link", where);
    } else if (tag == "joint") {
      group.joints.push_back(Attr(c, "name", where));
    } else if (tag == "group") {
      group.subgroups.push_back(Attr(c, "name", where));
    }
  }
  return group;
}

}  // namespace

Srdf ParseSrdf(const std::string& xml, const std::string& where) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw std::runtime_error(where + ": not valid XML (" + std::string(doc.ErrorStr()) + ")");
  }
  const auto* root = doc.FirstChildElement("robot");
  if (root == nullptr) throw std::runtime_error(where + ": no <robot> root element");
  Srdf srdf;
  if (const char* n = root->Attribute("name")) srdf.robot_name = n;
  for (auto* e = root->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    if (tag == "group") {
      srdf.groups.push_back(ParseGroup(e, where));
    } else if (tag == "group_state") {
      SrdfGroupState state;
      state.name = Attr(e, "name", where);
      state.group = Attr(e, "group", where);
      for (auto* j = e->FirstChildElement("joint"); j != nullptr;
           j = j->NextSiblingElement("joint")) {
        state.positions[Attr(j, "name", where)] = j->DoubleAttribute("value", 0.0);
      }
      srdf.group_states.push_back(std::move(state));
    } else if (tag == "disable_collisions") {
      srdf.disabled_pairs.push_back({Attr(e, "link1", where), Attr(e, "link2", where),
                                     e->Attribute("reason") ? e->Attribute("reason") : ""});
    }
  }
  return srdf;
}

Srdf LoadSrdfFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the SRDF file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseSrdf(ss.str(), path);
}

}  // namespace sati::planning
