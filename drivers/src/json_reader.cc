// The strict JSON reader (see json_reader.h).
#include "stride/drivers/json_reader.h"

#include "stride/drivers/json_position.h"

#include <map>
#include <string>
#include <vector>

namespace stride::jsonr {

void fail(const std::string& ptr, const std::string& what) { throw FieldError{ptr, what}; }

std::string number_text(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

namespace {

// A key met twice in one object (RFC 8259 leaves the meaning open; nlohmann keeps the
// last). Keys are counted in text order, so the scanner of json_position finds them.
struct DuplicateKey {
  std::string key;
  std::size_t ordinal = 0, first_ordinal = 0;
};

}  // namespace

bool parse(const std::string& text, json& out, Position* at, std::string* what) {
  try {
    std::vector<std::map<std::string, std::size_t>> open;  // each open object's keys -> ordinal
    std::size_t keys = 0;
    const json::parser_callback_t refuse_duplicates = [&](int, json::parse_event_t ev, json& parsed) {
      if (ev == json::parse_event_t::object_start) {
        open.emplace_back();
      } else if (ev == json::parse_event_t::object_end) {
        if (!open.empty()) open.pop_back();
      } else if (ev == json::parse_event_t::key && !open.empty()) {
        const auto [it, fresh] = open.back().emplace(parsed.get<std::string>(), keys);
        if (!fresh) throw DuplicateKey{it->first, keys, it->second};
        ++keys;
      }
      return true;
    };
    out = json::parse(text, refuse_duplicates, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const DuplicateKey& d) {
    const json_position::PositionIndex idx(text);
    if (at != nullptr) json_position::line_column(text, idx.nthKeyOffset(d.ordinal), at->line, at->column);
    if (what != nullptr)
      *what = "duplicate key \"" + d.key + "\" (first at line " +
              std::to_string(json_position::line_of(text, idx.nthKeyOffset(d.first_ordinal))) + ")";
    return false;
  } catch (const json::parse_error& e) {
    // e.byte is 1-based, the position of the offending character.
    if (at != nullptr) json_position::line_column(text, e.byte > 0 ? e.byte - 1 : 0, at->line, at->column);
    if (what != nullptr) {
      *what = e.what();
      const auto p = what->find("parse error");
      if (p != std::string::npos) *what = what->substr(p);
    }
    return false;
  } catch (const json::out_of_range& e) {
    // A number too large for a double ("number overflow parsing '1e999'"): no byte offset in
    // the exception, so the position is that of the number's text.
    const std::string msg = e.what();
    const auto q0 = msg.find("parsing '");
    const auto q1 = q0 == std::string::npos ? std::string::npos : msg.find('\'', q0 + 9);
    const std::size_t off =
        q1 == std::string::npos ? std::string::npos : text.find(msg.substr(q0 + 9, q1 - q0 - 9));
    if (at != nullptr)
      json_position::line_column(text, off == std::string::npos ? 0 : off, at->line, at->column);
    if (what != nullptr) {
      const auto p = msg.find("number overflow");
      *what = "parse error: " + (p == std::string::npos ? msg : msg.substr(p));
    }
    return false;
  }
  return true;
}

bool parse_text(const std::string& text, const std::string& origin, json& out, std::string* error) {
  Position at;
  std::string what;
  if (parse(text, out, &at, &what)) return true;
  if (error != nullptr)
    *error = origin + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": JSON " + what;
  return false;
}

Position position_of(const std::string& text, const std::string& ptr) {
  const json_position::PositionIndex idx(text);
  Position p;
  json_position::line_column(text, idx.offset(ptr), p.line, p.column);
  return p;
}

std::string format(const std::string& text, const std::string& origin, const FieldError& fe) {
  const Position p = position_of(text, fe.ptr);
  return origin + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) + ": " +
         (fe.ptr.empty() ? "/" : fe.ptr) + ": " + fe.what;
}

namespace {
std::string got(const json& v) { return std::string(", got ") + v.type_name(); }
}  // namespace

double number_at(const json& v, const std::string& ptr, double lo, double hi) {
  if (!v.is_number()) fail(ptr, "expected a number" + got(v));
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < lo || d > hi)
    fail(ptr, "value " + number_text(d) + " out of range [" + number_text(lo) + ", " + number_text(hi) + "]");
  return d;
}

long long integer_at(const json& v, const std::string& ptr, long long lo, long long hi) {
  if (!v.is_number_integer()) fail(ptr, "expected an integer" + got(v));
  // A value beyond long long (an unsigned above 2^63) is out of any range here.
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    fail(ptr, "value " + v.dump() + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  const long long n = v.get<long long>();
  if (n < lo || n > hi)
    fail(ptr, "value " + std::to_string(n) + " out of range [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  return n;
}

bool boolean_at(const json& v, const std::string& ptr) {
  if (!v.is_boolean()) fail(ptr, "expected true or false" + got(v));
  return v.get<bool>();
}

std::string text_at(const json& v, const std::string& ptr) {
  if (!v.is_string()) fail(ptr, "expected a string" + got(v));
  return v.get<std::string>();
}

const json* Reader::get(const json& obj, const std::string& ptr, const char* key, bool required) const {
  if (!obj.is_object()) fail(ptr, "expected an object" + got(obj));
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) fail(ptr + "/" + key, std::string("missing required field \"") + key + "\"");
    return nullptr;
  }
  return &*it;
}

double Reader::number(const json& obj, const std::string& ptr, const char* key, double def, bool required,
                      double lo, double hi) const {
  const json* v = get(obj, ptr, key, required);
  if (v == nullptr) return def;
  return jsonr::number_at(*v, ptr + "/" + key, lo, hi);
}

std::string Reader::text(const json& obj, const std::string& ptr, const char* key, const std::string& def,
                         bool required) const {
  const json* v = get(obj, ptr, key, required);
  if (v == nullptr) return def;
  return text_at(*v, ptr + "/" + key);
}

bool Reader::boolean(const json& obj, const std::string& ptr, const char* key, bool def) const {
  const json* v = get(obj, ptr, key, false);
  if (v == nullptr) return def;
  return jsonr::boolean_at(*v, ptr + "/" + key);
}

void check_keys(const json& obj, const std::string& ptr, std::initializer_list<const char*> keys) {
  if (!obj.is_object()) fail(ptr, "expected an object" + got(obj));
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      fail(ptr + "/" + Object::escape(it.key()), "unknown field \"" + it.key() + "\" (known: " + list + ")");
    }
  }
}

