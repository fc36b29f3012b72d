// Source files, locations and user-facing error formatting.
#include "parex/pddl/source.hpp"

#include <fstream>
#include <sstream>

namespace parex::pddl {

std::string SourceFile::line_text(int line) const {
  if (line <= 0) return {};
  std::size_t pos = 0;
  for (int l = 1; l < line; ++l) {
    pos = text.find('\n', pos);
    if (pos == std::string::npos) return {};
    ++pos;
  }
  const auto nl = text.find('\n', pos);
  std::string out = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
  if (!out.empty() && out.back() == '\r') out.pop_back();
  return out;
}

std::string SourceLoc::str() const {
  std::string p = file ? file->path : "<input>";
  if (line <= 0) return p;
  return p + ":" + std::to_string(line) + ":" + std::to_string(col);
}

ParseError::ParseError(SourceLoc loc, const std::string& message)
    : std::runtime_error(loc.str() + ": error: " + message), loc_(std::move(loc)), message_(message) {}

std::string ParseError::formatted() const {
  std::string out = what();
  if (loc_.file && loc_.line > 0) {
    std::string src = loc_.file->line_text(loc_.line);
    if (!src.empty() && src.size() < 300) {
      out += "\n  " + src + "\n  ";
      for (int i = 1; i < loc_.col && i <= static_cast<int>(src.size()); ++i) out += src[static_cast<std::size_t>(i - 1)] == '\t' ? '\t' : ' ';
      out += "^";
    }
  }
  return out;
}

std::string Diagnostic::formatted() const { return loc.str() + ": warning: " + message; }

std::shared_ptr<const SourceFile> make_source(std::string path, std::string text) {
  auto f = std::make_shared<SourceFile>();
  f->path = std::move(path);
  f->text = std::move(text);
  return f;
}

std::shared_ptr<const SourceFile> load_source(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  SourceLoc loc{make_source(path, ""), 0, 0};
  if (!in) throw ParseError(loc, "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ParseError(loc, "cannot read file");
  return make_source(path, ss.str());
}

}  // namespace parex::pddl
