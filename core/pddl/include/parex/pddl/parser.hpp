// Reading domains and problems into the AST. Syntax errors are ParseError with file:line:col;
// semantic checks (unknown names, arity, types) happen when a Task is built (task.hpp).
#pragma once

#include <memory>

#include "parex/pddl/ast.hpp"
#include "parex/pddl/source.hpp"

namespace parex::pddl {

Domain parse_domain(const std::shared_ptr<const SourceFile>& file);
// With a domain, a problem naming another domain gets a warning.
Problem parse_problem(const std::shared_ptr<const SourceFile>& file, const Domain* domain = nullptr);

}  // namespace parex::pddl
