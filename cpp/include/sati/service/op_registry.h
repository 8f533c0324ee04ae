#pragma once
/// \file
/// The table of op handlers the core serves.

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sati/protocol/value.h"
#include "sati/protocol/view.h"

namespace sati::service {

/// A handler reads its (already schema-validated) arguments and returns the result map.
/// Expected failures throw protocol::OpError; anything else thrown becomes an `internal`
/// error reply. Handlers run on the service thread, one at a time.
using OpHandler = std::function<protocol::Value(const protocol::View& args)>;

class OpRegistry {
 public:
  /// Registers op. \throws std::logic_error if op is already registered.
  void Add(const std::string& op, OpHandler handler);
  /// The handler, or nullptr.
  const OpHandler* Find(const std::string& op) const;
  /// Registered op names, sorted.
  std::vector<std::string> Names() const;

 private:
  std::map<std::string, OpHandler> handlers_;
};

/// Stops the service loop after the current reply (set by the shutdown op and by signals).
class StopFlag {
 public:
  void Request() { stop_ = true; }
  bool requested() const { return stop_; }

 private:
  volatile bool stop_ = false;
};

/// Each module registers its ops; defined in service_ops.cc, perception_ops.cc, planning_ops.cc.
void RegisterServiceOps(OpRegistry& registry, StopFlag& stop);
void RegisterPerceptionOps(OpRegistry& registry);
void RegisterPlanningOps(OpRegistry& registry);

/// The full table of sati-core: every module's ops. \throws std::logic_error on a duplicate.
OpRegistry MakeCoreRegistry(StopFlag& stop);

}  // namespace sati::service
