// Plan-file reader: one step a line, the format taken from the first step and then required.
#include "parex/pddl/plan.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace parex::pddl {

const char* to_string(PlanFormat f) {
  switch (f) {
    case PlanFormat::timed: return "timed (POPF/OPTIC/TFD/LPG)";
    case PlanFormat::sequential: return "sequential (Fast Downward)";
    case PlanFormat::plansys2: return "PlanSys2";
  }
  return "?";
}

std::string PlanStep::text() const {
  std::string s = "(" + action;
  for (const auto& a : args) s += " " + a;
  return s + ")";
}

namespace {

struct LineReader {
  const std::shared_ptr<const SourceFile>& file;
  const std::string& s;
  int line;
  std::size_t i = 0;

  SourceLoc loc() const { return SourceLoc{file, line, static_cast<int>(i) + 1}; }
  [[noreturn]] void fail(const std::string& m) const { throw ParseError(loc(), m); }
  void skip_space() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
  }
  bool at_end() {
    skip_space();
    return i >= s.size();
  }
  bool peek_number() const {
    return i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.' || s[i] == '-' || s[i] == '+');
  }
  double number(const char* what) {
    skip_space();
    const char* begin = s.c_str() + i;
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(begin, &end);
    if (end == begin) fail(std::string("expected ") + what);
    if (errno == ERANGE || !std::isfinite(v)) fail(std::string(what) + " is out of range");
    i += static_cast<std::size_t>(end - begin);
    return v;
  }
  std::string symbol() {
    skip_space();
    std::size_t j = i;
    while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j])) && s[j] != '(' && s[j] != ')' && s[j] != ';' &&
           s[j] != '[' && s[j] != ']') {
      ++j;
    }
    if (j == i) fail("expected a name");
    std::string out = s.substr(i, j - i);
    for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    i = j;
    return out;
  }
  void expect(char c, const std::string& what) {
    skip_space();
    if (i >= s.size() || s[i] != c) fail("expected " + what);
    ++i;
  }
};

}  // namespace

Plan parse_plan(const std::shared_ptr<const SourceFile>& file) {
  Plan plan;
  plan.file = file;
  std::optional<PlanFormat> format;
  int first_line = 0;
  const std::string& text = file->text;
  std::size_t pos = 0;
  int line = 0;
  while (pos <= text.size()) {
    const auto nl = text.find('\n', pos);
    std::string raw = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
    pos = nl == std::string::npos ? text.size() + 1 : nl + 1;
    ++line;
    std::string comment;
    if (auto c = raw.find(';'); c != std::string::npos) {
      comment = raw.substr(c + 1);
      raw.erase(c);
    }
    if (comment.find("cost") != std::string::npos) {
      if (auto eq = comment.find('='); eq != std::string::npos) {
        char* end = nullptr;
        const double v = std::strtod(comment.c_str() + eq + 1, &end);
        if (end != comment.c_str() + eq + 1 && std::isfinite(v)) plan.cost = v;
      }
    }
    LineReader r{file, raw, line};
    if (r.at_end()) continue;

    PlanStep step;
    step.index = static_cast<int>(plan.steps.size());
    PlanFormat f;
    if (r.peek_number()) {
      step.start = r.number("the step's start time");
      r.skip_space();
      if (r.i < raw.size() && raw[r.i] == ':') {
        ++r.i;
        f = PlanFormat::timed;
      } else {
        f = PlanFormat::plansys2;
      }
      // A timed step may start before 0: it is under way when the plan begins (a replanned
      // plan's steps adopted from the run it continues).
      if (step.start < 0 && f != PlanFormat::timed) r.fail("a step cannot start before time 0");
    } else if (raw[r.i] == '(') {
      f = PlanFormat::sequential;
    } else {
      r.fail("expected a plan step such as '0.000: (action args)  [duration]' or '(action args)'");
    }
    if (format && *format != f) {
      r.i = 0;
      r.fail(std::string("this step is written in the ") + to_string(f) + " format, but the plan's first step (line " +
             std::to_string(first_line) + ") is " + to_string(*format));
    }
    if (!format) {
      format = f;
      first_line = line;
    }
    r.skip_space();
    step.loc = r.loc();
    r.expect('(', "'(' before the action");
    step.action = r.symbol();
    for (;;) {
      r.skip_space();
      if (r.i >= raw.size()) r.fail("expected ')' to close the action");
      if (raw[r.i] == ')') {
        ++r.i;
        break;
      }
      if (raw[r.i] == '(') r.fail("unexpected '(' inside an action: arguments are plain names");
      step.args.push_back(r.symbol());
    }
    std::size_t duration_at = 0;
    if (f == PlanFormat::timed) {
      r.skip_space();
      if (r.i < raw.size() && raw[r.i] == '[') {
        ++r.i;
        r.skip_space();
        duration_at = r.i;
        step.duration = r.number("the step's duration");
        r.expect(']', "']' after the duration");
      }
    } else if (f == PlanFormat::plansys2) {
      r.skip_space();
      duration_at = r.i;
      if (r.peek_number()) step.duration = r.number("the step's duration");
    }
    if (step.duration && *step.duration < 0) {
      r.i = duration_at;
      r.fail("a duration cannot be negative");
    }
    if (!r.at_end()) r.fail("unexpected text after the step");
    plan.steps.push_back(std::move(step));
  }
  if (format) plan.format = *format;
  return plan;
}

}  // namespace parex::pddl
