#include "sati/protocol/value.h"

#include <stdexcept>

namespace sati::protocol {

Value Value::Floats(const double* data, std::size_t n) {
  Array a;
  a.reserve(n);
  for (std::size_t i = 0; i < n; ++i) a.emplace_back(data[i]);
  return Value(std::move(a));
}

Value& Value::set(const std::string& key, Value v) {
  auto* m = std::get_if<Map>(&v_);
  if (m == nullptr) throw std::logic_error("Value::set on a non-map");
  for (auto& [k, e] : *m) {
    if (k == key) {
      e = std::move(v);
      return *this;
    }
  }
  m->emplace_back(key, std::move(v));
  return *this;
}

Value& Value::push(Value v) {
  auto* a = std::get_if<Array>(&v_);
  if (a == nullptr) throw std::logic_error("Value::push on a non-array");
  a->push_back(std::move(v));
  return *this;
}

const Value* Value::find(std::string_view key) const {
  const auto* m = std::get_if<Map>(&v_);
  if (m == nullptr) return nullptr;
  for (const auto& [k, e] : *m) {
    if (k == key) return &e;
  }
  return nullptr;
}

std::string Value::Serialize() const {
  msgpack::sbuffer buffer;
  msgpack::packer<msgpack::sbuffer> pk(buffer);
  pack(pk);
  return std::string(buffer.data(), buffer.size());
}

}  // namespace sati::protocol
