#pragma once
/// \file
/// An owning, dynamically typed msgpack value used to build replies.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <msgpack.hpp>

namespace sati::protocol {

/// Bytes that are not owned by the Value: they must outlive the packing of the reply
/// (used to echo a request's payload without copying it).
struct BinRef {
  const char* data = nullptr;
  std::size_t size = 0;
};

/// A msgpack value: nil, bool, int, float, str, bin, array or map. Map keys keep their
/// insertion order so replies read in the order the schema documents them.
class Value {
 public:
  using Array = std::vector<Value>;
  using Map = std::vector<std::pair<std::string, Value>>;
  using Bin = std::vector<std::uint8_t>;

  Value() = default;
  Value(std::nullptr_t) {}
  Value(bool b) : v_(b) {}
  Value(int i) : v_(static_cast<std::int64_t>(i)) {}
  Value(long i) : v_(static_cast<std::int64_t>(i)) {}
  Value(long long i) : v_(static_cast<std::int64_t>(i)) {}
  Value(unsigned i) : v_(static_cast<std::int64_t>(i)) {}
  Value(unsigned long i) : v_(static_cast<std::int64_t>(i)) {}
  Value(unsigned long long i) : v_(static_cast<std::int64_t>(i)) {}
  Value(double d) : v_(d) {}
  Value(float f) : v_(static_cast<double>(f)) {}
  Value(const char* s) : v_(std::string(s)) {}
  Value(std::string s) : v_(std::move(s)) {}
  Value(std::string_view s) : v_(std::string(s)) {}
  Value(Bin b) : v_(std::move(b)) {}
  Value(BinRef b) : v_(b) {}
  Value(Array a) : v_(std::move(a)) {}
  Value(Map m) : v_(std::move(m)) {}

  /// An empty map, to be filled with set().
  static Value MakeMap() { return Value(Map{}); }
  /// An empty array, to be filled with push().
  static Value MakeArray() { return Value(Array{}); }
  /// An array of floats from n doubles.
  static Value Floats(const double* data, std::size_t n);
  /// An array of floats from a vector of doubles.
  static Value Floats(const std::vector<double>& v) { return Floats(v.data(), v.size()); }

  /// Adds (or replaces) key in a map. \throws std::logic_error if this is not a map.
  Value& set(const std::string& key, Value v);
  /// Appends to an array. \throws std::logic_error if this is not an array.
  Value& push(Value v);

  bool is_nil() const { return std::holds_alternative<std::monostate>(v_); }
  bool is_map() const { return std::holds_alternative<Map>(v_); }
  bool is_array() const { return std::holds_alternative<Array>(v_); }
  /// The map entry for key, or nullptr (also when this is not a map).
  const Value* find(std::string_view key) const;
  const Map& as_map() const { return std::get<Map>(v_); }
  const Array& as_array() const { return std::get<Array>(v_); }

  /// Writes this value with a msgpack packer.
  template <typename Stream>
  void pack(msgpack::packer<Stream>& pk) const;

  /// Serializes this value into a msgpack byte string.
  std::string Serialize() const;

 private:
  std::variant<std::monostate, bool, std::int64_t, double, std::string, Bin, BinRef, Array, Map> v_;
};

template <typename Stream>
void Value::pack(msgpack::packer<Stream>& pk) const {
  struct Visitor {
    msgpack::packer<Stream>& pk;
    void operator()(std::monostate) const { pk.pack_nil(); }
    void operator()(bool b) const { b ? pk.pack_true() : pk.pack_false(); }
    void operator()(std::int64_t i) const { pk.pack_int64(i); }
    void operator()(double d) const { pk.pack_double(d); }
    void operator()(const std::string& s) const {
      pk.pack_str(static_cast<std::uint32_t>(s.size()));
      pk.pack_str_body(s.data(), static_cast<std::uint32_t>(s.size()));
    }
    void operator()(const Bin& b) const {
      pk.pack_bin(static_cast<std::uint32_t>(b.size()));
      pk.pack_bin_body(reinterpret_cast<const char*>(b.data()), static_cast<std::uint32_t>(b.size()));
    }
    void operator()(const BinRef& b) const {
      pk.pack_bin(static_cast<std::uint32_t>(b.size));
      pk.pack_bin_body(b.data, static_cast<std::uint32_t>(b.size));
    }
    void operator()(const Array& a) const {
      pk.pack_array(static_cast<std::uint32_t>(a.size()));
      for (const auto& e : a) e.pack(pk);
    }
    void operator()(const Map& m) const {
      pk.pack_map(static_cast<std::uint32_t>(m.size()));
      for (const auto& [k, e] : m) {
        pk.pack_str(static_cast<std::uint32_t>(k.size()));
        pk.pack_str_body(k.data(), static_cast<std::uint32_t>(k.size()));
        e.pack(pk);
      }
    }
  };
  std::visit(Visitor{pk}, v_);
}

}  // namespace sati::protocol
