#include "sati/protocol/envelope.h"

#include "sati/protocol/op_error.h"
#include "sati/protocol/validator.h"

namespace sati::protocol {
namespace {

/* Bin payloads (point clouds) are referenced in place instead of copied into the zone. */
bool ReferenceBins(msgpack::type::object_type type, std::size_t /*length*/, void* /*user_data*/) {
  return type == msgpack::type::BIN;
}

const msgpack::object* FindKey(const msgpack::object& map, std::string_view key) {
  for (std::uint32_t i = 0; i < map.via.map.size; ++i) {
    const auto& k = map.via.map.ptr[i].key;
    if (k.type == msgpack::type::STR && std::string_view(k.via.str.ptr, k.via.str.size) == key) {
      return &map.via.map.ptr[i].val;
    }
  }
  return nullptr;
}

Value ReadId(const msgpack::object* id) {
  if (id == nullptr) return Value();
  if (id->type == msgpack::type::POSITIVE_INTEGER && id->via.u64 <= static_cast<std::uint64_t>(INT64_MAX)) {
    return Value(static_cast<std::int64_t>(id->via.u64));
  }
  if (id->type == msgpack::type::NEGATIVE_INTEGER) return Value(id->via.i64);
  if (id->type == msgpack::type::STR && id->via.str.size <= 256 &&
      IsValidUtf8(std::string_view(id->via.str.ptr, id->via.str.size))) {
    return Value(std::string(id->via.str.ptr, id->via.str.size));
  }
  return Value();
}

void Unpack(const char* data, std::size_t size, const Limits& limits, msgpack::object_handle& handle) {
  if (size > limits.max_message_bytes) {
    throw InvalidArgument("message is too large: " + std::to_string(size) + " bytes");
  }
  const msgpack::unpack_limit unpack_limits(
      /*array=*/limits.default_max_array_len * 10, /*map=*/limits.default_max_array_len,
      /*str=*/1u << 20, /*bin=*/limits.max_message_bytes, /*ext=*/1u << 10, /*depth=*/limits.max_depth);
  std::size_t offset = 0;
  try {
    handle = msgpack::unpack(data, size, offset, ReferenceBins, nullptr, unpack_limits);
  } catch (const msgpack::size_overflow& e) {
    throw InvalidArgument(std::string("message has an oversized array, map, string or nesting (") + e.what() + ")");
  } catch (const std::exception& e) {
    throw OpError("malformed", std::string("message is not valid msgpack: ") + e.what());
  }
  if (offset != size) {
    throw OpError("malformed", "message has " + std::to_string(size - offset) + " trailing bytes after the msgpack value");
  }
}

/* Packs straight into the reply string, so a large result is not copied again afterwards. */
struct StringStream {
  std::string* out;
  void write(const char* data, std::size_t size) { out->append(data, size); }
};

std::string EncodeReply(const Schema& schema, const Value& id, bool ok, const Value& body) {
  std::string out;
  StringStream stream{&out};
  msgpack::packer<StringStream> pk(stream);
  pk.pack_map(4);
  pk.pack("protocol");
  pk.pack(schema.protocol_version());
  pk.pack("id");
  id.pack(pk);
  pk.pack("ok");
  if (ok) {
    pk.pack_true();
    pk.pack("result");
  } else {
    pk.pack_false();
    pk.pack("error");
  }
  body.pack(pk);
  return out;
}

}  // namespace

void DecodeRequest(const char* data, std::size_t size, const Schema& schema, Request& request) {
  Unpack(data, size, schema.limits(), request.handle);
  const msgpack::object& root = request.handle.get();
  if (root.type != msgpack::type::MAP) {
    throw OpError("bad_request", std::string("request must be a map with protocol, id and op, got ") + TypeName(root));
  }
  for (std::uint32_t i = 0; i < root.via.map.size; ++i) {
    if (root.via.map.ptr[i].key.type != msgpack::type::STR) throw OpError("bad_request", "request has a key that is not a string");
  }
  const msgpack::object* id = FindKey(root, "id");
  request.id = ReadId(id);
  if (id == nullptr) throw OpError("bad_request", "field 'id' is required");
  if (request.id.is_nil()) throw OpError("bad_request", "field 'id' must be an int or a UTF-8 str of at most 256 bytes");

  const msgpack::object* protocol = FindKey(root, "protocol");
  if (protocol == nullptr) throw OpError("bad_request", "field 'protocol' is required");
  if (protocol->type != msgpack::type::POSITIVE_INTEGER) throw OpError("bad_request", "field 'protocol' must be a non-negative int");
  if (protocol->via.u64 != static_cast<std::uint64_t>(schema.protocol_version())) {
    throw OpError("version_mismatch", "client speaks protocol " + std::to_string(protocol->via.u64) +
                                          ", this core speaks protocol " + std::to_string(schema.protocol_version()));
  }
  const msgpack::object* op = FindKey(root, "op");
  if (op == nullptr) throw OpError("bad_request", "field 'op' is required");
  if (op->type != msgpack::type::STR) throw OpError("bad_request", std::string("field 'op' must be a str, got ") + TypeName(*op));
  if (op->via.str.size > 64) throw OpError("unknown_op", "op name is longer than 64 bytes");
  request.op.assign(op->via.str.ptr, op->via.str.size);
  request.spec = schema.FindOp(request.op);
  if (request.spec == nullptr) throw OpError("unknown_op", "unknown op '" + PrintableUtf8(request.op) + "'");

  for (std::uint32_t i = 0; i < root.via.map.size; ++i) {
    const auto& k = root.via.map.ptr[i].key;
    const std::string_view key(k.via.str.ptr, k.via.str.size);
    if (key != "id" && key != "protocol" && key != "op" && key != "args") {
      throw OpError("bad_request", "unknown request field '" + PrintableUtf8(key) + "'");
    }
  }
  const msgpack::object* args = FindKey(root, "args");
  if (args == nullptr || args->type == msgpack::type::NIL) {
    request.empty_args.type = msgpack::type::MAP;
    request.empty_args.via.map.size = 0;
    request.empty_args.via.map.ptr = nullptr;
    args = &request.empty_args;
  }
  ValidateFields(request.spec->request, *args, "args", schema.limits());
  request.args_obj = args;
}

std::string EncodeResult(const Schema& schema, const Value& id, const Value& result) {
  return EncodeReply(schema, id, true, result);
}

std::string EncodeError(const Schema& schema, const Value& id, const std::string& code, const std::string& message) {
  Value error = Value::MakeMap();
  error.set("code", PrintableUtf8(code)).set("message", PrintableUtf8(message));
  return EncodeReply(schema, id, false, error);
}

}  // namespace sati::protocol
