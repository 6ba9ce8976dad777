# Run directories `cpsdsl replay` cannot film: each is a real pybullet heavy_cover run
# (one episode, no incubation), one thing in it changed.  summary.json names no scenario
# file, as an older run's does not, so the command gives it; copied, as replay writes media/.
commands:
  - [replay, "{copy}", --episode, "1", --scenario, scenarios/heavy_cover.cps, --fps, "1", --size, 32x24]
exit: 2
names: "{copy}"
cases:
  symbolic-run:
    message: "only a run in a physics world (pybullet or mujoco) can be replayed"
  action-without-params:
    names: "{copy}/trace.jsonl:2"
    message: "`action` record: `params` missing"
  index-not-an-index:
    names: "{copy}/media/index.json"
    message: "not a media index"
  no-such-novelty:
    names: "{copy}/summary.json"
    message: "no novelty `lighter`"
