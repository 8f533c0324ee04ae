#pragma once
/// \file
/// The error every op handler throws to reply with {ok: false, error: {code, message}}.

#include <stdexcept>
#include <string>

namespace sati::protocol {

/// An expected failure of a request: bad input, or a planning / perception status such as
/// `unreachable` or `no_table`. The service loop turns it into an error reply and keeps serving.
/// \param[in] code one of the error codes listed in protocol.json ("errors").
/// \param[in] message a sentence a person understands, naming the offending field if any.
class OpError : public std::runtime_error {
 public:
  OpError(std::string code, const std::string& message)
      : std::runtime_error(message), code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

/// Shorthand for the most common error: an argument that fails validation.
inline OpError InvalidArgument(const std::string& message) {
  return OpError("invalid_argument", message);
}

}  // namespace sati::protocol
