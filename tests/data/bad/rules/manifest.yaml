# Outcome rules of the symbolic backend that are not a rules file (beside the cases of
# tests/test_symbolic.py): refused before the run starts, exit 2, naming the file.
commands:
  - [run, scenarios/heavy_cover.cps, --backend, symbolic, --max-episodes, "2", --json,
     --rules, "{case}", --out, "{tmp}/run"]
exit: 2
cases:
  alias-bomb.yaml: {message: ["not a rules file", "aliases are not allowed"]}
  deep-nesting.yaml: {message: ["not a rules file", "nested too deeply"]}
  empty.yaml: {message: "expected a mapping of skill name -> list of rules"}
  factor-negative.yaml: {message: "rule 1: factor must be a number in [0, 100]"}
  factor-word.yaml: {message: "rule 1: factor must be a number in [0, 100]"}
  latin1.yaml: {message: "not a rules file"}
  missing-then.yaml: {message: "rule 1: expected `when: {...}`, `then: <outcome>`"}
  python-tag.yaml: {message: "not a rules file"}
  rules-mapping.yaml: {message: "skill `push`: expected a list of rules"}
  static-word.yaml: {message: "target.static is true or false"}
  tabs.yaml: {message: "not a rules file"}
  then-list.yaml: {message: "rule 1: unknown outcome ['stuck']"}
  top-level-list.yaml: {message: "expected a mapping of skill name -> list of rules"}
  unit-dimension.yaml: {message: "`kg` measures mass, but rate is a speed"}
  unknown-parameter.yaml: {message: "`speed` is neither a parameter of the skill"}
  unknown-role.yaml: {message: "`object.mass` is not <role>.<property>"}
  when-list.yaml: {message: "`when` maps a subject to a condition"}
  word-on-parameter.yaml: {message: "rate is a speed, a number"}
