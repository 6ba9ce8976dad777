# Run directories that are not sound knowledge of the kitchen domain: each holds the two files
# `--knowledge` reads, from a real symbolic heavy_cover run, one of them tampered (beside the
# cases of tests/test_knowledge_files.py).  Refused before the run starts: exit 2, naming the file.
commands:
  - [run, scenarios/heavy_cover.cps, --backend, symbolic, --max-episodes, "2", --json,
     --knowledge, "{case}", --out, "{tmp}/again"]
exit: 2
cases:
  base-not-a-name:
    names: tests/data/bad/knowledge/base-not-a-name/controllers.yaml
    message: "runs base action `['push']`, which the domain does not have"
  binary-controllers:
    names: tests/data/bad/knowledge/binary-controllers/controllers.yaml
    message: "not a controllers file"
  binary-domain:
    names: tests/data/bad/knowledge/binary-domain/domain.learned.pddl
    located: true
    message: "the file is not UTF-8 text"
  bound-unknown-object:
    names: tests/data/bad/knowledge/bound-unknown-object/controllers.yaml
    message: "nosuch"
  bound-unknown-parameter:
    names: tests/data/bad/knowledge/bound-unknown-parameter/controllers.yaml
    message: "does not bind every parameter of `push`"
  controllers-deep-nesting:
    names: tests/data/bad/knowledge/controllers-deep-nesting/controllers.yaml
    message: "not a controllers file"
  cost-huge:
    names: tests/data/bad/knowledge/cost-huge/controllers.yaml
    message: "cost"
  duplicate-action:
    names: tests/data/bad/knowledge/duplicate-action/domain.learned.pddl
    located: true
    message: "action `cook` is defined twice"
  equality-precondition:
    names: tests/data/bad/knowledge/equality-precondition/domain.learned.pddl
    message: "only conjunctions of literals can be learned"
  learned-action-without-base:
    names: tests/data/bad/knowledge/learned-action-without-base/domain.learned.pddl
    message: "`jump_rate_1`: neither an action of domain `kitchen` nor a variant of one"
  not-a-directory: {message: "not a run directory"}
  own-action-missing:
    names: tests/data/bad/knowledge/own-action-missing/domain.learned.pddl
    message: "the domain's own action(s) cook are missing"
  parameter-of-another-type:
    names: tests/data/bad/knowledge/parameter-of-another-type/domain.learned.pddl
    message: "`?o` is of type `location`"
  problem-as-domain:
    names: tests/data/bad/knowledge/problem-as-domain/domain.learned.pddl
    message: "a problem (`heavy_cover-heavier`), not a domain"
  settings-not-a-mapping:
    names: tests/data/bad/knowledge/settings-not-a-mapping/controllers.yaml
    message: "`cook` has no `settings` mapping"
  undeclared-in-model:
    names: tests/data/bad/knowledge/undeclared-in-model/domain.learned.pddl
    message: "`glued` is not a declared predicate"
