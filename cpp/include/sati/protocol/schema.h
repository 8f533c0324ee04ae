#pragma once
/// \file
/// The protocol schema: python/sati/protocol/{protocol.json, ops/*.json}, embedded at build
/// time. It is the single source of truth for ops, fields, types, limits and error codes;
/// the Python client reads the same files.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace sati::protocol {

/// One op as the schema describes it.
struct OpSpec {
  std::string name;
  std::string module;        ///< the ops/<module>.json file it comes from
  nlohmann::json request;    ///< field name -> field spec (see docs/protocol.md)
  nlohmann::json result;     ///< field name -> field spec
  std::vector<std::string> errors;  ///< op-specific error codes
};

/// Size limits that apply to every request.
struct Limits {
  std::size_t max_message_bytes = 256u << 20;
  std::size_t default_max_array_len = 100000;
  std::size_t default_max_str_len = 4096;
  std::size_t max_depth = 32;
};

class Schema {
 public:
  /// The schema compiled into this binary, parsed once.
  /// \throws std::runtime_error if the embedded files are not valid JSON (a build defect).
  static const Schema& Embedded();

  /// Parses (file name, JSON text) pairs: "protocol.json" plus one file per module.
  /// \throws std::runtime_error naming the file on malformed JSON or a duplicate op.
  static Schema Parse(const std::vector<std::pair<std::string, std::string>>& files);

  int protocol_version() const { return protocol_version_; }
  const Limits& limits() const { return limits_; }
  /// The op, or nullptr when the schema has none of that name.
  const OpSpec* FindOp(std::string_view name) const;
  /// Every op name, sorted.
  std::vector<std::string> OpNames() const;
  bool IsErrorCode(std::string_view code) const;
  /// The request envelope's field specs (protocol, id, op, args).
  const nlohmann::json& request_envelope() const { return request_envelope_; }

 private:
  int protocol_version_ = 0;
  Limits limits_;
  nlohmann::json request_envelope_;
  std::vector<OpSpec> ops_;
  std::vector<std::string> error_codes_;
};

namespace internal {
/// Defined in the generated schema_embed.cc.
const std::vector<std::pair<std::string, std::string>>& embedded_schema_files();
}  // namespace internal

}  // namespace sati::protocol
