// The command channel's gate (telemetry::CommandGate::judge) on any bytes: a
// message from anyone on the LCM bus. Properties: a verdict from the list; an
// accepted message carries pause, resume or stop, the session token, and a
// printable issuer of at most 32 characters; over 256 bytes is never accepted.
#include "fuzz_support.hpp"

#include "backdrive/telemetry/commands.hpp"

#include <cstring>

using namespace backdrive::telemetry;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static CommandGate gate([] {
    CommandPolicy p;
    p.token = "0123456789abcdef0123456789abcdef";  // the corpus's messages carry it
    return p;
  }());
  const CommandRecord r = gate.judge(data, size, static_cast<std::int64_t>(size) * 1000);
  const auto v = static_cast<int>(r.verdict);
  backdrive::fuzz::check(v >= 0 && v <= 6, "a verdict outside the list", std::to_string(v));
  backdrive::fuzz::check(r.size_bytes == static_cast<std::int64_t>(size), "size_bytes is not the message's size");
  backdrive::fuzz::check(r.issuer[kMaxIssuerChars] == '\0', "the issuer is not terminated");
  for (std::size_t i = 0; i < kMaxIssuerChars && r.issuer[i] != '\0'; ++i) {
    backdrive::fuzz::check(r.issuer[i] >= 0x20 && r.issuer[i] < 0x7f, "a non-printable issuer character reached the log");
  }
  if (r.verdict == CommandVerdict::kAccepted) {
    backdrive::fuzz::check(size <= kMaxCommandBytes, "an oversized message was accepted");
    backdrive::fuzz::check(r.command == Command::kPause || r.command == Command::kResume || r.command == Command::kStop,
                           "an accepted command outside pause, resume, stop");
    backdrive::fuzz::check(::memmem(data, size, "0123456789abcdef0123456789abcdef", 32) != nullptr,
                           "accepted without the token in the message");
  }
  return 0;
}
