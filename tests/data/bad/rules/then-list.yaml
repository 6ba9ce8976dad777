# the outcome is a list, not one word
push:
  - when: {target.mass: ">= 3"}
    then: [stuck]
