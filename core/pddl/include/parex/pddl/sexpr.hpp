// S-expressions with positions: the first stage of reading PDDL and plans.
#pragma once

#include <string>
#include <vector>

#include "parex/pddl/source.hpp"

namespace parex::pddl {

struct SExpr {
  bool is_list = false;
  std::string atom;  // lower-cased symbol, variable (?x), keyword (:x) or number text
  std::vector<SExpr> items;
  SourceLoc loc;     // of the atom, or of the opening parenthesis
  SourceLoc end;     // of the closing parenthesis (lists only)

  bool is_atom() const { return !is_list; }
  bool is(const char* symbol) const { return !is_list && atom == symbol; }
  bool is_number() const;
  bool is_variable() const { return !is_list && !atom.empty() && atom[0] == '?'; }
  // The head symbol of a list, or "" when the list is empty or starts with a list.
  const std::string& head() const;
};

// Parses every top-level expression of the file. Names are case-insensitive (lower-cased);
// ';' starts a comment. Errors: unbalanced parentheses, bad characters, nesting deeper than
// kMaxDepth (so hostile input cannot exhaust the stack).
std::vector<SExpr> parse_sexprs(const std::shared_ptr<const SourceFile>& file);

inline constexpr int kMaxDepth = 500;

std::string to_string(const SExpr& e);  // compact, for messages

}  // namespace parex::pddl
