# a rule with no outcome
push:
  - when: {target.mass: ">= 3"}
