# Bench directories whose rows or settings are broken.  `report` warns of each malformed row,
# naming trials.jsonl and the line (a torn last line is left out silently), and with no row
# left exits 2, "no trials".  The settings-* cases hold one good row, so `bench --resume`
# reads their bench.json before it runs anything.  Both commands write into DIR: a copy.
commands:
  - [report, "{copy}"]
exit: 2
names: "{copy}"
cases:
  binary-garbage: {message: ["{copy}/trials.jsonl:1: not a trial row (not an object)", "no trials"]}
  deep-nesting: {message: ["{copy}/trials.jsonl:1: not a trial row", "no trials"]}
  empty-file: {message: "no trials"}
  empty-objects: {message: ["{copy}/trials.jsonl:3: not a trial row", "no trials"]}
  integer-of-5000-digits: {message: ["{copy}/trials.jsonl:1: not a trial row", "no trials"]}
  no-novelty: {message: ["{copy}/trials.jsonl:1: not a trial row (`novelty` missing", "no trials"]}
  noe-lots: {message: ["{copy}/trials.jsonl:1: not a trial row (`noe` is 'lots', not a finite number)", "no trials"]}
  noe-nan: {message: ["{copy}/trials.jsonl:1: not a trial row (`noe` is nan, not a finite number)", "no trials"]}
  nulls: {message: ["{copy}/trials.jsonl:1: not a trial row (not an object)", "no trials"]}
  solved-without-noe: {message: ["{copy}/trials.jsonl:1: not a trial row (a finished trial without `noe`)", "no trials"]}
  status-unknown: {message: ["{copy}/trials.jsonl:1: not a trial row (unknown status `finished`)", "no trials"]}
  success-actions-objects: {message: ["{copy}/trials.jsonl:1: not a trial row", "no trials"]}
  trials-a-directory: {names: "{copy}/trials.jsonl"}
  truncated-line: {message: "no trials"}
  settings-a-directory: &resume
    commands:
      - [bench, scenarios/heavy_cover.cps, --trials, "1", --resume, --out, "{copy}",
         --world-backend, symbolic, --rules, scenarios/kitchen.rules.yaml]
    names: "{copy}/bench.json"
    message: "not a bench settings file"
  settings-binary: *resume
  settings-deep-nesting: *resume
  settings-not-json: *resume
