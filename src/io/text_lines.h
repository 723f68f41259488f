// Line-by-line reading of text mesh formats (OFF, ASCII STL): words of a line, numbers checked
// as they are read, and errors that name the file and the line.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

namespace octrace::io {

class TextLines {
 public:
  TextLines(const std::string& name, const std::string& text) : name_(name), text_(text) {}

  /// Moves to the next line that holds a word (blank lines and '#' comments are skipped);
  /// false at the end of the text.
  bool next();
  /// Whether the current line has another word.
  bool more();
  /// The current line's next word, "" when the line has no more.
  std::string_view word();
  /// The next word as a float (NaN and inf included), or a whole number in [0, limit]; the
  /// error says `what`.
  float number(const char* what);
  uint64_t count(const char* what, uint64_t limit);
  /// The next word, which must be `expected`.
  void expect(std::string_view expected);
  /// Bytes not read yet: a bound on how many records can still follow.
  size_t remaining() const { return text_.size() - at_; }
  uint64_t line() const { return line_; }
  [[noreturn]] void fail(const std::string& what) const;

 private:
  const std::string& name_;
  const std::string& text_;
  size_t at_ = 0;        ///< start of the next line
  size_t cursor_ = 0;    ///< in the current line
  size_t line_end_ = 0;
  uint64_t line_ = 0;    ///< 1-based number of the current line
};

}  // namespace octrace::io
