#include "sati/service/op_registry.h"
namespace sati::service {
void RegisterPlanningOps(OpRegistry&) {}
}
