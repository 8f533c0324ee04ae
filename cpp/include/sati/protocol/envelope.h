#pragma once
/// \file
/// Decoding request frames and encoding reply frames.

#include <cstddef>
#include <string>

#include <msgpack.hpp>

#include "sati/protocol/schema.h"
#include "sati/protocol/value.h"
#include "sati/protocol/view.h"

namespace sati::protocol {

/// A decoded request. The msgpack zone lives in `handle`; `args` points into it, and bin
/// fields point into the original frame, which must outlive the request.
struct Request {
  msgpack::object_handle handle;
  Value id;             ///< copied into the reply (int or str; nil when unreadable)
  std::string op;
  const OpSpec* spec = nullptr;
  msgpack::object empty_args;  ///< stands in for args when the request has none
  const msgpack::object* args_obj = nullptr;

  View args() const { return View(args_obj, "args"); }
};

/// Decodes and validates one request frame: msgpack, envelope, protocol version, op name,
/// and the op's arguments against the schema.
/// \param[in] data,size the frame; bin arguments reference it without copying.
/// \param[out] request filled as far as decoding got (id is set as soon as it is readable,
///   so that an error reply can carry it).
/// \throws OpError with code malformed, bad_request, version_mismatch, unknown_op or
///   invalid_argument.
void DecodeRequest(const char* data, std::size_t size, const Schema& schema, Request& request);

/// Encodes a success reply {protocol, id, ok: true, result}.
std::string EncodeResult(const Schema& schema, const Value& id, const Value& result);
/// Encodes an error reply {protocol, id, ok: false, error: {code, message}}.
std::string EncodeError(const Schema& schema, const Value& id, const std::string& code,
                        const std::string& message);

}  // namespace sati::protocol
