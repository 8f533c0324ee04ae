#pragma once
/// \file
/// Checks a decoded msgpack value against a field spec of the schema.
///
/// A field spec is a JSON object: {"type": T, ...} with T one of bool, int, float, str, bin,
/// array, map, any. Options: "required" (default true), "min"/"max" (numbers), "enum" (str),
/// "max_len" (str, array; defaults from the schema's limits), "len" (array: exact length),
/// "items" (array: the spec of every element), "fields" (map: the spec of each key; unknown
/// keys are refused), "values" (map with free keys: the spec of every value), "max_bytes" (bin).
/// Floats must be finite unless "allow_nonfinite" is true; ints are accepted where floats are.

#include <string>
#include <string_view>

#include <msgpack.hpp>
#include <nlohmann/json.hpp>

#include "sati/protocol/schema.h"

namespace sati::protocol {

/// Validates one value.
/// \param[in] spec the field spec.
/// \param[in] obj the value.
/// \param[in] path how messages name the value ("args.cloud.width").
/// \throws OpError("invalid_argument") with a message naming path on the first violation.
void ValidateValue(const nlohmann::json& spec, const msgpack::object& obj, const std::string& path,
                   const Limits& limits, std::size_t depth = 0);

/// Validates a map against a set of field specs (name -> spec): every required field is
/// present, no unknown field, each value valid.
/// \throws OpError("invalid_argument") naming the first offending field.
void ValidateFields(const nlohmann::json& fields, const msgpack::object& obj, const std::string& path,
                    const Limits& limits, std::size_t depth = 0);

/// Whether bytes are well-formed UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool IsValidUtf8(std::string_view bytes);

/// The bytes as valid UTF-8 for a reply: each byte that is not part of a well-formed
/// sequence becomes the four characters "\\xNN". Messages that quote what a client sent
/// (field names, op names, strings) pass through this, so no reply carries invalid UTF-8.
std::string PrintableUtf8(std::string_view bytes);

}  // namespace sati::protocol
