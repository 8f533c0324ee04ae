#include "sati/service/op_registry.h"

#include <stdexcept>

namespace sati::service {

void OpRegistry::Add(const std::string& op, OpHandler handler) {
  if (!handlers_.emplace(op, std::move(handler)).second) {
    throw std::logic_error("op '" + op + "' is registered twice");
  }
}

const OpHandler* OpRegistry::Find(const std::string& op) const {
  const auto it = handlers_.find(op);
  return it == handlers_.end() ? nullptr : &it->second;
}

std::vector<std::string> OpRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, handler] : handlers_) names.push_back(name);
  return names;
}

}  // namespace sati::service
