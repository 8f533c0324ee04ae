#pragma once
/// \file
/// A read-only, non-owning view of a decoded (and schema-validated) msgpack request.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <msgpack.hpp>

#include "sati/protocol/op_error.h"

namespace sati::protocol {

/// Reads fields of a msgpack object by name, with the field's path ("args.cloud.width") kept
/// for error messages. Accessors throw OpError("invalid_argument") naming the path when the
/// value has another type; after schema validation that only happens for fields the schema
/// types as "any".
class View {
 public:
  /// \param[in] obj the object; must outlive the view (it lives in the request's zone).
  /// \param[in] path how error messages name this value.
  View(const msgpack::object* obj, std::string path) : obj_(obj), path_(std::move(path)) {}

  const std::string& path() const { return path_; }
  const msgpack::object& object() const { return *obj_; }

  bool is_nil() const { return obj_->type == msgpack::type::NIL; }
  bool is_map() const { return obj_->type == msgpack::type::MAP; }
  bool is_array() const { return obj_->type == msgpack::type::ARRAY; }
  bool is_str() const { return obj_->type == msgpack::type::STR; }
  bool is_number() const;

  /// True when this is a map that holds key with a non-nil value.
  bool has(std::string_view key) const;
  /// The value under key. \throws OpError if this is not a map or key is absent.
  View operator[](std::string_view key) const;
  /// The value under key, or nullopt when absent or nil.
  std::optional<View> find(std::string_view key) const;

  /// Number of elements of an array or entries of a map.
  std::size_t size() const;
  /// Element i of an array. \throws OpError if out of range or not an array.
  View at(std::size_t i) const;

  bool as_bool() const;
  std::int64_t as_int() const;
  /// A number (int or float) as double; finiteness is the schema's job.
  double as_double() const;
  std::string_view as_str() const;
  /// Raw bytes of a bin (or str) value, without copying.
  std::string_view as_bin() const;
  /// An array of numbers.
  std::vector<double> as_doubles() const;
  /// An array of exactly N numbers. \throws OpError if the length differs.
  template <std::size_t N>
  std::array<double, N> as_fixed() const {
    std::array<double, N> out{};
    if (size() != N) Fail("an array of " + std::to_string(N) + " numbers");
    for (std::size_t i = 0; i < N; ++i) out[i] = at(i).as_double();
    return out;
  }

  /// Convenience: the value under key, or fallback when absent.
  double get_or(std::string_view key, double fallback) const;
  std::int64_t get_int_or(std::string_view key, std::int64_t fallback) const;
  bool get_bool_or(std::string_view key, bool fallback) const;
  std::string get_str_or(std::string_view key, std::string fallback) const;

 private:
  [[noreturn]] void Fail(const std::string& expected) const;

  const msgpack::object* obj_;
  std::string path_;
};

/// The msgpack type name used in error messages ("int", "str", "map", ...).
const char* TypeName(const msgpack::object& obj);

}  // namespace sati::protocol
