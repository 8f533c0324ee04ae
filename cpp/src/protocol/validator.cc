#include "sati/protocol/validator.h"

#include <cmath>

#include "sati/protocol/op_error.h"
#include "sati/protocol/view.h"

namespace sati::protocol {
namespace {

/* Length of the well-formed UTF-8 sequence at s[i], or 0 when it is not one. */
std::size_t SequenceLength(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no UTF-16 surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;  // at most U+10FFFF
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  }
  return n;
}

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw InvalidArgument("field '" + PrintableUtf8(path) + "' " + what);
}

/* A key as it may appear in a path: refused (by its printable form) when not UTF-8. */
std::string KeyOf(const msgpack::object& key, const std::string& path) {
  const std::string_view k(key.via.str.ptr, key.via.str.size);
  if (!IsValidUtf8(k)) Fail(path + "." + std::string(k), "has a name that is not valid UTF-8");
  return std::string(k);
}

[[noreturn]] void FailType(const std::string& path, const std::string& expected, const msgpack::object& obj) {
  Fail(path, "must be " + expected + ", got " + TypeName(obj));
}

bool IsInt(const msgpack::object& o) {
  return o.type == msgpack::type::POSITIVE_INTEGER || o.type == msgpack::type::NEGATIVE_INTEGER;
}

bool IsFloat(const msgpack::object& o) {
  return o.type == msgpack::type::FLOAT32 || o.type == msgpack::type::FLOAT64;
}

double AsDouble(const msgpack::object& o) {
  if (o.type == msgpack::type::POSITIVE_INTEGER) return static_cast<double>(o.via.u64);
  if (o.type == msgpack::type::NEGATIVE_INTEGER) return static_cast<double>(o.via.i64);
  return o.via.f64;
}

void CheckRange(const nlohmann::json& spec, double x, const std::string& path) {
  if (spec.contains("min") && x < spec["min"].get<double>()) {
    Fail(path, "must be >= " + spec["min"].dump() + ", got " + std::to_string(x));
  }
  if (spec.contains("max") && x > spec["max"].get<double>()) {
    Fail(path, "must be <= " + spec["max"].dump() + ", got " + std::to_string(x));
  }
}

void ValidateArray(const nlohmann::json& spec, const msgpack::object& obj, const std::string& path,
                   const Limits& limits, std::size_t depth) {
  if (obj.type != msgpack::type::ARRAY) FailType(path, "an array", obj);
  const std::size_t n = obj.via.array.size;
  const std::size_t max_len = spec.value("max_len", limits.default_max_array_len);
  if (spec.contains("len") && n != spec["len"].get<std::size_t>()) {
    Fail(path, "must have exactly " + spec["len"].dump() + " elements, got " + std::to_string(n));
  }
  if (n > max_len) Fail(path, "is too large: " + std::to_string(n) + " elements, at most " + std::to_string(max_len));
  if (spec.contains("min_len") && n < spec["min_len"].get<std::size_t>()) {
    Fail(path, "must have at least " + spec["min_len"].dump() + " elements, got " + std::to_string(n));
  }
  if (!spec.contains("items")) return;
  const auto& items = spec["items"];
  for (std::size_t i = 0; i < n; ++i) {
    ValidateValue(items, obj.via.array.ptr[i], path + "[" + std::to_string(i) + "]", limits, depth + 1);
  }
}

void ValidateMap(const nlohmann::json& spec, const msgpack::object& obj, const std::string& path,
                 const Limits& limits, std::size_t depth) {
  if (obj.type != msgpack::type::MAP) FailType(path, "a map", obj);
  if (spec.contains("fields")) {
    ValidateFields(spec["fields"], obj, path, limits, depth);
    return;
  }
  const auto& m = obj.via.map;
  if (m.size > spec.value("max_len", limits.default_max_array_len)) {
    Fail(path, "has too many entries: " + std::to_string(m.size));
  }
  for (std::uint32_t i = 0; i < m.size; ++i) {
    if (m.ptr[i].key.type != msgpack::type::STR) Fail(path, "has a key that is not a string");
    if (spec.contains("values")) {
      const std::string key = KeyOf(m.ptr[i].key, path);
      ValidateValue(spec["values"], m.ptr[i].val, path + "." + key, limits, depth + 1);
    }
  }
}

}  // namespace

