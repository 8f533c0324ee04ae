#include "sati/protocol/view.h"

namespace sati::protocol {

const char* TypeName(const msgpack::object& obj) {
  switch (obj.type) {
    case msgpack::type::NIL: return "nil";
    case msgpack::type::BOOLEAN: return "bool";
    case msgpack::type::POSITIVE_INTEGER:
    case msgpack::type::NEGATIVE_INTEGER: return "int";
    case msgpack::type::FLOAT32:
    case msgpack::type::FLOAT64: return "float";
    case msgpack::type::STR: return "str";
    case msgpack::type::BIN: return "bin";
    case msgpack::type::ARRAY: return "array";
    case msgpack::type::MAP: return "map";
    case msgpack::type::EXT: return "ext";
  }
  return "unknown";
}

void View::Fail(const std::string& expected) const {
  throw InvalidArgument("field '" + path_ + "': expected " + expected + ", got " + TypeName(*obj_));
}

bool View::is_number() const {
  switch (obj_->type) {
    case msgpack::type::POSITIVE_INTEGER:
    case msgpack::type::NEGATIVE_INTEGER:
    case msgpack::type::FLOAT32:
    case msgpack::type::FLOAT64: return true;
    default: return false;
  }
}

std::optional<View> View::find(std::string_view key) const {
  if (obj_->type != msgpack::type::MAP) return std::nullopt;
  const auto& m = obj_->via.map;
  for (std::uint32_t i = 0; i < m.size; ++i) {
    const auto& k = m.ptr[i].key;
    if (k.type == msgpack::type::STR && std::string_view(k.via.str.ptr, k.via.str.size) == key) {
      if (m.ptr[i].val.type == msgpack::type::NIL) return std::nullopt;
      return View(&m.ptr[i].val, path_ + "." + std::string(key));
    }
  }
  return std::nullopt;
}

bool View::has(std::string_view key) const { return find(key).has_value(); }

View View::operator[](std::string_view key) const {
  if (obj_->type != msgpack::type::MAP) Fail("a map");
  auto v = find(key);
  if (!v) throw InvalidArgument("field '" + path_ + "." + std::string(key) + "' is required");
  return *v;
}

std::size_t View::size() const {
  if (obj_->type == msgpack::type::ARRAY) return obj_->via.array.size;
  if (obj_->type == msgpack::type::MAP) return obj_->via.map.size;
  Fail("an array or map");
}

View View::at(std::size_t i) const {
  if (obj_->type != msgpack::type::ARRAY) Fail("an array");
  if (i >= obj_->via.array.size) {
    throw InvalidArgument("field '" + path_ + "': index " + std::to_string(i) + " out of range (size " +
                          std::to_string(obj_->via.array.size) + ")");
  }
  return View(&obj_->via.array.ptr[i], path_ + "[" + std::to_string(i) + "]");
}

bool View::as_bool() const {
  if (obj_->type != msgpack::type::BOOLEAN) Fail("bool");
  return obj_->via.boolean;
}

std::int64_t View::as_int() const {
  if (obj_->type == msgpack::type::POSITIVE_INTEGER) {
    if (obj_->via.u64 > static_cast<std::uint64_t>(INT64_MAX)) Fail("an int that fits 64 bits");
    return static_cast<std::int64_t>(obj_->via.u64);
  }
  if (obj_->type == msgpack::type::NEGATIVE_INTEGER) return obj_->via.i64;
  Fail("int");
}

double View::as_double() const {
  switch (obj_->type) {
    case msgpack::type::POSITIVE_INTEGER: return static_cast<double>(obj_->via.u64);
    case msgpack::type::NEGATIVE_INTEGER: return static_cast<double>(obj_->via.i64);
    case msgpack::type::FLOAT32:
    case msgpack::type::FLOAT64: return obj_->via.f64;
    default: Fail("a number");
  }
}

std::string_view View::as_str() const {
  if (obj_->type != msgpack::type::STR) Fail("str");
  return std::string_view(obj_->via.str.ptr, obj_->via.str.size);
}

std::string_view View::as_bin() const {
  if (obj_->type == msgpack::type::BIN) return std::string_view(obj_->via.bin.ptr, obj_->via.bin.size);
  if (obj_->type == msgpack::type::STR) return std::string_view(obj_->via.str.ptr, obj_->via.str.size);
  Fail("bin");
}

std::vector<double> View::as_doubles() const {
  if (obj_->type != msgpack::type::ARRAY) Fail("an array of numbers");
  std::vector<double> out;
  out.reserve(obj_->via.array.size);
  for (std::size_t i = 0; i < obj_->via.array.size; ++i) out.push_back(at(i).as_double());
  return out;
}

double View::get_or(std::string_view key, double fallback) const {
  auto v = find(key);
  return v ? v->as_double() : fallback;
}

std::int64_t View::get_int_or(std::string_view key, std::int64_t fallback) const {
  auto v = find(key);
  return v ? v->as_int() : fallback;
}

bool View::get_bool_or(std::string_view key, bool fallback) const {
  auto v = find(key);
  return v ? v->as_bool() : fallback;
}

std::string View::get_str_or(std::string_view key, std::string fallback) const {
  auto v = find(key);
  return v ? std::string(v->as_str()) : fallback;
}

}  // namespace sati::protocol
