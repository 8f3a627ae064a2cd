#pragma once
// The strict JSON reader of simhost's input files (scenarios, plant profiles): typed,
// range-checked fields, unknown keys refused, and every error as
// "<origin>:<line>: <json pointer>: <what>" (lines from drivers/json_position).
// Internal to simhost/src. Not RT code (strings, heap, exceptions inside the parse).

#include <cmath>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "stride/drivers/json_position.h"

namespace stride::simhost::jsonr {

using nlohmann::json;

/// A field error inside one text: its JSON pointer and what is wrong.
struct FieldError {
  std::string ptr, what;
};
/// An error already formatted with its own file and line (e.g. in an included profile).
struct FormattedError {
  std::string message;
};

class Reader {
 public:
  [[noreturn]] void fail(const std::string& ptr, const std::string& what) const { throw FieldError{ptr, what}; }

  const json* get(const json& obj, const std::string& ptr, const char* key, bool required) const {
    if (!obj.is_object()) fail(ptr, "expected an object");
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) fail(ptr + "/" + key, std::string("missing required field \"") + key + "\"");
      return nullptr;
    }
    return &*it;
  }
  /// Checks a number already found at `ptr`.
  double number_at(const json& v, const std::string& ptr, double lo = -1e300, double hi = 1e300) const {
    if (!v.is_number()) fail(ptr, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < lo || d > hi) {
      std::ostringstream os;
      os << "value " << d << " out of range [" << lo << ", " << hi << "]";
      fail(ptr, os.str());
    }
    return d;
  }
  double number(const json& obj, const std::string& ptr, const char* key, double def, bool required = false,
                double lo = -1e300, double hi = 1e300) const {
    const json* v = get(obj, ptr, key, required);
    if (v == nullptr) return def;
    return number_at(*v, ptr + "/" + key, lo, hi);
  }
  /// An integer in [lo, hi].
  long long integer_at(const json& v, const std::string& ptr, long long lo, long long hi) const {
    if (!v.is_number_integer()) fail(ptr, "expected an integer");
    const long long n = v.get<long long>();
    if (n < lo || n > hi)
      fail(ptr, "value " + std::to_string(n) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return n;
  }
  std::string text(const json& obj, const std::string& ptr, const char* key, const std::string& def,
                   bool required = false) const {
    const json* v = get(obj, ptr, key, required);
    if (v == nullptr) return def;
    if (!v->is_string()) fail(ptr + "/" + key, "expected a string");
    return v->get<std::string>();
  }
  bool boolean_at(const json& v, const std::string& ptr) const {
    if (!v.is_boolean()) fail(ptr, "expected true or false");
    return v.get<bool>();
  }
  bool boolean(const json& obj, const std::string& ptr, const char* key, bool def) const {
    const json* v = get(obj, ptr, key, false);
    if (v == nullptr) return def;
    return boolean_at(*v, ptr + "/" + key);
  }
  template <std::size_t N>
  std::array<double, N> vec_at(const json& v, const std::string& ptr, double lo = -1e300, double hi = 1e300) const {
    if (!v.is_array() || v.size() != N) fail(ptr, "expected an array of " + std::to_string(N) + " numbers");
    std::array<double, N> r{};
    for (std::size_t i = 0; i < N; ++i) {
      const std::string p = ptr + "/" + std::to_string(i);
      if (!v[i].is_number()) fail(p, "expected a number");
      r[i] = v[i].get<double>();
      if (!std::isfinite(r[i])) fail(p, "not finite");
      if (r[i] < lo || r[i] > hi) number_at(v[i], p, lo, hi);
    }
    return r;
  }
  template <std::size_t N>
  std::array<double, N> vec(const json& obj, const std::string& ptr, const char* key, std::array<double, N> def,
                            bool required = false) const {
    const json* v = get(obj, ptr, key, required);
    if (v == nullptr) return def;
    return vec_at<N>(*v, ptr + "/" + key);
  }
};

/// Refuses any key of `obj` not in `keys`.
inline void check_keys(const Reader& r, const json& obj, const std::string& ptr,
                       std::initializer_list<const char*> keys) {
  if (!obj.is_object()) r.fail(ptr, "expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      r.fail(ptr + "/" + it.key(), "unknown field \"" + it.key() + "\" (known: " + list + ")");
    }
  }
}

/// Parses `text`; on a syntax error returns false with "<origin>:<line>: JSON parse error ...".
inline bool parse_text(const std::string& text, const std::string& origin, json& out, std::string* error) {
  try {
    out = json::parse(text);
  } catch (const json::parse_error& e) {
    if (error) {
      // e.byte is 1-based, the position of the offending character.
      const std::size_t at = e.byte > 0 ? e.byte - 1 : 0;
      std::string what = e.what();
      const auto colon = what.find("parse error");
      if (colon != std::string::npos) what = what.substr(colon);
      *error = origin + ":" + std::to_string(json_position::lineOf(text, at)) + ": JSON " + what;
    }
    return false;
  }
  return true;
}

/// "<origin>:<line>: <pointer>: <what>" for a field error in `text`.
inline std::string format(const std::string& text, const std::string& origin, const FieldError& fe) {
  const json_position::PositionIndex idx(text);
  return origin + ":" + std::to_string(json_position::lineOf(text, idx.offset(fe.ptr))) + ": " +
         (fe.ptr.empty() ? "/" : fe.ptr) + ": " + fe.what;
}

}  // namespace stride::simhost::jsonr
