# What contact physics would decide for the drawers scenarios, declared for the symbolic
# backend (cpsdsl run scenarios/ajar_drawers.cps --backend symbolic --rules scenarios/drawers.rules.yaml).
pull:
  # gummed runners bind a drawer that stands ajar: the 20 N grip slips off its tab (a 40 N one holds);
  # a shut drawer starts clean (`position`: where the joint stands as the pull starts)
  - when: {target.slide.damping: ">= 1", target.slide.position: ">= 0.02", grip: "< 40 N"}
    then: stuck
  # a jammed drawer (runner friction 70 N) holds against a 20 N grip wherever it stands
  - when: {target.slide.friction: ">= 40", grip: "< 40 N"}
    then: stuck
