#include "sati/service/op_registry.h"

namespace sati::service {

OpRegistry MakeCoreRegistry(StopFlag& stop) {
  OpRegistry registry;
  RegisterServiceOps(registry, stop);
  RegisterPerceptionOps(registry);
  RegisterPlanningOps(registry);
  return registry;
}

}  // namespace sati::service