bool IsValidUtf8(std::string_view bytes) {
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = SequenceLength(bytes, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string PrintableUtf8(std::string_view bytes) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size());
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = SequenceLength(bytes, i);
    if (n == 0) {
      const auto c = static_cast<unsigned char>(bytes[i]);
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
      ++i;
    } else {
      out.append(bytes.substr(i, n));
      i += n;
    }
  }
  return out;
}

void ValidateValue(const nlohmann::json& spec, const msgpack::object& obj, const std::string& path,
                   const Limits& limits, std::size_t depth) {
  if (depth > limits.max_depth) Fail(path, "is nested too deeply");
  const std::string type = spec.value("type", "any");
  if (type == "any") {
    if (depth + 1 > limits.max_depth && (obj.type == msgpack::type::ARRAY || obj.type == msgpack::type::MAP)) {
      Fail(path, "is nested too deeply");
    }
    return;
  }
  if (type == "bool") {
    if (obj.type != msgpack::type::BOOLEAN) FailType(path, "a bool", obj);
  } else if (type == "int") {
    if (!IsInt(obj)) FailType(path, "an int", obj);
    if (obj.type == msgpack::type::POSITIVE_INTEGER && obj.via.u64 > static_cast<std::uint64_t>(INT64_MAX)) {
      Fail(path, "does not fit a 64-bit signed int");
    }
    CheckRange(spec, AsDouble(obj), path);
  } else if (type == "float") {
    if (!IsInt(obj) && !IsFloat(obj)) FailType(path, "a number", obj);
    const double x = AsDouble(obj);
    if (!std::isfinite(x) && !spec.value("allow_nonfinite", false)) Fail(path, "must be finite, got " + std::to_string(x));
    CheckRange(spec, x, path);
  } else if (type == "str") {
    if (obj.type != msgpack::type::STR) FailType(path, "a str", obj);
    const std::size_t n = obj.via.str.size;
    if (n > spec.value("max_len", limits.default_max_str_len)) {
      Fail(path, "is too long: " + std::to_string(n) + " bytes");
    }
    if (!IsValidUtf8(std::string_view(obj.via.str.ptr, n))) Fail(path, "is not valid UTF-8");
    if (spec.contains("enum")) {
      const std::string s(obj.via.str.ptr, n);
      bool found = false;
      for (const auto& e : spec["enum"]) found = found || e.get<std::string>() == s;
      if (!found) Fail(path, "must be one of " + spec["enum"].dump() + ", got \"" + s + "\"");
    }
  } else if (type == "bin") {
    if (obj.type != msgpack::type::BIN) FailType(path, "bin (bytes)", obj);
    if (spec.contains("max_bytes") && obj.via.bin.size > spec["max_bytes"].get<std::size_t>()) {
      Fail(path, "is too large: " + std::to_string(obj.via.bin.size) + " bytes");
    }
  } else if (type == "array") {
    ValidateArray(spec, obj, path, limits, depth);
  } else if (type == "map") {
    ValidateMap(spec, obj, path, limits, depth);
  } else {
    throw std::logic_error("protocol schema: unknown type '" + type + "' for " + path);
  }
}

void ValidateFields(const nlohmann::json& fields, const msgpack::object& obj, const std::string& path,
                    const Limits& limits, std::size_t depth) {
  if (obj.type != msgpack::type::MAP) FailType(path, "a map", obj);
  const auto& m = obj.via.map;
  for (std::uint32_t i = 0; i < m.size; ++i) {
    const auto& k = m.ptr[i].key;
    if (k.type != msgpack::type::STR) Fail(path, "has a key that is not a string (" + std::string(TypeName(k)) + ")");
    const std::string key = KeyOf(k, path);
    const auto it = fields.find(key);
    if (it == fields.end()) Fail(path + "." + key, "is not a known field");
    if (m.ptr[i].val.type == msgpack::type::NIL && !it->value("required", true)) continue;
    ValidateValue(*it, m.ptr[i].val, path + "." + key, limits, depth + 1);
  }
  for (const auto& [name, spec] : fields.items()) {
    if (!spec.value("required", true)) continue;
    bool present = false;
    for (std::uint32_t i = 0; i < m.size && !present; ++i) {
      const auto& k = m.ptr[i].key;
      present = std::string_view(k.via.str.ptr, k.via.str.size) == name;
    }
    if (!present) Fail(path + "." + name, "is required");
  }
}

}  // namespace sati::protocol
