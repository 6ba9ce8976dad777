# Malformed PDDL (beside tests/data/pddl/bad, which test_pddl_read.py and test_pddl_diff.py run):
# `fmt-pddl` and `diff` against a good domain both refuse it, exit 2, at its place.
commands:
  - [fmt-pddl, "{case}"]
  - [diff, "{case}", tests/data/pddl/blocksworld.pddl]
exit: 2
located: true
cases:
  binary.pddl: {message: "the file is not UTF-8 text"}
  bom-garbage.pddl: {message: "unexpected `§¶`"}
  deep-nesting.pddl: {message: "parentheses nested more than 64 deep"}
  derived-predicate.pddl: {message: "`:derived` is not supported"}
  duplicate-action.pddl: {message: "action `a` is defined twice"}
  duplicate-constant.pddl: {message: "constant `table` is declared twice"}
  duplicate-function.pddl: {message: "function `total-cost` is declared twice"}
  duplicate-object.pddl: {message: "object `a` is declared twice"}
  duplicate-parameter.pddl: {message: "parameter `?x` is listed twice"}
  duplicate-predicate.pddl: {message: "predicate `p` is declared twice"}
  duplicate-quantified-variable.pddl: {message: "quantified variable `?x` is listed twice"}
  duplicate-type.pddl: {message: "type `block` is declared twice"}
  durative-action.pddl: {message: "`:durative-action` is not supported"}
  empty.pddl: {message: "the file is empty"}
  function-arity.pddl: {message: "`total-cost` takes 0 argument(s), 1 given"}
  json.pddl: {message: "unexpected `{\"domain\":`"}
  latin1.pddl: {message: "the file is not UTF-8 text"}
  long-line.pddl: {message: "unknown predicate `q`"}
  negative-cost.pddl: {message: "action costs must be non-negative"}
  nul-bytes.pddl: {message: 'unexpected `\x00\x00`'}  # escaped, not raw NULs (single quotes: no YAML escapes)
  numeric-effect.pddl: {message: "`decrease` is not supported"}
  numeric-goal.pddl: {message: "`>` is not supported: numeric conditions"}
  overflow-number.pddl: {message: "is too large"}
  problem-vs-domain.pddl:  # a sound problem: only comparing it with a domain is trouble
    commands: [[diff, "{case}", tests/data/pddl/blocksworld.pddl]]
    located: false
    message: "is a problem and tests/data/pddl/blocksworld.pddl is a domain"
  scenario.pddl: {message: "unexpected `#`"}
  type-cycle.pddl: {message: "type `a` is its own ancestor: a - b - a"}
  type-own-parent.pddl: {message: "type `block` is declared as its own parent"}
  unbound-variable-effect.pddl: {message: "variable `?y` is not a parameter of `drop`"}
  unclosed-predicates.pddl: {message: "unexpected `:action`"}
  undeclared-constant.pddl: {message: "unknown constant `table1`"}
  undeclared-function.pddl: {message: "unknown function `total-cost`"}
  undeclared-parameter-type.pddl: {message: "unknown type `blok`"}
  unknown-requirement.pddl: {message: "unknown requirement `:teleportation`"}
  wrong-arity-effect.pddl: {message: "`clear` takes 1 argument(s), 2 given"}