Object::Object(const json& j, std::string ptr, CommentKeys comments)
    : j_(j), ptr_(std::move(ptr)), comments_(std::move(comments)) {
  if (!j_.is_object()) fail(ptr_, "expected an object" + got(j_));
}

std::string Object::escape(const std::string& key) { return json_position::escape_pointer_token(key); }

const json& Object::at(const std::string& k) {
  used_.insert(k);
  known_.insert(k);
  const auto it = j_.find(k);
  if (it == j_.end()) fail(ptr(k), "missing required field \"" + k + "\"");
  return *it;
}

const json* Object::find(const std::string& k) {
  const auto it = j_.find(k);
  known_.insert(k);
  if (it == j_.end()) return nullptr;
  used_.insert(k);
  return &*it;
}

bool Object::is_comment(const std::string& k) const {
  for (const std::string& c : comments_) {
    if (!c.empty() && c.back() == '*') {
      if (k.compare(0, c.size() - 1, c, 0, c.size() - 1) == 0) return true;
    } else if (k == c) {
      return true;
    }
  }
  return false;
}

void Object::done() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (used_.count(it.key()) || is_comment(it.key())) continue;
    std::string known;
    for (const std::string& k : known_) known += (known.empty() ? "" : ", ") + k;
    fail(ptr(it.key()),
         "unknown field \"" + it.key() + "\"" + (known.empty() ? "" : " (known: " + known + ")"));
  }
}

}  // namespace stride::jsonr
