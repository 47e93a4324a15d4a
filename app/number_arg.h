// The numbers on suelo's command lines: one parser for app/, so every
// option refuses the same things (empty text, trailing characters, NaN,
// infinities, a value out of its range) the same way.
#pragma once

namespace suelo {

// A finite number in [lo, hi], the whole text (strtod's syntax).
bool parse_real(const char* text, double lo, double hi, double& out);

// A whole number in [lo, hi], the whole text, base 10 (64-bit: a seed spans
// uint32_t on ARM too).
bool parse_whole(const char* text, long long lo, long long hi, long long& out);

// "X,Y", two whole numbers within int.
bool parse_int_pair(const char* text, int& x, int& y);

}  // namespace suelo
