# What contact physics would decide for the drawers scenarios, declared for the symbolic
# backend (cpsdsl run scenarios/ajar_drawers.cps --backend symbolic --rules scenarios/drawers.rules.yaml).
# `position` is where the joint stands as the pull starts: a state an earlier step may have set.
pull:
  # a jammed drawer (runner friction 70 N) holds against a 20 N grip wherever it stands
  - when: {target.slide.friction: ">= 40", grip: "< 40 N"}
    then: stuck
  # gummed runners bind a drawer left ajar: the 20 N grip slips off its tab (a 40 N one holds)
  - when: {target.slide.damping: ">= 1", target.slide.position: [">= 0.02", "< 0.06"], grip: "< 40 N"}
    then: stuck
  # badly gummed runners do not let a shut drawer go for a pull shorter than 6 cm
  - when: {target.slide.damping: ">= 10", target.slide.position: "< 0.02", movement_magnitude: "< 0.06 m"}
    then: stuck
  # a drawer that stands 6 cm or more out sags on its runners: the tab tilts out of a 20 N grip
  - when: {target.slide.position: ">= 0.06", grip: "< 40 N"}
    then: stuck
