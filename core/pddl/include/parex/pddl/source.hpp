// Source positions and the errors users cause: every message names file:line:col.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace parex::pddl {

// A loaded text file; positions point into it so errors can quote the offending line.
struct SourceFile {
  std::string path;
  std::string text;

  // The text of line `line` (1-based), without its newline.
  std::string line_text(int line) const;
};

struct SourceLoc {
  std::shared_ptr<const SourceFile> file;
  int line = 0;
  int col = 0;

  std::string str() const;  // "path:line:col"
};

// Bad input: a location, what was expected, and the source line where it helps.
class ParseError : public std::runtime_error {
 public:
  ParseError(SourceLoc loc, const std::string& message);
  const SourceLoc& loc() const { return loc_; }
  const std::string& message() const { return message_; }
  // "file:line:col: error: message" plus the source line and a caret under the column.
  std::string formatted() const;

 private:
  SourceLoc loc_;
  std::string message_;
};

struct Diagnostic {
  SourceLoc loc;
  std::string message;
  std::string formatted() const;  // "file:line:col: warning: message"
};

// Reads a file; throws ParseError (at line 0) when it cannot be read.
std::shared_ptr<const SourceFile> load_source(const std::string& path);
std::shared_ptr<const SourceFile> make_source(std::string path, std::string text);

}  // namespace parex::pddl
