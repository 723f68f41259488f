#include "text_lines.h"

#include <cerrno>
#include <cstdlib>

#include "octrace/error.h"

namespace octrace::io {

namespace {
bool space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
}  // namespace

bool TextLines::next() {
  while (at_ < text_.size()) {
    const size_t end = text_.find('\n', at_);
    line_end_ = end == std::string::npos ? text_.size() : end;
    cursor_ = at_;
    at_ = line_end_ + (end == std::string::npos ? 0 : 1);
    ++line_;
    while (cursor_ < line_end_ && space(text_[cursor_])) ++cursor_;
    if (cursor_ < line_end_ && text_[cursor_] != '#') return true;
  }
  return false;
}

bool TextLines::more() {
  while (cursor_ < line_end_ && space(text_[cursor_])) ++cursor_;
  return cursor_ < line_end_ && text_[cursor_] != '#';
}

std::string_view TextLines::word() {
  while (cursor_ < line_end_ && space(text_[cursor_])) ++cursor_;
  const size_t begin = cursor_;
  while (cursor_ < line_end_ && !space(text_[cursor_]) && text_[cursor_] != '#') ++cursor_;
  return std::string_view(text_).substr(begin, cursor_ - begin);
}

float TextLines::number(const char* what) {
  const std::string w(word());
  if (w.empty()) fail(std::string("expected ") + what + ", found the end of the line");
  char* end = nullptr;
  errno = 0;
  const float x = std::strtof(w.c_str(), &end);
  // NaN and inf read as themselves, as in PLY: the triangles that use them are left out.
  if (end != w.c_str() + w.size()) fail(std::string("expected ") + what + " (a number), found '" + w + "'");
  return x;
}

uint64_t TextLines::count(const char* what, uint64_t limit) {
  const std::string w(word());
  if (w.empty()) fail(std::string("expected ") + what + ", found the end of the line");
  if (w.size() > 19 || w.find_first_not_of("0123456789") != std::string::npos) fail(std::string("expected ") + what + " (a whole number), found '" + w + "'");
  const uint64_t n = std::strtoull(w.c_str(), nullptr, 10);
  if (n > limit) fail(std::string(what) + " " + w + " is more than " + std::to_string(limit));
  return n;
}

void TextLines::expect(std::string_view expected) {
  const std::string_view w = word();
  if (w != expected) fail("expected '" + std::string(expected) + "', found '" + std::string(w.empty() ? "(end of line)" : w) + "'");
}

void TextLines::fail(const std::string& what) const { throw Error(name_ + ": line " + std::to_string(line_) + ": " + what); }

}  // namespace octrace::io
