// Domain + problem + plan, parsed, checked against each other and grounded.
#include "parex/pddl/loader.hpp"

#include "parex/pddl/parser.hpp"

namespace parex::pddl {

namespace {

LoadedPlan load(const std::shared_ptr<const SourceFile>& d, const std::shared_ptr<const SourceFile>& p,
                const std::shared_ptr<const SourceFile>& pl) {
  Task task = load_task(d, p);
  Plan plan = parse_plan(pl);
  GroundPlan ground = ground_plan(task, plan);
  auto warnings = task.warnings();
  return LoadedPlan{std::move(task), std::move(plan), std::move(ground), std::move(warnings)};
}

}  // namespace

Task load_task(const std::shared_ptr<const SourceFile>& domain, const std::shared_ptr<const SourceFile>& problem) {
  Domain dom = parse_domain(domain);
  Problem prob = parse_problem(problem, &dom);
  return Task(std::move(dom), std::move(prob));
}

LoadedPlan load_plan_files(const std::string& domain_path, const std::string& problem_path, const std::string& plan_path) {
  return load(load_source(domain_path), load_source(problem_path), load_source(plan_path));
}

LoadedPlan load_plan_texts(const std::string& domain_name, std::string domain_text, const std::string& problem_name,
                           std::string problem_text, const std::string& plan_name, std::string plan_text) {
  return load(make_source(domain_name, std::move(domain_text)), make_source(problem_name, std::move(problem_text)),
              make_source(plan_name, std::move(plan_text)));
}

}  // namespace parex::pddl
