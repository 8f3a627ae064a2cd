#include "stride/drivers/json_position.h"

namespace stride::json_position {

std::string escape_pointer_token(const std::string& key) {
  std::string e;
  for (char c : key) {
    if (c == '~')
      e += "~0";
    else if (c == '/')
      e += "~1";
    else
      e += c;
  }
  return e;
}

namespace {
constexpr int kMaxDepth = 256;  // deeper documents are indexed down to this depth
}  // namespace

PositionIndex::PositionIndex(const std::string& text) : t_(text) { value("", 0); }

std::size_t PositionIndex::offset(const std::string& pointer) const {
  std::string p = pointer;
  for (;;) {
    const auto it = pos_.find(p);
    if (it != pos_.end()) return it->second;
    const auto slash = p.rfind('/');
    if (p.empty() || slash == std::string::npos) return 0;
    p.erase(slash);
  }
}

std::size_t PositionIndex::keyOffset(const std::string& pointer) const {
  const auto it = key_pos_.find(pointer);
  return it != key_pos_.end() ? it->second : offset(pointer);
}

std::size_t PositionIndex::nthKeyOffset(std::size_t n) const {
  return n < key_order_.size() ? key_order_[n] : 0;
}

void PositionIndex::ws() {
  while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r')) ++i_;
}

std::string PositionIndex::str() {
  std::string s;
  ++i_;  // opening quote
  while (i_ < t_.size() && t_[i_] != '"') {
    if (t_[i_] == '\\') ++i_;
    if (i_ < t_.size()) s += t_[i_++];
  }
  ++i_;
  return s;
}

void PositionIndex::value(const std::string& pointer, int depth) {
  ws();
  if (i_ >= t_.size() || depth > kMaxDepth) return;
  pos_[pointer] = i_;
  const char c = t_[i_];
  if (c == '{') {
    ++i_;
    ws();
    while (i_ < t_.size() && t_[i_] != '}') {
      const std::size_t key_at = i_;
      if (t_[i_] != '"') return;  // not JSON: stop
      const std::string child = pointer + "/" + escape_pointer_token(str());
      ws();
      ++i_;  // ':'
      key_pos_.emplace(child, key_at);
      key_order_.push_back(key_at);
      value(child, depth + 1);
      ws();
      if (i_ < t_.size() && t_[i_] == ',') ++i_;
      ws();
    }
    ++i_;
  } else if (c == '[') {
    ++i_;
    ws();
    for (int k = 0; i_ < t_.size() && t_[i_] != ']'; ++k) {
      const std::size_t before = i_;
      value(pointer + "/" + std::to_string(k), depth + 1);
      ws();
      if (i_ < t_.size() && t_[i_] == ',') ++i_;
      ws();
      if (i_ == before) return;  // no progress: not JSON
    }
    ++i_;
  } else if (c == '"') {
    str();
  } else {
    while (i_ < t_.size() && t_[i_] != ',' && t_[i_] != '}' && t_[i_] != ']' && t_[i_] != ' ' &&
           t_[i_] != '\n' && t_[i_] != '\r' && t_[i_] != '\t')
      ++i_;
  }
}

void line_column(const std::string& text, std::size_t offset, int& line, int& column) {
  line = 1;
  column = 1;
  const std::size_t end = offset < text.size() ? offset : text.size();
  for (std::size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
}

int line_of(const std::string& text, std::size_t offset) {
  int line = 0, column = 0;
  line_column(text, offset, line, column);
  return line;
}

}  // namespace stride::json_position
