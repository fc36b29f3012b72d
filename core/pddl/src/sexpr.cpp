// Tokeniser and s-expression reader with exact positions, iterative (no recursion), so
// deeply nested or hostile input is an error, never a stack overflow.
#include "parex/pddl/sexpr.hpp"

#include <cctype>

namespace parex::pddl {

bool SExpr::is_number() const {
  if (is_list || atom.empty()) return false;
  std::size_t i = (atom[0] == '-' || atom[0] == '+') ? 1 : 0;
  bool digit = false;
  bool dot = false;
  for (; i < atom.size(); ++i) {
    const char c = atom[i];
    if (std::isdigit(static_cast<unsigned char>(c))) {
      digit = true;
    } else if (c == '.' && !dot) {
      dot = true;
    } else if ((c == 'e' || c == 'E') && digit && i + 1 < atom.size()) {
      // exponent: digits with an optional sign
      std::size_t j = i + 1;
      if (atom[j] == '-' || atom[j] == '+') ++j;
      if (j >= atom.size()) return false;
      for (; j < atom.size(); ++j) {
        if (!std::isdigit(static_cast<unsigned char>(atom[j]))) return false;
      }
      return true;
    } else {
      return false;
    }
  }
  return digit;
}

const std::string& SExpr::head() const {
  static const std::string empty;
  if (!is_list || items.empty() || items[0].is_list) return empty;
  return items[0].atom;
}

namespace {

bool is_symbol_char(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x80) return true;  // UTF-8 in names is accepted as is
  return std::isalnum(u) || c == '-' || c == '_' || c == '?' || c == ':' || c == '.' || c == '+' || c == '*' ||
         c == '/' || c == '<' || c == '>' || c == '=' || c == '#' || c == '@' || c == '!' || c == '$' ||
         c == '%' || c == '&' || c == '^' || c == '~' || c == '\'' || c == '"' || c == ',' || c == '[' ||
         c == ']' || c == '{' || c == '}' || c == '|' || c == '\\' || c == '`';
}

}  // namespace

std::vector<SExpr> parse_sexprs(const std::shared_ptr<const SourceFile>& file) {
  const std::string& t = file->text;
  std::vector<SExpr> top;
  std::vector<SExpr> stack;  // open lists
  int line = 1;
  int col = 1;
  std::size_t i = 0;
  auto here = [&] { return SourceLoc{file, line, col}; };
  auto advance = [&](std::size_t n) {
    for (std::size_t k = 0; k < n && i < t.size(); ++k, ++i) {
      if (t[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
  };
  auto emit = [&](SExpr e) {
    if (stack.empty()) {
      top.push_back(std::move(e));
    } else {
      stack.back().items.push_back(std::move(e));
    }
  };

  while (i < t.size()) {
    const char c = t[i];
    if (c == ';') {
      while (i < t.size() && t[i] != '\n') advance(1);
    } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') {
      advance(1);
    } else if (c == '(') {
      if (static_cast<int>(stack.size()) >= kMaxDepth) {
        throw ParseError(here(), "expressions nest deeper than " + std::to_string(kMaxDepth) + " levels");
      }
      SExpr e;
      e.is_list = true;
      e.loc = here();
      stack.push_back(std::move(e));
      advance(1);
    } else if (c == ')') {
      if (stack.empty()) throw ParseError(here(), "unexpected ')': no list is open here");
      SExpr e = std::move(stack.back());
      stack.pop_back();
      e.end = here();
      advance(1);
      emit(std::move(e));
    } else if (is_symbol_char(c)) {
      SExpr e;
      e.loc = here();
      std::size_t j = i;
      while (j < t.size() && is_symbol_char(t[j])) ++j;
      e.atom = t.substr(i, j - i);
      for (auto& ch : e.atom) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      advance(j - i);
      emit(std::move(e));
    } else {
      std::string shown = std::isprint(static_cast<unsigned char>(c)) ? std::string(1, c) : "\\x" + [&] {
        const char* hex = "0123456789abcdef";
        const auto u = static_cast<unsigned char>(c);
        return std::string{hex[u >> 4], hex[u & 15]};
      }();
      throw ParseError(here(), "unexpected character '" + shown + "'");
    }
  }
  if (!stack.empty()) throw ParseError(stack.back().loc, "this '(' is never closed");
  return top;
}

std::string to_string(const SExpr& e) {
  if (!e.is_list) return e.atom;
  std::string out = "(";
  for (std::size_t k = 0; k < e.items.size(); ++k) {
    if (k) out += ' ';
    out += to_string(e.items[k]);
    if (out.size() > 200) return out + " ...)";
  }
  return out + ")";
}

}  // namespace parex::pddl
