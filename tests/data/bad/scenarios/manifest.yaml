# Scenarios and modules with errors: `check` and `compile` must both report them,
# each at its file, line and column (exit 1), or refuse a file that is not UTF-8 text (exit 2).
# domains/ holds the modules the cases `use` (a copy of kitchen.cpsd among them).
# The `-strict` cases have warnings only: `check --strict` refuses them (exit 1).
commands:
  - [check, "{case}"]
  - [compile, "{case}"]
exit: 1
located: true
support: [domains]
cases:
  arity-goal.cps: {message: "predicate `at` takes 2 arguments, not 1"}
  asset-broken.cps: {message: "PyBullet cannot load `broken.urdf`: Error=XML_ERROR"}
  asset-escape.cps: {message: "asset file `../../../../scenarios/wedge.obj` leads out of the folders assets are looked up in"}
  asset-missing.cps: {message: ["no asset file `duk_vhacd.urdf`", "did you mean `duck_vhacd.urdf`?"]}
  binary.cps: {exit: 2, located: false, message: "not a UTF-8 text file"}
  bom.cps: {message: "unexpected character '\\ufeff'"}
  deep-exists.cps: {message: "nested too deeply"}
  deep-nesting.cps: {message: "nested too deeply"}
  default-outside-range.cps: {message: "default 700 of `rate` is outside its range [1, 150]"}
  duplicate-entity.cps: {message: "duplicate entity `cover`"}
  empty.cps: {message: "the file is empty"}
  errors-5000.cps: {message: "... and 4950 more errors not shown", last_line: "5000 errors"}
  friction-negative.cps: {message: "friction of -1 of the table is not physical"}
  huge-number.cps: {message: "number `1e999` is too large"}
  import-cycle.cps:
    names: tests/data/bad/scenarios/domains/cycle_b.cpsd
    message: "import cycle: cycle_a -> cycle_b -> cycle_a"
  jitter-huge.cps: {message: "1e+308"}
  jitter-on-stacked.cps: {message: "cannot jitter `cover.x`: it stands on `cup`"}
  latin1.cps: {exit: 2, located: false, message: "not a UTF-8 text file"}
  layout-grasp-envelope-strict.cps: {commands: [[check, --strict, "{case}"]], message: "outside where the arm can grasp (0.65..0.75 m at that bearing)", last_line: "1 error"}
  layout-novelty-off-table-strict.cps: {commands: [[check, --strict, "{case}"]], message: "under novelty `n`, `cup` stands at (0.9, 0), off the table"}
  layout-novelty-overlap.cps: {message: "under novelty `n`, `block` and `cup` overlap by 0.035 m"}
  layout-off-table.cps: {message: "`block` stands at (0.8, 0.1), off the table: it starts on the floor"}
  layout-overlap.cps: {message: "`block` and `pad` overlap by 0.010 m"}
  long-line.cps: {message: "unknown object `cupp`"}
  long-name.cps: {message: "name is 200 characters long"}
  mass-huge.cps: {message: "mass of 1e+308 is not physical"}
  missing-use.cps: {message: "no domain module `kitchn`", last_line: "1 error"}
  no-goal.cps: {message: "has no goal"}
  novelty-controller-outside-range.cps: {message: "1000 is outside the declared range of `push.rate`"}
  novelty-controller-scale-zero.cps: {message: "a factor on a controller parameter must be positive"}
  novelty-controller-unit-dimension.cps: {message: "`deg` measures angle, but `push.rate` is a speed"}
  novelty-controller-unit-range.cps: {message: "2 m/s is outside the declared range of `push.rate` (200 cm/s)"}
  novelty-mass-scale-huge.cps: {message: "mass of 5e+299 after the novelty is not physical"}
  novelty-on-cycle.cps: {message: "under novelty `n`, entity `cup` stands on itself"}
  novelty-redefine-recursive.cps: {message: "the grounding of `covered` depends on itself"}
  novelty-robot-at-location.cps: {message: "`robot.at` is a position"}
  novelty-robot-grip-huge.cps: {message: ["`robot.grip_force` of 5000 after the novelty is not physical", "expected a value in (0, 100] N"]}
  novelty-size-count.cps: {message: "`cover` has 3 sizes (sx, sy, sz), not 2"}
  novelty-size-huge.cps: {message: "a size of 90 m after the novelty is not physical"}
  novelty-table-height-negative.cps: {message: ["`table.height` of -0.2 after the novelty is not physical", "expected a value in (0, 5] m"]}
  novelty-table-unknown-property.cps: {message: "`colour` is not a property of the table a novelty can change"}
  novelty-unknown-entity.cps: {message: "novelty changes `lid`, which is not an entity of the scenario"}
  novelty-yaw-scaled.cps: {message: "a yaw is set, not scaled"}
  nul-bytes.cps: {message: "unexpected character '\\x00'"}
  on-cycle.cps: {message: "stands on itself"}
  quantifier-product.cps: {message: "the grounding of `crowded` takes 1.26e+13 relation checks per observation"}
  range-inverted.cps: {message: "inverted range [150, 1] for `rate`"}
  recursive-predicate.cps: {message: "the grounding of `at` depends on itself"}
  reserved-entity-robot.cps: {message: "`robot` is a body of the world itself"}
  reserved-entity-table.cps: {message: "`table` is a body of the world itself"}
  reserved-location-floor.cps: {message: "`floor` is a body of the world itself"}
  reserved-type-number.cps: {message: "number"}
  restitution-two.cps: {message: "restitution of 2 is not physical"}
  robot-far.cps: {message: "1e+308 m is outside the workspace"}
  shape-huge.cps: {message: "1000 m"}
  stray-keyword.cps: {message: "unexpected `0.5`"}
  truncated.cps: {message: "unexpected end of file"}
  type-cycle.cps: {message: "type `a` is its own ancestor"}
  type-mismatch-goal.cps: {message: "`loc_a` is a `location`, but `at` expects an `item` here"}
  unclosed-brace.cps: {message: "unexpected end of file"}
  unclosed-paren.cps: {message: "this item is incomplete"}
  unit-dimension.cps: {message: "`deg` measures angle, but `rate` is a speed"}
  unknown-colour.cps: {message: ["argument of `colored` must be a colour's name", "did you mean `red`?"]}
  unknown-joint.cps: {message: ["no shape has a joint `plunge`", "did you mean `plunger`?"]}
  unknown-object.cps: {message: "unknown object `cupp`"}
  unknown-skill.cps: {message: ["unknown skill `teleport`", "expected `motion`, `motion_with`, `pick_place`, `press`, `pull`, `push`, `shake`, `turn`, `uncover`, `wait`"]}
  unknown-type.cps: {message: "unknown type `contaner`"}
  unknown-unit.cps: {message: "unknown unit `furlongs`"}
  use-broken-module.cps:
    names: tests/data/bad/scenarios/domains/broken_module.cpsd
    message: "unexpected end of file"
  use-not-utf8.cps: {message: "tests/data/bad/scenarios/domains/latin1_module.cpsd: not a UTF-8 text file"}
  utf16.cps: {exit: 2, located: false, message: "not a UTF-8 text file"}
  world-in-module.cpsd: {message: "only a scenario can describe a world"}
