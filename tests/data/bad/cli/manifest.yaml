# Bad arguments.  Each .args file is one command line, an argument a line after its comment
# lines ({tmp}: a scratch folder).  Usage or I/O trouble: exit 2, naming the file or option.
commands:
  - ["{args}"]
exit: 2
cases:
  backend-nosuch.args: {names: "--backend", message: "invalid choice: 'nosuch'"}
  bench-no-match.args: {names: "{tmp}/nosuch/*.cps", message: "no scenario matches"}
  compile-out-is-a-file.args: {names: README.md}
  compile-out-under-a-file.args: {names: README.md}
  delta-zero.args: {names: "--delta", message: "must be at least 1"}
  diff-missing-run.args: {names: "{tmp}/nosuch-run"}
  directory-as-file.args: {names: scenarios, message: "is a directory"}
  fmt-pddl-directory.args: {names: tests/data/pddl, message: "is a directory"}
  knowledge-missing.args: {names: "{tmp}/nosuch", message: "not a run directory"}
  max-sim-s-zero.args: {names: "--max-sim-s", message: "must be a number more than 0"}
  missing-file.args: {names: scenarios/nosuch.cps, message: "no such file"}
  original-and-novelty.args: {names: "--novelty", message: "not allowed with argument --original"}
  render-huge.args: {names: "--width"}
  render-out-under-a-file.args: {names: README.md}
  report-missing.args: {names: "{tmp}/nosuch", message: "no such directory"}
  rules-missing.args: {names: "{tmp}/nosuch.yaml", message: "not a rules file"}
  run-out-is-a-file.args: {names: README.md}
  seed-negative.args: {names: "--seed"}
  seed-word.args: {names: "--seed", message: "invalid int value: 'abc'"}
  sigma-nan.args: {names: "--sigma", message: "must be a number more than 0"}
  strategy-nosuch.args: {names: "--strategy", message: "invalid choice: 'nosuch'"}
  sweep-occurrence-negative.args: {names: "--occurrence"}
  sweep-occurrence-too-large.args: {names: scenarios/heavy_cover.cps, message: "the plan has 1 `push` step(s): --occurrence is 0 to 0, not 99"}
  sweep-unknown-action.args: {names: scenarios/heavy_cover.cps, message: "no action `nosuch`"}
  unknown-novelty.args: {names: scenarios/heavy_cover.cps, message: "no novelty `nosuch` (it has: heavier)"}
