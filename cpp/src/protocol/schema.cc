#include "sati/protocol/schema.h"

#include <algorithm>
#include <stdexcept>

namespace sati::protocol {
namespace {

nlohmann::json ParseFile(const std::string& name, const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("protocol schema file " + name + " is not valid JSON: " + e.what());
  }
}

}  // namespace

Schema Schema::Parse(const std::vector<std::pair<std::string, std::string>>& files) {
  Schema schema;
  bool have_protocol = false;
  for (const auto& [name, text] : files) {
    const nlohmann::json doc = ParseFile(name, text);
    if (name == "protocol.json") {
      have_protocol = true;
      schema.protocol_version_ = doc.at("protocol_version").get<int>();
      schema.request_envelope_ = doc.at("request");
      const auto& limits = doc.at("limits");
      schema.limits_.max_message_bytes = limits.at("max_message_bytes").get<std::size_t>();
      schema.limits_.default_max_array_len = limits.at("default_max_array_len").get<std::size_t>();
      schema.limits_.default_max_str_len = limits.at("default_max_str_len").get<std::size_t>();
      schema.limits_.max_depth = limits.at("max_depth").get<std::size_t>();
      for (const auto& [code, doc_text] : doc.at("errors").items()) schema.error_codes_.push_back(code);
      continue;
    }
    const std::string module = doc.at("module").get<std::string>();
    for (const auto& [op_name, op] : doc.at("ops").items()) {
      if (schema.FindOp(op_name) != nullptr) {
        throw std::runtime_error("protocol schema: op '" + op_name + "' is defined twice (again in " + name + ")");
      }
      OpSpec spec;
      spec.name = op_name;
      spec.module = module;
      spec.request = op.value("request", nlohmann::json::object());
      spec.result = op.value("result", nlohmann::json::object());
      spec.errors = op.value("errors", std::vector<std::string>{});
      schema.ops_.push_back(std::move(spec));
    }
  }
  if (!have_protocol) throw std::runtime_error("protocol schema: protocol.json is missing");
  return schema;
}

const Schema& Schema::Embedded() {
  static const Schema schema = Parse(internal::embedded_schema_files());
  return schema;
}

const OpSpec* Schema::FindOp(std::string_view name) const {
  for (const auto& op : ops_) {
    if (op.name == name) return &op;
  }
  return nullptr;
}

std::vector<std::string> Schema::OpNames() const {
  std::vector<std::string> names;
  for (const auto& op : ops_) names.push_back(op.name);
  std::sort(names.begin(), names.end());
  return names;
}

bool Schema::IsErrorCode(std::string_view code) const {
  return std::find(error_codes_.begin(), error_codes_.end(), code) != error_codes_.end();
}

}  // namespace sati::protocol
