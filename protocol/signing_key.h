// The MAVLink 2 signing key shared by the robot and its station: a file
// holding the 32-byte secret as 64 hex digits (a trailing newline allowed).
// Like ssh with its private keys, suelo refuses a key file that anyone but
// its owner can read or write, or that another user owns.
#pragma once

#include <string>

#include "protocol/mavlink.h"

namespace suelo {

// 0 with key filled, or a negative errno with `error` saying what is wrong
// (and how to fix it).
int load_signing_key(const std::string& path, mavlink::SigningKey& key, std::string& error);

// Writes a new random key (getrandom) to path, mode 0600, refusing to
// overwrite an existing file. 0 or a negative errno with `error`.
int create_signing_key(const std::string& path, std::string& error);

}  // namespace suelo
