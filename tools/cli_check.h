// pdeanim CLI — one checker for every numeric option of every subcommand.
//
// CLI11's own PositiveNumber lets NaN through (NaN <= 0 is false) and Range prints its
// limits with std::to_string (309 digits for DBL_MAX). These validators parse the text
// themselves, refuse anything that is not a finite number inside the range, and say the
// range in words on one line, e.g.
//   --fps: must be a number from 0.001 to 10000 (frames per second); got 'nan'
// A failed check is bad usage: the CLI exits 2 (tools/pdeanim.cpp).
#pragma once

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace pdeanim::cli {

// "%g" without the exponent noise for round numbers: 0.001, 10000, 1e+30 -> "1e30".
inline std::string humanNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string s = buf;
  // "1e+09" -> "1e9", "1e-05" -> "1e-5".
  const size_t e = s.find('e');
  if (e != std::string::npos) {
    std::string exp = s.substr(e + 1);
    const bool negative = !exp.empty() && exp[0] == '-';
    if (!exp.empty() && (exp[0] == '+' || exp[0] == '-')) exp.erase(0, 1);
    while (exp.size() > 1 && exp[0] == '0') exp.erase(0, 1);
    s = s.substr(0, e + 1) + (negative ? "-" : "") + exp;
  }
  return s;
}

// Parses the whole of `text` as a finite decimal double: [+-] digits [. digits]
// [e [+-] digits]. strtod alone would also take "0x10", " 1", "inf" and "nan".
inline bool parseFiniteNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  size_t i = 0, digits = 0;
  if (text[i] == '+' || text[i] == '-') ++i;
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i, ++digits;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    size_t exp_digits = 0;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  if (i != text.size()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  // Overflow gives +-HUGE_VAL (refused as not finite); underflow a tiny finite value (kept).
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

// A real number in [lo, hi], or (lo, hi] when lo_open. `unit` is shown in parentheses.
inline CLI::Validator numberIn(double lo, double hi, const std::string& unit, bool lo_open = false) {
  const std::string range = lo_open ? "a number greater than " + humanNumber(lo) + " and at most " + humanNumber(hi)
                                    : "a number from " + humanNumber(lo) + " to " + humanNumber(hi);
  const std::string text = "must be " + range + (unit.empty() ? "" : " (" + unit + ")");
  return CLI::Validator(
      [lo, hi, lo_open, text](std::string& input) -> std::string {
        double v = 0.0;
        const bool ok = parseFiniteNumber(input, &v) && (lo_open ? v > lo : v >= lo) && v <= hi;
        return ok ? std::string() : text + "; got '" + input + "'";
      },
      range);
}

// A positive real number of at most hi: (0, hi].
inline CLI::Validator positiveUpTo(double hi, const std::string& unit) { return numberIn(0.0, hi, unit, true); }

// A whole number in [lo, hi] (no sign tricks: "-1" is refused for unsigned options).
inline CLI::Validator wholeIn(uint64_t lo, uint64_t hi, const std::string& unit = "") {
  const std::string range = "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  const std::string text = "must be " + range + (unit.empty() ? "" : " (" + unit + ")");
  return CLI::Validator(
      [lo, hi, text](std::string& input) -> std::string {
        bool ok = !input.empty() && input.size() <= 20;
        for (char c : input) ok = ok && c >= '0' && c <= '9';
        if (ok) {
          errno = 0;
          const unsigned long long v = std::strtoull(input.c_str(), nullptr, 10);
          ok = errno == 0 && v >= lo && v <= hi;
        }
        return ok ? std::string() : text + "; got '" + input + "'";
      },
      range);
}

// "A,B": two whole numbers from 0 to 10^8 (frame indices), nothing else.
inline bool parseFramePair(const std::string& text, int* a, int* b) {
  const size_t comma = text.find(',');
  if (comma == std::string::npos) return false;
  auto one = [](const std::string& t, int* out) {
    if (t.empty() || t.size() > 9) return false;
    for (char c : t)
      if (c < '0' || c > '9') return false;
    const long v = std::strtol(t.c_str(), nullptr, 10);
    if (v > 100000000) return false;
    *out = static_cast<int>(v);
    return true;
  };
  return one(text.substr(0, comma), a) && one(text.substr(comma + 1), b);
}

// "A:B": two whole numbers from 0 to 10^8 with A <= B (a range of source frames).
inline bool parseFrameRange(const std::string& text, uint32_t* a, uint32_t* b) {
  std::string pair = text;
  const size_t colon = pair.find(':');
  if (colon == std::string::npos || pair.find(',') != std::string::npos) return false;
  pair[colon] = ',';
  int x = 0, y = 0;
  if (!parseFramePair(pair, &x, &y) || x > y) return false;
  *a = static_cast<uint32_t>(x);
  *b = static_cast<uint32_t>(y);
  return true;
}

// Shared ranges, so that every subcommand states the same limits.
constexpr double kMinFps = 0.001;      // frames per second
constexpr double kMaxFps = 10000.0;
constexpr double kMaxRelativeError = 1.0;  // a bound larger than the reference length says nothing
constexpr double kMaxAbsoluteError = 1e30; // stored as float32 (error_bound)
constexpr double kMaxSeconds = 1e9;        // |t| of eval / --times: about 31 years
constexpr uint32_t kMaxThreads = 256;

inline CLI::Validator fpsCheck() { return numberIn(kMinFps, kMaxFps, "frames per second"); }
inline CLI::Validator relativeErrorCheck() {
  return positiveUpTo(kMaxRelativeError, "fraction of the reference length, e.g. 1e-3");
}
inline CLI::Validator threadsCheck() { return wholeIn(1, kMaxThreads, "threads"); }
inline CLI::Validator secondsCheck() { return numberIn(-kMaxSeconds, kMaxSeconds, "seconds"); }

}  // namespace pdeanim::cli
