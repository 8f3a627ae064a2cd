#pragma once
/// @file
/// The strict JSON reader of every host-side input file (firmware configuration,
/// simulator scenarios and plant profiles, DP table specs, bus maps, campaigns):
/// nlohmann::json parses, this reads the document against what the program
/// expects. Fields are typed and range-checked, unknown keys are refused, and every
/// error reads "<origin>:<line>:<column>: <json pointer>: <what>", the position
/// from json_position.h (the value's own position, or its parent object's for a
/// missing field).
///
/// Two ways to read an object:
/// - Object: a cursor over one JSON object that records the keys read; done()
///   refuses the rest. Its getters throw FieldError.
/// - a declaration table, Params<S>: each parameter of a struct S declared once
///   (key, type, default, range, unit, doc); read_params() reads an Object into S
///   with it and reference_markdown() prints the table for a README.
/// Reader and check_keys are the same checks over a json value without a cursor.
///
/// Not RT code: strings, heap and exceptions (FieldError) inside the parse; the
/// entry points (parse_text, format) turn them into messages.

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace stride::jsonr {

using nlohmann::json;

/// A field error inside one text: its JSON pointer and what is wrong.
struct FieldError {
  std::string ptr, what;
};
/// An error already formatted with its own file and position (e.g. in an included file).
struct FormattedError {
  std::string message;
};
/// 1-based; 0 when unknown.
struct Position {
  int line = 0;
  int column = 0;
};

[[noreturn]] void fail(const std::string& ptr, const std::string& what);

/// Parses `text`. On a syntax error returns false and, when given, sets *at to the
/// offending character and *what to the parser's message ("parse error at ...").
/// A key given twice in one object is an error too (*at: its second occurrence;
/// *what: "duplicate key \"k\" (first at line N)"), not a silent last-one-wins.
bool parse(const std::string& text, json& out, Position* at, std::string* what);
/// Same; the error as "<origin>:<line>:<column>: JSON parse error ...".
bool parse_text(const std::string& text, const std::string& origin, json& out, std::string* error);
/// Where the value at JSON pointer `ptr` stands in `text` (its nearest existing
/// ancestor for a missing field).
[[nodiscard]] Position position_of(const std::string& text, const std::string& ptr);
/// "<origin>:<line>:<column>: <pointer>: <what>" for a field error in `text`.
[[nodiscard]] std::string format(const std::string& text, const std::string& origin, const FieldError& fe);
/// A number as the messages and the references print it (%g).
[[nodiscard]] std::string number_text(double x);

/// Checks of single values at a known pointer (throw FieldError).
double number_at(const json& v, const std::string& ptr, double lo = -1e300, double hi = 1e300);
long long integer_at(const json& v, const std::string& ptr, long long lo, long long hi);
bool boolean_at(const json& v, const std::string& ptr);
std::string text_at(const json& v, const std::string& ptr);
template <std::size_t N>
std::array<double, N> vec_at(const json& v, const std::string& ptr, double lo = -1e300, double hi = 1e300) {
  if (!v.is_array() || v.size() != N) fail(ptr, "expected an array of " + std::to_string(N) + " numbers");
  std::array<double, N> r{};
  for (std::size_t i = 0; i < N; ++i) r[i] = number_at(v[i], ptr + "/" + std::to_string(i), lo, hi);
  return r;
}

/// The checks of a json value by key, without recording what was read.
class Reader {
 public:
  [[noreturn]] void fail(const std::string& ptr, const std::string& what) const { jsonr::fail(ptr, what); }
  const json* get(const json& obj, const std::string& ptr, const char* key, bool required) const;
  double number_at(const json& v, const std::string& ptr, double lo = -1e300, double hi = 1e300) const {
    return jsonr::number_at(v, ptr, lo, hi);
  }
  double number(const json& obj, const std::string& ptr, const char* key, double def, bool required = false,
                double lo = -1e300, double hi = 1e300) const;
  long long integer_at(const json& v, const std::string& ptr, long long lo, long long hi) const {
    return jsonr::integer_at(v, ptr, lo, hi);
  }
  std::string text(const json& obj, const std::string& ptr, const char* key, const std::string& def,
                   bool required = false) const;
  bool boolean_at(const json& v, const std::string& ptr) const { return jsonr::boolean_at(v, ptr); }
  bool boolean(const json& obj, const std::string& ptr, const char* key, bool def) const;
  template <std::size_t N>
  std::array<double, N> vec_at(const json& v, const std::string& ptr, double lo = -1e300,
                               double hi = 1e300) const {
    return jsonr::vec_at<N>(v, ptr, lo, hi);
  }
  template <std::size_t N>
  std::array<double, N> vec(const json& obj, const std::string& ptr, const char* key,
                            std::array<double, N> def, bool required = false) const {
    const json* v = get(obj, ptr, key, required);
    if (v == nullptr) return def;
    return jsonr::vec_at<N>(*v, ptr + "/" + key);
  }
};

/// Refuses any key of `obj` not in `keys` ("unknown field \"k\" (known: ...)").
void check_keys(const json& obj, const std::string& ptr, std::initializer_list<const char*> keys);
inline void check_keys(const Reader&, const json& obj, const std::string& ptr,
                       std::initializer_list<const char*> keys) {
  check_keys(obj, ptr, keys);
}

/// Keys an Object skips as commentary: exact names, or prefixes ending in '*'.
using CommentKeys = std::vector<std::string>;

/// A cursor over one JSON object: remembers the keys read; done() refuses the others
/// (but the comment keys). It refers to the json value, which must outlive it.
class Object {
 public:
  Object(const json& j, std::string ptr, CommentKeys comments = {});
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;

  /// Whether `k` is present (and a key this object knows, for the unknown-field message).
  [[nodiscard]] bool has(const std::string& k) const {
    known_.insert(k);
    return j_.contains(k);
  }
  [[nodiscard]] std::string ptr() const { return ptr_; }
  [[nodiscard]] std::string ptr(const std::string& k) const { return ptr_ + "/" + escape(k); }
  [[nodiscard]] const json& value() const { return j_; }
  [[nodiscard]] const CommentKeys& comments() const { return comments_; }
  /// The value at `k`, marked read; missing: FieldError "missing required field".
  const json& at(const std::string& k);
  /// The value at `k`, marked read, or nullptr.
  const json* find(const std::string& k);
  /// A child object (same comment keys).
  Object child(const std::string& k) { return Object(at(k), ptr(k), comments_); }

  double number(const std::string& k, double lo, double hi) { return number_at(at(k), ptr(k), lo, hi); }
  double number(const std::string& k, double lo, double hi, double def) {
    return has(k) ? number(k, lo, hi) : def;
  }
  long long integer(const std::string& k, long long lo, long long hi) {
    return integer_at(at(k), ptr(k), lo, hi);
  }
  long long integer(const std::string& k, long long lo, long long hi, long long def) {
    return has(k) ? integer(k, lo, hi) : def;
  }
  bool boolean(const std::string& k) { return boolean_at(at(k), ptr(k)); }
  bool boolean(const std::string& k, bool def) { return has(k) ? boolean(k) : def; }
  std::string text(const std::string& k) { return text_at(at(k), ptr(k)); }
  std::string text(const std::string& k, const std::string& def) { return has(k) ? text(k) : def; }
  template <std::size_t N>
  std::array<double, N> vec(const std::string& k, double lo = -1e300, double hi = 1e300) {
    return vec_at<N>(at(k), ptr(k), lo, hi);
  }
  /// Refuses keys never read.
  void done() const;

  static std::string escape(const std::string& key);

 private:
  [[nodiscard]] bool is_comment(const std::string& k) const;
  const json& j_;
  std::string ptr_;
  CommentKeys comments_;
  std::set<std::string> used_;
  mutable std::set<std::string> known_;
};

/// One declared parameter of a struct S.
template <class S>
struct Param {
  std::string key;
  std::string type;   ///< "number", "integer", "boolean", "string", one of the choices, "[3 numbers]"
  std::string range;  ///< "[lo, hi]" or "" when any value of the type
  std::string unit;   ///< "" when none
  std::string doc;
  bool is_required = false;
  std::function<void(Object&, S&)> read;      ///< reads the present key into S
  std::function<void(S&)> apply_default;      ///< when absent; empty: S keeps its value
  std::function<std::string(const S&)> show;  ///< the value in S, as the reference prints it
  std::string default_text;                   ///< overrides show() in the reference when set

  Param& required() {
    is_required = true;
    return *this;
  }
  /// What the reference prints as the default (e.g. "tau_max_Nm").
  Param& default_is(std::string text) {
    default_text = std::move(text);
    return *this;
  }
};
template <class S>
using Params = std::vector<Param<S>>;

namespace detail {
template <class F, class S>
using Member = std::remove_reference_t<std::invoke_result_t<F, S&>>;
inline std::string range_text(double lo, double hi) {
  return "[" + number_text(lo) + ", " + number_text(hi) + "]";
}
}  // namespace detail

/// A floating-point member, range-checked (NaN and inf refused). `field` returns a
/// reference to it: [](S& s) -> auto& { return s.a.b; }.
template <class S, class F>
Param<S> number(std::string key, F field, double lo, double hi, std::string unit, std::string doc) {
  Param<S> p;
  p.key = key;
  p.type = "number";
  p.range = detail::range_text(lo, hi);
  p.unit = std::move(unit);
  p.doc = std::move(doc);
  p.read = [key, field, lo, hi](Object& o, S& s) {
    field(s) = static_cast<detail::Member<F, S>>(o.number(key, lo, hi));
  };
  p.show = [field](const S& s) { return number_text(static_cast<double>(field(const_cast<S&>(s)))); };
  return p;
}
/// An integer member in [lo, hi].
template <class S, class F>
Param<S> integer(std::string key, F field, long long lo, long long hi, std::string unit, std::string doc) {
  Param<S> p;
  p.key = key;
  p.type = "integer";
  p.range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  p.unit = std::move(unit);
  p.doc = std::move(doc);
  p.read = [key, field, lo, hi](Object& o, S& s) {
    field(s) = static_cast<detail::Member<F, S>>(o.integer(key, lo, hi));
  };
  p.show = [field](const S& s) { return std::to_string(static_cast<long long>(field(const_cast<S&>(s)))); };
  return p;
}
/// A bool member.
template <class S, class F>
Param<S> boolean(std::string key, F field, std::string doc) {
  Param<S> p;
  p.key = key;
  p.type = "boolean";
  p.doc = std::move(doc);
  p.read = [key, field](Object& o, S& s) { field(s) = o.boolean(key); };
  p.show = [field](const S& s) { return std::string(field(const_cast<S&>(s)) ? "true" : "false"); };
  return p;
}
/// A std::string member.
template <class S, class F>
Param<S> text(std::string key, F field, std::string doc) {
  Param<S> p;
  p.key = key;
  p.type = "string";
  p.doc = std::move(doc);
  p.read = [key, field](Object& o, S& s) { field(s) = o.text(key); };
  p.show = [field](const S& s) { return "\"" + field(const_cast<S&>(s)) + "\""; };
  return p;
}
/// An enum (or any value) member chosen by name.
template <class S, class F>
Param<S> choice(std::string key, F field, std::vector<std::pair<std::string, detail::Member<F, S>>> names,
                std::string doc) {
  Param<S> p;
  p.key = key;
  for (const auto& n : names) p.type += (p.type.empty() ? "\"" : " or \"") + n.first + "\"";
  p.doc = std::move(doc);
  p.read = [key, field, names](Object& o, S& s) {
    const std::string v = o.text(key);
    std::string all;
    for (const auto& n : names) {
      if (n.first == v) {
        field(s) = n.second;
        return;
      }
      all += (all.empty() ? "" : ", ") + n.first;
    }
    fail(o.ptr(key), "unknown value \"" + v + "\" (one of: " + all + ")");
  };
  p.show = [field, names](const S& s) {
    for (const auto& n : names)
      if (n.second == field(const_cast<S&>(s))) return "\"" + n.first + "\"";
    return std::string("?");
  };
  return p;
}
/// A std::array<double or float, N> member, each element in [lo, hi].
template <class S, class F>
Param<S> vector(std::string key, F field, double lo, double hi, std::string unit, std::string doc) {
  using A = detail::Member<F, S>;
  constexpr std::size_t N = std::tuple_size_v<A>;
  Param<S> p;
  p.key = key;
  p.type = "[" + std::to_string(N) + " numbers]";
  p.range = detail::range_text(lo, hi);
  p.unit = std::move(unit);
  p.doc = std::move(doc);
  p.read = [key, field, lo, hi](Object& o, S& s) {
    const auto v = o.vec<N>(key, lo, hi);
    for (std::size_t i = 0; i < N; ++i) field(s)[i] = static_cast<typename A::value_type>(v[i]);
  };
  p.show = [field](const S& s) {
    std::string r = "[";
    for (std::size_t i = 0; i < N; ++i)
      r += (i ? ", " : "") + number_text(static_cast<double>(field(const_cast<S&>(s))[i]));
    return r + "]";
  };
  return p;
}
/// A number stored in other units (or derived): `set(s, x)` stores the value read,
/// `get(s)` gives it back in the file's units for the reference; `def`, when not NaN,
/// is applied when the key is absent.
template <class S>
Param<S> scaled(std::string key, std::function<double(const S&)> get, std::function<void(S&, double)> set,
                double lo, double hi, bool integral, std::string unit, std::string doc, double def = NAN) {
  Param<S> p;
  p.key = key;
  p.type = integral ? "integer" : "number";
  p.range = integral ? "[" + std::to_string(static_cast<long long>(lo)) + ", " +
                           std::to_string(static_cast<long long>(hi)) + "]"
                     : detail::range_text(lo, hi);
  p.unit = std::move(unit);
  p.doc = std::move(doc);
  p.read = [key, set, lo, hi, integral](Object& o, S& s) {
    set(s, integral
               ? static_cast<double>(o.integer(key, static_cast<long long>(lo), static_cast<long long>(hi)))
               : o.number(key, lo, hi));
  };
  if (!std::isnan(def)) p.apply_default = [set, def](S& s) { set(s, def); };
  p.show = [get, integral](const S& s) {
    return integral ? std::to_string(static_cast<long long>(std::llround(get(s)))) : number_text(get(s));
  };
  return p;
}

/// Reads every declared key present in `o` into `s`, in the table's order; absent
/// required keys are refused, absent optional ones take apply_default (when
/// declared) or keep S's value. Does not call o.done() (a section may read more).
template <class S>
void read_params(Object& o, const Params<S>& table, S& s) {
  for (const Param<S>& p : table) {
    if (o.has(p.key)) {
      (void)o.at(p.key);
      p.read(o, s);
    } else if (p.is_required) {
      (void)o.at(p.key);  // throws "missing required field"
    } else if (p.apply_default) {
      p.apply_default(s);
    }
  }
}

/// The table as markdown: | key | type | default | range | unit | meaning |, the
/// defaults taken from `defaults` (a value-initialised S after apply_default),
/// keys prefixed with `prefix` (e.g. "walk.dcm.").
template <class S>
std::string reference_markdown(const Params<S>& table, const std::string& prefix, S defaults = S{}) {
  for (const Param<S>& p : table)
    if (p.apply_default) p.apply_default(defaults);
  const auto cell = [](std::string t) {  // a '|' inside a cell would end it
    for (std::size_t i = 0; (i = t.find('|', i)) != std::string::npos; i += 2) t.insert(i, "\\");
    return t;
  };
  std::string md = "| key | type | default | range | unit | meaning |\n|---|---|---|---|---|---|\n";
  for (const Param<S>& p : table) {
    const std::string def =
        p.is_required ? "required" : (!p.default_text.empty() ? p.default_text : p.show(defaults));
    md += "| `" + prefix + p.key + "` | " + p.type + " | " + def + " | " + p.range + " | " + p.unit + " | " +
          cell(p.doc) + " |\n";
  }
  return md;
}

}  // namespace stride::jsonr
