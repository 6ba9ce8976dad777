# What contact physics decides in the workshop scenarios, declared for the symbolic backend
# (cpsdsl run scenarios/workshop_jammed_drawer.cps --backend symbolic --rules scenarios/workshop.rules.yaml).
# Each rule restates an outcome measured on PyBullet (tests/test_mechanisms.py): a pull or a turn
# holds the handle by the friction of the finger pads (about 2 x grip of pull), a press gives up
# at its force.  The conditions read the world model, so one table serves every workshop scenario.
pull:
  # a drawer follows the tab while its joint friction stays below about 2 x grip
  # (grip 20 N: 45 N of friction stops it; 30 N: 70 N does; 50 N and 70 N open a 70 N drawer)
  - when: {target.slide.friction: ">= 40", grip: "< 22.5 N"}
    then: stuck
  - when: {target.slide.friction: ">= 60", grip: "< 40 N"}
    then: stuck
  # a seized door hinge (12 Nm, about 65 N at the tab) holds against a 20 N grip, not a 50 N one
  - when: {target.hinge.friction: ">= 6", grip: "< 40 N"}
    then: stuck
  # a lever's grip slips out of the hook at a tilt its spring sets: below the 0.3 rad of `thrown` from
  # about 50 Nm/rad on, whatever the pull (100 Nm/rad: 0.15-0.22 rad)
  - when: {target.pivot.spring: ">= 60"}
    then: stuck
turn:
  # a dial with 0.3 Nm of friction slips in a 20 N grip (turned 0.08 rad of 1.57), not in a 50 N one
  - when: {target.dial.friction: ">= 0.2", grip: "< 40 N"}
    then: stuck
press:
  # the plunger moves once the poke's force exceeds its detent
  - when: {target.plunger.detent: ">= 15", force: "< 30 N"}
    then: stuck
